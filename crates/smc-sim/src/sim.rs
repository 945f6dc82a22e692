//! The run driver: continuous and sampled-data loops, fault handling, recording.

use std::time::Instant;

use smc_core::{norm, Controller, Plant};
use smc_integrate::{DormandPrince, IntegrateError, Stepper};

use crate::closed_loop::{first_non_finite, ClosedLoop};
use crate::error::{Component, ConfigError, Fault};
use crate::metrics::{Metrics, RunCounters, SettleTime, SETTLE_EPS};
use crate::options::{SimOptions, ValidOptions};
use crate::record::{Record, Sample};
use crate::sliding::{
    bisect, dense, too_many_events, EventKind, Filippov, FilippovOptions, SlidingEvent,
    SlidingSummary, SlidingSystem,
};
use crate::stream::MetricsAccumulator;

/// What an observer asks for after seeing a grid point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// Go on.
    Continue,
    /// Stop the run now ([`StopReason::Observer`]).
    Stop,
}

/// Why a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum StopReason {
    /// `t_final` was reached.
    Completed,
    /// The run stopped early; the record holds the grid points before the fault.
    Fault(Fault),
    /// The observer returned [`Flow::Stop`] at grid time `t`.
    Observer {
        /// The grid time.
        t: f64,
    },
}

impl StopReason {
    /// `true` for [`StopReason::Completed`].
    pub fn is_completed(&self) -> bool {
        matches!(self, StopReason::Completed)
    }
    /// The fault, if the run stopped on one.
    pub fn fault(&self) -> Option<&Fault> {
        match self {
            StopReason::Fault(f) => Some(f),
            _ => None,
        }
    }
}

/// The result of a run: the record (complete or partial), its metrics and the stop reason.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOutcome {
    /// The trajectory on the output grid (up to the stop).
    pub record: Record,
    /// Figures computed from `record` and the run's counters. On a stopped run they describe the
    /// partial record only.
    pub metrics: Metrics,
    /// Why the run ended.
    pub stop: StopReason,
    /// The time of the last accepted (finite) state.
    pub t_reached: f64,
    /// The plant state at `t_reached`.
    pub final_z: Vec<f64>,
    /// The controller memory at `t_reached`.
    pub final_w: Vec<f64>,
}

/// A closed loop together with validated run options. Generic over plant and controller; the
/// stepper is a generic argument of [`Simulation::run`] (static dispatch everywhere in the loop;
/// only the optional observer is a `dyn FnMut`, called once per grid point).
#[derive(Debug, Clone)]
pub struct Simulation<P, C> {
    cl: ClosedLoop<P, C>,
    opts: ValidOptions,
}

impl<P: Plant<f64>, C: Controller<f64>> Simulation<P, C> {
    /// Composes plant and controller and validates the options.
    pub fn new(plant: P, controller: C, options: &SimOptions) -> Result<Self, ConfigError> {
        let opts = options.validate()?;
        Ok(Self {
            cl: ClosedLoop::new(plant, controller)?,
            opts,
        })
    }

    /// The closed loop.
    pub fn closed_loop(&self) -> &ClosedLoop<P, C> {
        &self.cl
    }
    /// The closed loop, mutably.
    pub fn closed_loop_mut(&mut self) -> &mut ClosedLoop<P, C> {
        &mut self.cl
    }
    /// The validated options.
    pub fn options(&self) -> &ValidOptions {
        &self.opts
    }
    /// The dimension the stepper must be built for: n + q in continuous mode (plant state and
    /// controller memory), n in sampled-data mode (the plant alone).
    pub fn ode_dim(&self) -> usize {
        match self.opts.sampling() {
            None => self.cl.ode_dim(),
            Some(_) => self.cl.state_dim(),
        }
    }

    /// Runs from `z0` at `t0` (the controller's memory from
    /// [`smc_core::Controller::init_memory`]). Configuration problems are an `Err`; faults
    /// during the run are reported in [`SimOutcome::stop`] with the partial record.
    pub fn run<St: Stepper>(
        &mut self,
        stepper: &mut St,
        z0: &[f64],
    ) -> Result<SimOutcome, ConfigError> {
        self.run_inner(stepper, z0, None)
    }

