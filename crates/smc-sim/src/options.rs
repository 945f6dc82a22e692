//! Run options, validated once into [`ValidOptions`].

use crate::error::ConfigError;

/// How the controller is connected to the plant.
///
/// With the `serde` feature it is tagged by `kind`: `{ kind = "continuous" }` or
/// `{ kind = "sampled", ts = …, substeps = … }`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "snake_case"))]
pub enum Mode {
    /// The controller is part of the ODE: evaluated at every right-hand side call (every RK
    /// stage), its memory integrated with the plant state.
    Continuous,
    /// Sampled-data control with a zero-order hold: the controller is evaluated once every `ts`
    /// seconds at the sample instant; `u` and `s` are held until the next sample; the plant alone
    /// is integrated in between, each sample period split into `substeps` equal sub-intervals the
    /// stepper must land on (a fixed-step stepper with `h = ts/substeps` takes exactly one step
    /// per sub-interval); the memory is advanced once per sample by
    /// [`smc_core::Controller::advance_sampled`].
    Sampled {
        /// Sample period Ts > 0.
        ts: f64,
        /// Sub-intervals per sample period, ≥ 1.
        substeps: usize,
    },
}

/// Options of one simulation run. Construct with [`SimOptions::new`] and adjust the public
/// fields; [`SimOptions::validate`] checks them once.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SimOptions {
    /// Start time t0.
    pub t0: f64,
    /// Final time (> t0).
    pub t_final: f64,
    /// Continuous or sampled-data.
    pub mode: Mode,
    /// Output grid spacing: the record holds `t0, t0 + dt_out, …` and always `t_final` itself
    /// (the last interval may be shorter).
    pub dt_out: f64,
    /// The run stops with [`crate::Fault::Diverged`] when ‖z‖ exceeds this (may be `+∞`).
    /// Default `1e6`.
    pub divergence_bound: f64,
    /// Maximum number of accepted integrator steps over the run (default `u64::MAX`).
    pub max_steps: u64,
    /// Wall-clock budget in seconds (`None`: unlimited). Checked every 64 steps.
    pub max_wall_seconds: Option<f64>,
    /// ε_s of the reaching-time metric (default `1e-2`), see [`crate::Metrics`].
    pub reach_eps: f64,
    /// Maximum number of output grid points (default 10⁷), a guard against a mistyped `dt_out`.
    pub max_grid_points: u64,
}

impl SimOptions {
    /// Continuous mode over `[t0, t_final]` with output spacing `dt_out` and the defaults of the
    /// other fields.
    pub fn new(t0: f64, t_final: f64, dt_out: f64) -> Self {
        Self {
            t0,
            t_final,
            mode: Mode::Continuous,
            dt_out,
            divergence_bound: 1e6,
            max_steps: u64::MAX,
            max_wall_seconds: None,
            reach_eps: 1e-2,
            max_grid_points: 10_000_000,
        }
    }

    /// The same options with another mode.
    pub fn with_mode(mut self, mode: Mode) -> Self {
        self.mode = mode;
        self
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<ValidOptions, ConfigError> {
        let bad = |name, value, requirement| {
            Err(ConfigError::InvalidOption {
                name,
                value,
                requirement,
            })
        };
        if !self.t0.is_finite() {
            return bad("t0", self.t0, "must be finite");
        }
        if !self.t_final.is_finite() || self.t_final <= self.t0 {
            return bad(
                "t_final",
                self.t_final,
                "must be finite and greater than t0",
            );
        }
        if !self.dt_out.is_finite() || self.dt_out <= 0.0 {
            return bad("dt_out", self.dt_out, "must be finite and positive");
        }
        if self.divergence_bound.is_nan() || self.divergence_bound <= 0.0 {
            return bad(
                "divergence_bound",
                self.divergence_bound,
                "must be positive (may be +inf)",
            );
        }
        if self.max_steps == 0 {
            return bad("max_steps", 0.0, "must be at least 1");
        }
        if let Some(w) = self.max_wall_seconds {
            if w.is_nan() || w <= 0.0 {
                return bad("max_wall_seconds", w, "must be positive (may be +inf)");
            }
        }
        if !self.reach_eps.is_finite() || self.reach_eps <= 0.0 {
            return bad("reach_eps", self.reach_eps, "must be finite and positive");
        }
        let span = self.t_final - self.t0;
        let intervals = count_intervals(span, self.dt_out);
        let points = intervals.saturating_add(1);
        if points > self.max_grid_points {
            return Err(ConfigError::GridTooLarge {
                points,
                max: self.max_grid_points,
            });
        }
        let (sample_intervals, ts, substeps) = match self.mode {
            Mode::Continuous => (0, 0.0, 0),
            Mode::Sampled { ts, substeps } => {
                if !ts.is_finite() || ts <= 0.0 {
                    return bad("ts", ts, "sample period must be finite and positive");
                }
                if substeps == 0 {
                    return bad("substeps", 0.0, "must be at least 1");
                }
                (count_intervals(span, ts), ts, substeps)
            }
        };
        Ok(ValidOptions {
            opts: *self,
            grid_intervals: intervals,
            sample_intervals,
            ts,
            substeps,
        })
    }
}

/// Number of intervals of length `d` needed to cover `span`, the last one possibly shorter:
/// `⌈span/d − 1e-9⌉` (a relative slack of 1e-9 absorbs rounding in `span/d`).
fn count_intervals(span: f64, d: f64) -> u64 {
    let r = span / d;
    let k = (r - 1e-9 * r.max(1.0)).ceil();
    if k < 1.0 {
        1
    } else if k >= u64::MAX as f64 {
        u64::MAX
    } else {
        k as u64
    }
}

/// Options checked by [`SimOptions::validate`], with the derived grid and sample counts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValidOptions {
    opts: SimOptions,
    grid_intervals: u64,
    sample_intervals: u64,
    ts: f64,
    substeps: usize,
}

impl ValidOptions {
    /// The options as given.
    pub fn options(&self) -> &SimOptions {
        &self.opts
    }
    /// Number of output grid points (including t0 and t_final).
    pub fn grid_points(&self) -> usize {
        (self.grid_intervals + 1) as usize
    }
    /// The k-th output time: `t0 + k·dt_out`, and exactly `t_final` for the last point.
    pub fn grid_time(&self, k: u64) -> f64 {
        if k >= self.grid_intervals {
            self.opts.t_final
        } else {
            self.opts.t0 + k as f64 * self.opts.dt_out
        }
    }
    /// Sampled mode: the number of sample intervals (sample instants are `0..=` this).
    pub fn sample_intervals(&self) -> u64 {
        self.sample_intervals
    }
    /// Sampled mode: the k-th sample instant `t0 + k·Ts`, exactly `t_final` for the last one.
    pub fn sample_time(&self, k: u64) -> f64 {
        if k >= self.sample_intervals {
            self.opts.t_final
        } else {
            self.opts.t0 + k as f64 * self.ts
        }
    }
    /// Sampled mode: `(ts, substeps)`; `None` in continuous mode.
    pub fn sampling(&self) -> Option<(f64, usize)> {
        match self.opts.mode {
            Mode::Continuous => None,
            Mode::Sampled { .. } => Some((self.ts, self.substeps)),
        }
    }
}
