//! The checked `[sweep]` table of a scenario file.
//!
//! Every range is `[lo, hi]` with `lo ≤ hi`, drawn uniformly per run. The table is optional;
//! `smc run` ignores it, `smc sweep` draws from it (a scenario without it gives identical runs).

use crate::raw::RawSweep;
use crate::spec::{
    PlantSpec, ScenarioError, SimulationSpec, Source, SweepSpec, UncertaintySpec,
    DEFAULT_SUCCESS_NORM,
};

fn range(
    src: &Source,
    key: &str,
    v: Option<Vec<f64>>,
    positive: bool,
) -> Result<Option<(f64, f64)>, ScenarioError> {
    let Some(v) = v else { return Ok(None) };
    if v.len() != 2 {
        return Err(src.invalid(
            key,
            format!(
                "expected a range [lo, hi] of 2 numbers, got {} entries",
                v.len()
            ),
        ));
    }
    let (lo, hi) = (v[0], v[1]);
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(src.invalid(key, format!("must be finite, got [{lo}, {hi}]")));
    }
    if lo > hi {
        return Err(src.invalid(key, format!("needs lo <= hi, got [{lo}, {hi}]")));
    }
    if positive && lo <= 0.0 {
        return Err(src.invalid(key, format!("must be > 0, got lo = {lo}")));
    }
    Ok(Some((lo, hi)))
}

/// Checks the raw `[sweep]` table against the rest of the scenario (n, uncertainty, mode).
pub fn validate_spec(
    raw: Option<RawSweep>,
    src: &Source,
    plant: &PlantSpec,
    uncertainty: &UncertaintySpec,
    simulation: &SimulationSpec,
) -> Result<Option<SweepSpec>, ScenarioError> {
    let Some(r) = raw else { return Ok(None) };
    let (n, _) = plant.dims();
    let initial_state = match (r.initial_state_min, r.initial_state_max) {
        (None, None) => None,
        (Some(_), None) => {
            return Err(src.invalid(
                "sweep",
                "missing key `initial_state_max` (given `initial_state_min`)",
            ))
        }
        (None, Some(_)) => {
            return Err(src.invalid(
                "sweep",
                "missing key `initial_state_min` (given `initial_state_max`)",
            ))
        }
        (Some(lo), Some(hi)) => {
            for (key, v) in [
                ("sweep.initial_state_min", &lo),
                ("sweep.initial_state_max", &hi),
            ] {
                if v.len() != n {
                    return Err(src.invalid(
                        key,
                        format!("expected {n} entries (n = {n}), got {}", v.len()),
                    ));
                }
                if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                    return Err(
                        src.invalid(format!("{key}[{i}]"), format!("must be finite, got {x}"))
                    );
                }
            }
            if let Some(i) = (0..n).find(|&i| lo[i] > hi[i]) {
                return Err(src.invalid(
                    format!("sweep.initial_state_min[{i}]"),
                    format!(
                        "must be <= initial_state_max[{i}] = {}, got {}",
                        hi[i], lo[i]
                    ),
                ));
            }
            Some((lo, hi))
        }
    };
    let uncertainty_scale = range(src, "sweep.uncertainty_scale", r.uncertainty_scale, false)?;
    let disturbance_frequency_scale = range(
        src,
        "sweep.disturbance_frequency_scale",
        r.disturbance_frequency_scale,
        true,
    )?;
    if matches!(uncertainty, UncertaintySpec::None) {
        for (key, given) in [
            ("sweep.uncertainty_scale", uncertainty_scale.is_some()),
            (
                "sweep.disturbance_frequency_scale",
                disturbance_frequency_scale.is_some(),
            ),
        ] {
            if given {
                return Err(src.invalid(key, "the scenario has no [uncertainty] to scale"));
            }
        }
    }
    let measurement_noise_std = match r.measurement_noise_std {
        None => 0.0,
        Some(x) if x.is_finite() && x >= 0.0 => x,
        Some(x) => {
            return Err(src.invalid(
                "sweep.measurement_noise_std",
                format!("must be a finite number >= 0, got {x}"),
            ))
        }
    };
    let ts = range(src, "sweep.ts", r.ts, true)?;
    if let Some((_, hi)) = ts {
        if hi > simulation.t_final {
            return Err(src.invalid(
                "sweep.ts",
                format!("must be <= t_final = {}, got hi = {hi}", simulation.t_final),
            ));
        }
    }
    let parameter_mismatch = match r.parameter_mismatch {
        None => 0.0,
        Some(x) if x.is_finite() && (0.0..1.0).contains(&x) => x,
        Some(x) => {
            return Err(src.invalid(
                "sweep.parameter_mismatch",
                format!("must lie in [0, 1) (a relative mismatch, 0.2 = ±20 %), got {x}"),
            ))
        }
    };
    let success_norm = match r.success_norm {
        None => DEFAULT_SUCCESS_NORM,
        Some(x) if x.is_finite() && x > 0.0 => x,
        Some(x) => {
            return Err(src.invalid(
                "sweep.success_norm",
                format!("must be a finite number > 0, got {x}"),
            ))
        }
    };
    Ok(Some(SweepSpec {
        initial_state,
        uncertainty_scale,
        disturbance_frequency_scale,
        measurement_noise_std,
        ts,
        parameter_mismatch,
        success_norm,
    }))
}