    /// As [`Simulation::run`], calling `observer` at every output grid point (after recording
    /// it); returning [`Flow::Stop`] ends the run.
    pub fn run_with_observer<St: Stepper>(
        &mut self,
        stepper: &mut St,
        z0: &[f64],
        observer: &mut dyn FnMut(&Sample<'_>) -> Flow,
    ) -> Result<SimOutcome, ConfigError> {
        self.run_inner(stepper, z0, Some(observer))
    }

    /// Runs from `z0` in continuous mode **through the sliding mode**: Dormand–Prince with
    /// event location of the crossings of `s = 0`, the entry into and the departure from the
    /// sliding motion, which is integrated as its Filippov (equivalent-control) dynamics
    /// ([`crate::sliding`]; docs/theory.md, "Integration through the sliding mode"). The events
    /// are in [`Record::events`] and [`Metrics::sliding`]. Needs continuous mode and a
    /// controller with [`Controller::filippov`] and [`Controller::surface_rate`] (else an
    /// [`ConfigError::InvalidOption`] named `"sliding"`). `dp` gets dense output switched on.
    /// [`Metrics::rhs_evals`] counts every plant evaluation (stepper stages, residuals, the
    /// equivalent-σ solves).
    pub fn run_filippov(
        &mut self,
        dp: &mut DormandPrince,
        z0: &[f64],
        fo: &FilippovOptions,
        observer: Option<&mut dyn FnMut(&Sample<'_>) -> Flow>,
    ) -> Result<SimOutcome, ConfigError> {
        let mut fil = self.filippov_setup(dp, fo)?;
        let fo = *fo;
        self.run_record(dp, z0, observer, &mut |run, cl, dp| {
            run.events = Some(Vec::new());
            run.filippov(cl, dp, &mut fil, &fo)
        })
    }

    /// As [`Simulation::run_with_observer`] (observer optional), but the grid points go into a
    /// [`MetricsAccumulator`] instead of a [`Record`]: the outcome's metrics are the same, bit
    /// for bit, its `record` is empty (no row is stored), and the second value holds the
    /// "stays below" times of ‖z‖ at `extra_z_eps` ([`MetricsAccumulator::new`]). What a sweep
    /// runs: it needs metrics, not trajectories.
    pub fn run_metrics_only<St: Stepper>(
        &mut self,
        stepper: &mut St,
        z0: &[f64],
        observer: Option<&mut dyn FnMut(&Sample<'_>) -> Flow>,
        extra_z_eps: &[f64],
    ) -> Result<(SimOutcome, Vec<SettleTime>), ConfigError> {
        let sampling = self.opts.sampling();
        self.run_metrics_sink(stepper, z0, observer, extra_z_eps, &mut |run, cl, st| {
            run.plain(cl, st, sampling)
        })
    }

    /// As [`Simulation::run_filippov`], but with the grid points going into a
    /// [`MetricsAccumulator`] as in [`Simulation::run_metrics_only`]: the same event-located
    /// loop, so the outcome's metrics — [`Metrics::sliding`] with every located event
    /// included — are those of [`Simulation::run_filippov`] bit for bit; the record is empty.
    /// The events themselves are few (a handful per run on the paper's loops, at most
    /// [`FilippovOptions::max_events`]) and kept as in `run_filippov`; no trajectory row is
    /// stored. What a sweep of an `integrator.sliding = "filippov"` scenario runs.
    pub fn run_filippov_metrics_only(
        &mut self,
        dp: &mut DormandPrince,
        z0: &[f64],
        fo: &FilippovOptions,
        observer: Option<&mut dyn FnMut(&Sample<'_>) -> Flow>,
        extra_z_eps: &[f64],
    ) -> Result<(SimOutcome, Vec<SettleTime>), ConfigError> {
        let mut fil = self.filippov_setup(dp, fo)?;
        let fo = *fo;
        self.run_metrics_sink(dp, z0, observer, extra_z_eps, &mut |run, cl, dp| {
            run.events = Some(Vec::new());
            run.filippov(cl, dp, &mut fil, &fo)
        })
    }

    /// The checks and the machinery of an event-located run ([`Simulation::run_filippov`]);
    /// switches on `dp`'s dense output.
    fn filippov_setup(
        &mut self,
        dp: &mut DormandPrince,
        fo: &FilippovOptions,
    ) -> Result<Filippov, ConfigError> {
        fo.validate()?;
        if self.opts.sampling().is_some() {
            return Err(ConfigError::InvalidOption {
                name: "sliding",
                value: f64::NAN,
                requirement: "event-located sliding needs continuous mode",
            });
        }
        let fil = Filippov::new(&mut self.cl)?;
        if dp.dense_step().is_none() {
            *dp = dp.clone().with_dense_output(true);
        }
        Ok(fil)
    }

    /// A run of `drive` into a [`MetricsAccumulator`] (the events of `drive`, if it tracks any,
    /// into [`Metrics::sliding`] as [`Metrics::from_record`] puts them there).
    fn run_metrics_sink<St: Stepper>(
        &mut self,
        stepper: &mut St,
        z0: &[f64],
        observer: Option<&mut dyn FnMut(&Sample<'_>) -> Flow>,
        extra_z_eps: &[f64],
        drive: &mut Drive<'_, P, C, St, MetricsAccumulator>,
    ) -> Result<(SimOutcome, Vec<SettleTime>), ConfigError> {
        let q = self.cl.memory_dim();
        let labels: Vec<_> = (0..q)
            .map(|i| self.cl.controller().memory_label(i))
            .collect();
        let kappa = labels.iter().position(|l| l.name == "kappa_hat");
        let acc = MetricsAccumulator::new(
            self.cl.input_dim(),
            kappa,
            self.opts.options().reach_eps,
            &SETTLE_EPS,
            extra_z_eps,
        );
        let (mut out, acc, events) = self.run_sink(stepper, z0, observer, |_| Ok(acc), drive)?;
        let (mut metrics, extra) = acc.finish(out.metrics_counters());
        if let Some(events) = events {
            // the time of the last grid row, as Metrics::from_record takes it
            let t_end = acc.last_time().unwrap_or(0.0);
            metrics.sliding = Some(SlidingSummary::new(&events, t_end));
        }
        out.metrics = metrics;
        out.record = Record::with_capacity(0, self.cl.state_dim(), self.cl.input_dim(), q, labels);
        Ok((out, extra))
    }

    fn run_inner<St: Stepper>(
        &mut self,
        stepper: &mut St,
        z0: &[f64],
        observer: Option<&mut dyn FnMut(&Sample<'_>) -> Flow>,
    ) -> Result<SimOutcome, ConfigError> {
        let sampling = self.opts.sampling();
        self.run_record(stepper, z0, observer, &mut |run, cl, st| {
            run.plain(cl, st, sampling)
        })
    }

    /// The run into a [`Record`] (with the events of `drive`, if it tracks any) and its
    /// metrics.
    fn run_record<St: Stepper>(
        &mut self,
        stepper: &mut St,
        z0: &[f64],
        observer: Option<&mut dyn FnMut(&Sample<'_>) -> Flow>,
        drive: &mut Drive<'_, P, C, St, Record>,
    ) -> Result<SimOutcome, ConfigError> {
        let reach_eps = self.opts.options().reach_eps;
        let (mut out, mut record, events) = self.run_sink(
            stepper,
            z0,
            observer,
            |sim| {
                let (n, m, q) = (sim.cl.state_dim(), sim.cl.input_dim(), sim.cl.memory_dim());
                let labels = (0..q)
                    .map(|i| sim.cl.controller().memory_label(i))
                    .collect();
                let points = sim.opts.grid_points();
                Record::try_with_capacity(points, n, m, q, labels)
                    .map_err(|bytes| ConfigError::RecordTooLarge { points, bytes })
            },
            drive,
        )?;
        if let Some(events) = events {
            record.track_events();
            for e in events {
                record.push_event(e);
            }
        }
        out.metrics = Metrics::from_record(&record, reach_eps, out.metrics_counters());
        out.record = record;
        Ok(out)
    }

    /// The run, with grid points going to the sink made by `sink` (after the initial state is
    /// checked). The outcome's `record` is empty and its `metrics` hold only the counters; the
    /// callers fill both from the sink.
    fn run_sink<St: Stepper, R: GridSink>(
        &mut self,
        stepper: &mut St,
        z0: &[f64],
        observer: Option<&mut dyn FnMut(&Sample<'_>) -> Flow>,
        sink: impl FnOnce(&Self) -> Result<R, ConfigError>,
        drive: &mut Drive<'_, P, C, St, R>,
    ) -> Result<(SimOutcome, R, Option<Vec<SlidingEvent>>), ConfigError> {
        let o = *self.opts.options();
        let n = self.cl.state_dim();
        let q = self.cl.memory_dim();
        let mut y = vec![0.0; n + q];
        self.cl.initial_state(o.t0, z0, &mut y)?;
        let z0n = norm(&y[..n]);
        if z0n > o.divergence_bound {
            return Err(ConfigError::InitialBeyondBound {
                norm: z0n,
                bound: o.divergence_bound,
            });
        }
        let sink = sink(self)?;
        let st0 = stats_of(stepper);
        let mut run = Run {
            opts: self.opts,
            n,
            y_prev: y.clone(),
            y,
            t: o.t0,
            t_prev: o.t0,
            steps: 0,
            controller_evals: 0,
            extra_rhs: 0,
            events: None,
            record: sink,
            observer,
            started: Instant::now(),
            sqrt_n_slack: if n <= 1_000_000 {
                (n as f64).sqrt() * (1.0 + 1e-9)
            } else {
                f64::INFINITY
            },
        };
        let stop = drive(&mut run, &mut self.cl, stepper);
        let wall_seconds = run.started.elapsed().as_secs_f64();
        let st1 = stats_of(stepper);
        let counters = RunCounters {
            rhs_evals: st1.0 - st0.0 + run.extra_rhs,
            controller_evals: run.controller_evals,
            accepted_steps: st1.1 - st0.1,
            rejected_steps: st1.2 - st0.2,
            wall_seconds,
        };
        let empty = Record::with_capacity(0, n, self.cl.input_dim(), q, Vec::new());
        let out = SimOutcome {
            final_z: run.y[..n].to_vec(),
            final_w: run.y[n..].to_vec(),
            t_reached: run.t,
            metrics: Metrics::from_record(&empty, o.reach_eps, counters),
            record: empty,
            stop,
        };
        Ok((out, run.record, run.events))
    }
}

/// What a run does between its start and its stop reason: the continuous or sampled loop
/// ([`Run::plain`]) or the event-located loop of [`Simulation::run_filippov`].
type Drive<'d, P, C, St, R> =
    dyn FnMut(&mut Run<'_, R>, &mut ClosedLoop<P, C>, &mut St) -> StopReason + 'd;

impl SimOutcome {
    /// The run counters held in `metrics`.
    fn metrics_counters(&self) -> RunCounters {
        let m = &self.metrics;
        RunCounters {
            rhs_evals: m.rhs_evals,
            controller_evals: m.controller_evals,
            accepted_steps: m.accepted_steps,
            rejected_steps: m.rejected_steps,
            wall_seconds: m.wall_seconds,
        }
    }
}

/// Where a run puts its grid points: a [`Record`] (the trajectory) or a
/// [`MetricsAccumulator`] (the metrics only).
trait GridSink {
    fn push(&mut self, t: f64, z: &[f64], u: &[f64], s: &[f64], w: &[f64]);
    fn len(&self) -> usize;
}

impl GridSink for Record {
    #[inline]
    fn push(&mut self, t: f64, z: &[f64], u: &[f64], s: &[f64], w: &[f64]) {
        Record::push(self, t, z, u, s, w);
    }
    fn len(&self) -> usize {
        Record::len(self)
    }
}

impl GridSink for MetricsAccumulator {
    #[inline]
    fn push(&mut self, t: f64, z: &[f64], u: &[f64], s: &[f64], w: &[f64]) {
        MetricsAccumulator::push(self, t, z, u, s, w);
    }
    fn len(&self) -> usize {
        MetricsAccumulator::len(self)
    }
}

/// Builds a [`Simulation`] and runs it once.
pub fn simulate<P: Plant<f64>, C: Controller<f64>, St: Stepper>(
    plant: P,
    controller: C,
    stepper: &mut St,
    z0: &[f64],
    options: &SimOptions,
) -> Result<SimOutcome, ConfigError> {
    Simulation::new(plant, controller, options)?.run(stepper, z0)
}

fn stats_of<St: Stepper>(st: &St) -> (u64, u64, u64) {
    let s = st.stats();
    (s.rhs_evals, s.accepted, s.rejected)
}

/// Mutable state of one run.
struct Run<'o, R> {
    opts: ValidOptions,
    n: usize,
    /// `[z; w]`, the current accepted state.
    y: Vec<f64>,
    /// The state before the step in progress (restored on a fault).
    y_prev: Vec<f64>,
    t: f64,
    t_prev: f64,
    steps: u64,
    controller_evals: u64,
    /// Plant evaluations outside the stepper's statistics (event-located runs).
    extra_rhs: u64,
    /// Located events (event-located runs only; `None` otherwise).
    events: Option<Vec<SlidingEvent>>,
    record: R,
    observer: Option<&'o mut dyn FnMut(&Sample<'_>) -> Flow>,
    started: Instant,
    /// `√n (1 + 1e-9)` for the divergence pre-check of [`Run::limits_check`] (∞ for n > 10⁶,
    /// where the rounding bound of the norm would not hold: the norm is then always taken).
    sqrt_n_slack: f64,
}

/// How often (in steps) the wall clock is read.
const WALL_CHECK_EVERY: u64 = 64;

impl<R: GridSink> Run<'_, R> {
    /// The continuous (`sampling = None`) or sampled-data loop.
    fn plain<P: Plant<f64>, C: Controller<f64>, St: Stepper>(
        &mut self,
        cl: &mut ClosedLoop<P, C>,
        stepper: &mut St,
        sampling: Option<(f64, usize)>,
    ) -> StopReason {
        match sampling {
            None => self.continuous(cl, stepper),
            Some((ts, substeps)) => self.sampled(cl, stepper, ts, substeps),
        }
    }

    /// Slack for "reached this event time": relative 1e-9 of the smallest event spacing plus a
    /// few ulps of t.
    fn tol(&self, spacing: f64) -> f64 {
        1e-9 * spacing + 8.0 * f64::EPSILON * self.t.abs().max(1.0)
    }

    fn memory_component<P: Plant<f64>, C: Controller<f64>>(
        cl: &ClosedLoop<P, C>,
        i: usize,
    ) -> Component {
        Component::Memory(i, cl.controller().memory_label(i))
    }

    fn non_finite(&self, t: f64, component: Component, value: f64) -> Fault {
        Fault::NonFinite {
            t,
            component,
            value,
            last_t: self.t_prev,
            last_z: self.y_prev[..self.n].to_vec(),
            last_w: self.y_prev[self.n..].to_vec(),
        }
    }

    /// Restores the state saved before the failed step.
    fn restore(&mut self) {
        self.y.copy_from_slice(&self.y_prev);
        self.t = self.t_prev;
    }

    fn map_integrate_error<P: Plant<f64>, C: Controller<f64>>(
        &self,
        e: IntegrateError,
        cl: &ClosedLoop<P, C>,
        integrated_memory: bool,
    ) -> Fault {
        match e {
            IntegrateError::NonFinite {
                t,
                component,
                value,
                ..
            } => {
                let comp = if let Some(mark) = cl.control_fault() {
                    return self.non_finite(mark.t, Component::Control(mark.index), mark.value);
                } else if component < self.n || !integrated_memory {
                    Component::State(component)
                } else {
                    Self::memory_component(cl, component - self.n)
                };
                self.non_finite(t, comp, value)
            }
            IntegrateError::StepUnderflow { t, h, .. } => Fault::StepUnderflow { t, h },
            IntegrateError::StepBudgetExhausted { t, steps } => Fault::StepBudgetExhausted {
                t,
                steps,
                budget: "integrator",
            },
            other => Fault::Integrator {
                t: self.t_prev,
                source: other,
            },
        }
    }

    /// Checks after an accepted step: finiteness (`check_memory`: the memory part too). On a
    /// fault the state before the step is restored.
    fn finite_check<P: Plant<f64>, C: Controller<f64>>(
        &mut self,
        cl: &ClosedLoop<P, C>,
        check_memory: bool,
    ) -> Result<(), Fault> {
        let n = self.n;
        let part = if check_memory {
            &self.y[..]
        } else {
            &self.y[..n]
        };
        if let Some((i, v)) = first_non_finite(part) {
            let f = if let Some(mark) = cl.control_fault() {
                self.non_finite(mark.t, Component::Control(mark.index), mark.value)
            } else if i < n {
                self.non_finite(self.t, Component::State(i), v)
            } else {
                self.non_finite(self.t, Self::memory_component(cl, i - n), v)
            };
            self.restore();
            return Err(f);
        }
        Ok(())
    }

    /// Checks after an accepted step: divergence, step and wall budgets.
    fn limits_check(&mut self) -> Result<(), Fault> {
        let n = self.n;
        let bound = self.opts.options().divergence_bound;
        let z = &self.y[..n];
        // ‖z‖ ≤ √n · max|z_i| (and the scaled `norm` rounds to at most (1 + nε) above it):
        // well inside the bound the norm itself is not needed. The decision is that of the
        // norm; only its divisions and square root are saved.
        let scale = z
            .iter()
            .fold(0.0f64, |s, x| if x.abs() > s { x.abs() } else { s });
        if !(scale * self.sqrt_n_slack <= bound) {
            let zn = norm(z);
            if zn > bound {
                return Err(Fault::Diverged {
                    t: self.t,
                    norm: zn,
                    bound,
                });
            }
        }
        if self.steps >= self.opts.options().max_steps {
            return Err(Fault::StepBudgetExhausted {
                t: self.t,
                steps: self.steps,
                budget: "simulation",
            });
        }
        if self.steps % WALL_CHECK_EVERY == 0 {
            if let Some(budget) = self.opts.options().max_wall_seconds {
                let elapsed = self.started.elapsed().as_secs_f64();
                if elapsed > budget {
                    return Err(Fault::WallBudgetExhausted {
                        t: self.t,
                        elapsed,
                        budget,
                    });
                }
            }
        }
        Ok(())
    }

    /// Records the grid point at the current time; returns the observer's verdict.
    fn record_point(&mut self, u: &[f64], s: &[f64]) -> Flow {
        let n = self.n;
        self.record.push(self.t, &self.y[..n], u, s, &self.y[n..]);
        if let Some(obs) = self.observer.as_mut() {
            let sample = Sample {
                index: self.record.len() - 1,
                t: self.t,
                z: &self.y[..n],
                u,
                s,
                w: &self.y[n..],
            };
            obs(&sample)
        } else {
            Flow::Continue
        }
    }

    /// Sets the time after a successful step, snapping onto `target` when within `tol`.
    /// Returns an error when the stepper made no progress.
    fn accept_time(&mut self, tn: f64, target: f64, tol: f64) -> Result<(), Fault> {
        if tn.is_nan() || tn <= self.t_prev {
            self.restore();
            return Err(Fault::StepUnderflow {
                t: self.t,
                h: tn - self.t,
            });
        }
        self.t = if target - tn <= tol { target } else { tn };
        Ok(())
    }

    fn continuous<P: Plant<f64>, C: Controller<f64>, St: Stepper>(
        &mut self,
        cl: &mut ClosedLoop<P, C>,
        stepper: &mut St,
    ) -> StopReason {
        let n = self.n;
        let n_grid = self.opts.grid_points() as u64;
        let dt_out = self.opts.options().dt_out;
        let state_checked = stepper.keeps_state_finite();
        let mut kg: u64 = 0;
        loop {
            // grid point due at the current time
            if self.opts.grid_time(kg) <= self.t + self.tol(dt_out) {
                self.controller_evals += 1;
                cl.clear_control_fault();
                cl.evaluate(self.t, &self.y);
                if let Some(f) = cl.controller_fault() {
                    self.t_prev = self.t;
                    self.y_prev.copy_from_slice(&self.y);
                    return StopReason::Fault(f);
                }
                let (u, s) = cl.output();
                if let Some((i, v)) = first_non_finite(u) {
                    self.t_prev = self.t;
                    self.y_prev.copy_from_slice(&self.y);
                    return StopReason::Fault(self.non_finite(self.t, Component::Control(i), v));
                }
                if self.record_point(u, s) == Flow::Stop {
                    return StopReason::Observer { t: self.t };
                }
                kg += 1;
                if kg >= n_grid {
                    return StopReason::Completed;
                }
            }
            let target = self.opts.grid_time(kg);
            let tol = self.tol(dt_out);
            while target - self.t > tol {
                self.y_prev.copy_from_slice(&self.y);
                self.t_prev = self.t;
                cl.clear_control_fault();
                let res = stepper.step(cl, self.t, &mut self.y, target);
                self.steps += 1;
                // a controller fault in any stage (its u was NaN) takes precedence
                if let Some(f) = cl.controller_fault() {
                    self.restore();
                    return StopReason::Fault(f);
                }
                match res {
                    Ok(tn) => {
                        if let Err(f) = self.accept_time(tn, target, tol) {
                            return StopReason::Fault(f);
                        }
                    }
                    Err(e) => {
                        let f = self.map_integrate_error(e, cl, true);
                        self.restore();
                        return StopReason::Fault(f);
                    }
                }
                // non-finite states before the projection (a clamp could hide them); a stepper
                // that checks its new state has returned an error instead
                if !state_checked {
                    if let Err(f) = self.finite_check(cl, true) {
                        return StopReason::Fault(f);
                    }
                }
                cl.project(&mut self.y);
                if let Some((i, v)) = first_non_finite(&self.y[n..]) {
                    let f = self.non_finite(self.t, Self::memory_component(cl, i), v);
                    self.restore();
                    return StopReason::Fault(f);
                }
                if let Err(f) = self.limits_check() {
                    return StopReason::Fault(f);
                }
            }
            self.t = target;
        }
    }

    fn sampled<P: Plant<f64>, C: Controller<f64>, St: Stepper>(
        &mut self,
        cl: &mut ClosedLoop<P, C>,
        stepper: &mut St,
        ts: f64,
        substeps: usize,
    ) -> StopReason {
        let n = self.n;
        let n_grid = self.opts.grid_points() as u64;
        let n_si = self.opts.sample_intervals();
        let dt_out = self.opts.options().dt_out;
        let hsub = ts / substeps as f64;
        let spacing = dt_out.min(hsub);
        let state_checked = stepper.keeps_state_finite();
        let mut kg: u64 = 0;
        let mut ks: u64 = 0;
        let mut t_sample = self.opts.options().t0;
        loop {
            let tol = self.tol(spacing);
            // sample instant due: advance the memory over the elapsed period, then sample
            if ks <= n_si && self.opts.sample_time(ks) <= self.t + tol {
                self.t_prev = self.t;
                self.y_prev.copy_from_slice(&self.y);
                if ks > 0 {
                    cl.advance_memory(self.t - t_sample, &mut self.y[n..]);
                    if let Some((i, v)) = first_non_finite(&self.y[n..]) {
                        let f = self.non_finite(self.t, Self::memory_component(cl, i), v);
                        self.restore();
                        return StopReason::Fault(f);
                    }
                    self.y_prev.copy_from_slice(&self.y);
                }
                self.controller_evals += 1;
                let (z, w) = self.y.split_at(n);
                cl.clear_control_fault();
                let bad_u = cl.sample(self.t, z, w);
                if let Some(f) = cl.controller_fault() {
                    return StopReason::Fault(f);
                }
                if let Some((i, v)) = bad_u {
                    return StopReason::Fault(self.non_finite(self.t, Component::Control(i), v));
                }
                if let Some((i, v)) = first_non_finite(cl.held().2) {
                    // ẇ non-finite: the memory would be NaN after the next advance
                    return StopReason::Fault(self.non_finite(
                        self.t,
                        Self::memory_component(cl, i),
                        v,
                    ));
                }
                t_sample = self.t;
                ks += 1;
            }
            if self.opts.grid_time(kg) <= self.t + tol {
                let (u, s, _) = cl.held();
                if self.record_point(u, s) == Flow::Stop {
                    return StopReason::Observer { t: self.t };
                }
                kg += 1;
                if kg >= n_grid {
                    return StopReason::Completed;
                }
            }
            let mut target = self.opts.grid_time(kg);
            if ks <= n_si {
                target = target.min(self.opts.sample_time(ks));
            }
            let j = ((self.t - t_sample) / hsub + 1e-9).floor() + 1.0;
            if j < substeps as f64 {
                target = target.min(t_sample + j * hsub);
            }
            while target - self.t > tol {
                self.y_prev.copy_from_slice(&self.y);
                self.t_prev = self.t;
                let res = {
                    let mut sys = cl.held_plant();
                    stepper.step(&mut sys, self.t, &mut self.y[..n], target)
                };
                self.steps += 1;
                match res {
                    Ok(tn) => {
                        if let Err(f) = self.accept_time(tn, target, tol) {
                            return StopReason::Fault(f);
                        }
                    }
                    Err(e) => {
                        let f = self.map_integrate_error(e, cl, false);
                        self.restore();
                        return StopReason::Fault(f);
                    }
                }
                if !state_checked {
                    if let Err(f) = self.finite_check(cl, false) {
                        return StopReason::Fault(f);
                    }
                }
                if let Err(f) = self.limits_check() {
                    return StopReason::Fault(f);
                }
            }
            self.t = target;
        }
    }
}

/// The event-located continuous loop through the sliding mode ([`Simulation::run_filippov`]).
impl<R: GridSink> Run<'_, R> {
    fn filippov<P: Plant<f64>, C: Controller<f64>>(
        &mut self,
        cl: &mut ClosedLoop<P, C>,
        dp: &mut DormandPrince,
        fil: &mut Filippov,
        fo: &FilippovOptions,
    ) -> StopReason {
        let stop = self.filippov_loop(cl, dp, fil, fo);
        self.extra_rhs += fil.plant_evals;
        self.controller_evals += fil.controller_evals;
        stop
    }

    /// s (m = 1: its only component) at `(t, y)` by a controller evaluation.
    fn s_scalar<P: Plant<f64>, C: Controller<f64>>(
        &mut self,
        cl: &mut ClosedLoop<P, C>,
        t: f64,
        y: &[f64],
    ) -> f64 {
        self.controller_evals += 1;
        cl.evaluate(t, y).1[0]
    }

    fn push_event(&mut self, t: f64, kind: EventKind, value: f64, max: usize) -> Result<(), Fault> {
        let events = self.events.get_or_insert_with(Vec::new);
        events.push(SlidingEvent { t, kind, value });
        let k = events.len();
        if k >= max {
            return Err(too_many_events(t, k));
        }
        Ok(())
    }

    /// Tries to enter the sliding motion at the current point (ρ ≤ ε already checked): the
    /// sliding condition with margin on a copy, then projection and σ = σ_eq on `y`.
    fn try_enter<P: Plant<f64>, C: Controller<f64>>(
        &mut self,
        cl: &mut ClosedLoop<P, C>,
        fil: &mut Filippov,
        fo: &FilippovOptions,
        rho: f64,
    ) -> Result<bool, Fault> {
        let mut yt = self.y.clone();
        fil.project_z(cl, self.t, &mut yt);
        if !fil.set_sigma_eq(cl, self.t, &mut yt) {
            return Ok(false);
        }
        match fil.condition(cl, self.t, &yt) {
            Some(c) if c <= 1.0 - fo.entry_margin => {
                self.y.copy_from_slice(&yt);
                self.push_event(self.t, EventKind::EnterSliding, rho, fo.max_events)?;
                Ok(true)
            }
            _ => Ok(false),
        }
    }

    fn filippov_loop<P: Plant<f64>, C: Controller<f64>>(
        &mut self,
        cl: &mut ClosedLoop<P, C>,
        dp: &mut DormandPrince,
        fil: &mut Filippov,
        fo: &FilippovOptions,
    ) -> StopReason {
        let m = cl.input_dim();
        let n_grid = self.opts.grid_points() as u64;
        let dt_out = self.opts.options().dt_out;
        let eps_enter = fo.entry_time * fil.k2();
        let mut yt = vec![0.0; self.y.len()];
        let mut kg: u64 = 0;
        let mut sliding = false;
        let mut s_prev = if m == 1 {
            self.s_scalar(cl, self.t, &self.y.clone())
        } else {
            0.0
        };
        let y0 = self.y.clone();
        let mut rho_prev = fil.residual(cl, self.t, &y0);
        if rho_prev <= eps_enter {
            match self.try_enter(cl, fil, fo, rho_prev) {
                Ok(e) => sliding = e,
                Err(f) => return StopReason::Fault(f),
            }
        }
        loop {
            if self.opts.grid_time(kg) <= self.t + self.tol(dt_out) {
                self.controller_evals += 1;
                cl.clear_control_fault();
                let yc = self.y.clone();
                let (u, s): (Vec<f64>, Vec<f64>) = if sliding {
                    fil.residual(cl, self.t, &yc);
                    let (u, s) = fil.output();
                    (u.to_vec(), s.to_vec())
                } else {
                    let (u, s) = cl.evaluate(self.t, &yc);
                    (u.to_vec(), s.to_vec())
                };
                if let Some(f) = cl.controller_fault() {
                    self.t_prev = self.t;
                    self.y_prev.copy_from_slice(&self.y);
                    return StopReason::Fault(f);
                }
                if let Some((i, v)) = first_non_finite(&u) {
                    self.t_prev = self.t;
                    self.y_prev.copy_from_slice(&self.y);
                    return StopReason::Fault(self.non_finite(self.t, Component::Control(i), v));
                }
                if self.record_point(&u, &s) == Flow::Stop {
                    return StopReason::Observer { t: self.t };
                }
                kg += 1;
                if kg >= n_grid {
                    return StopReason::Completed;
                }
            }
            let target = self.opts.grid_time(kg);
            let tol = self.tol(dt_out);
            while target - self.t > tol {
                self.y_prev.copy_from_slice(&self.y);
                self.t_prev = self.t;
                cl.clear_control_fault();
                if !sliding {
                    let res = dp.step(cl, self.t, &mut self.y, target);
                    self.steps += 1;
                    if let Some(f) = cl.controller_fault() {
                        self.restore();
                        return StopReason::Fault(f);
                    }
                    match res {
                        Ok(tn) => {
                            if let Err(f) = self.accept_time(tn, target, tol) {
                                return StopReason::Fault(f);
                            }
                        }
                        Err(e) => {
                            let f = self.map_integrate_error(e, cl, true);
                            self.restore();
                            return StopReason::Fault(f);
                        }
                    }
                    if let Err(f) = self.finite_check(cl, true) {
                        return StopReason::Fault(f);
                    }
                    cl.project(&mut self.y);
                    let (t0, h) = dp
                        .dense_step()
                        .unwrap_or((self.t_prev, self.t - self.t_prev));
                    let mut theta_end = 1.0;
                    // m = 1: a sign change of s inside the step is located and the step cut there
                    if m == 1 {
                        let yc = self.y.clone();
                        let mut sb = self.s_scalar(cl, self.t, &yc);
                        if s_prev != 0.0 && (sb == 0.0 || sb.signum() != s_prev.signum()) {
                            let sg = -s_prev.signum();
                            let (_, hi) = bisect(
                                |th| {
                                    dense(dp, th, &mut yt);
                                    sg * self.s_scalar(cl, t0 + th * h, &yt.clone())
                                },
                                h,
                                t0,
                            );
                            if hi < 1.0 {
                                dense(dp, hi, &mut self.y);
                                self.t = t0 + hi * h;
                                cl.project(&mut self.y);
                                theta_end = hi;
                                let yc = self.y.clone();
                                sb = self.s_scalar(cl, self.t, &yc);
                            }
                            let yc = self.y.clone();
                            let rate = fil.residual(cl, self.t, &yc);
                            // a sign change found again at the located time (rounding of s
                            // there) is the same crossing: recorded once
                            let same =
                                self.events
                                    .as_ref()
                                    .and_then(|e| e.last())
                                    .is_some_and(|e| {
                                        e.kind == EventKind::Crossing
                                            && (self.t - e.t).abs()
                                                <= 64.0 * f64::EPSILON * self.t.abs().max(1.0)
                                    });
                            if !same {
                                if let Err(f) = self.push_event(
                                    self.t,
                                    EventKind::Crossing,
                                    rate,
                                    fo.max_events,
                                ) {
                                    return StopReason::Fault(f);
                                }
                            }
                        }
                        s_prev = sb;
                    }
                    let yc = self.y.clone();
                    let mut rho = fil.residual(cl, self.t, &yc);
                    if rho <= eps_enter {
                        if rho_prev > eps_enter {
                            // the first point of the step with ρ below the threshold
                            let (_, hi) = bisect(
                                |th| {
                                    dense(dp, th * theta_end, &mut yt);
                                    let yc = yt.clone();
                                    eps_enter - fil.residual(cl, t0 + th * theta_end * h, &yc)
                                },
                                h * theta_end,
                                t0,
                            );
                            if hi < 1.0 {
                                dense(dp, hi * theta_end, &mut self.y);
                                self.t = t0 + hi * theta_end * h;
                                cl.project(&mut self.y);
                                let yc = self.y.clone();
                                rho = fil.residual(cl, self.t, &yc);
                            }
                        }
                        match self.try_enter(cl, fil, fo, rho) {
                            Ok(e) => sliding = e,
                            Err(f) => return StopReason::Fault(f),
                        }
                    }
                    rho_prev = rho;
                } else {
                    fil.failed = false;
                    let res = {
                        let mut sys = SlidingSystem { cl, f: fil };
                        dp.step(&mut sys, self.t, &mut self.y, target)
                    };
                    self.steps += 1;
                    let leave_at_start =
                        fil.failed || res.is_err() || cl.controller_fault().is_some();
                    if !leave_at_start {
                        let tn = res.unwrap_or(self.t);
                        if let Err(f) = self.accept_time(tn, target, tol) {
                            return StopReason::Fault(f);
                        }
                    }
                    let mut ok = !leave_at_start;
                    if ok {
                        let t = self.t;
                        fil.project_z(cl, t, &mut self.y);
                        ok = fil.set_sigma_eq(cl, t, &mut self.y);
                    }
                    if !ok {
                        // no equivalent σ (or the step failed): resume the free motion at the
                        // step start
                        self.restore();
                        cl.clear_control_fault();
                        sliding = false;
                        if let Err(f) = self.push_event(
                            self.t,
                            EventKind::LeaveSliding,
                            f64::NAN,
                            fo.max_events,
                        ) {
                            return StopReason::Fault(f);
                        }
                        s_prev = 0.0;
                        rho_prev = 0.0;
                        continue;
                    }
                    let yc = self.y.clone();
                    let c_end = fil.condition(cl, self.t, &yc);
                    if !matches!(c_end, Some(c) if c <= 1.0) {
                        let (t0, h) = dp
                            .dense_step()
                            .unwrap_or((self.t_prev, self.t - self.t_prev));
                        let (lo, _) = bisect(
                            |th| {
                                dense(dp, th, &mut yt);
                                let tt = t0 + th * h;
                                fil.project_z(cl, tt, &mut yt);
                                let yc = yt.clone();
                                fil.condition(cl, tt, &yc).map_or(1.0, |c| c - 1.0)
                            },
                            h,
                            t0,
                        );
                        dense(dp, lo, &mut self.y);
                        self.t = if lo > 0.0 { t0 + lo * h } else { self.t_prev };
                        if lo == 0.0 {
                            self.y.copy_from_slice(&self.y_prev);
                        }
                        let t = self.t;
                        fil.project_z(cl, t, &mut self.y);
                        let yc = self.y.clone();
                        let c = fil.condition(cl, t, &yc).unwrap_or(f64::NAN);
                        fil.set_sigma_eq(cl, t, &mut self.y);
                        sliding = false;
                        if let Err(f) =
                            self.push_event(t, EventKind::LeaveSliding, c, fo.max_events)
                        {
                            return StopReason::Fault(f);
                        }
                        s_prev = 0.0;
                        rho_prev = 0.0;
                    }
                    if let Err(f) = self.finite_check(cl, true) {
                        return StopReason::Fault(f);
                    }
                    cl.project(&mut self.y);
                }
                if let Err(f) = self.limits_check() {
                    return StopReason::Fault(f);
                }
            }
            self.t = target;
        }
    }
}
