//! Validation: raw (serde) tables → the checked types of [`crate::spec`], one function per
//! table. Checks ranges, shapes and cross-key rules, and reports each problem at its dotted key
//! with the file position. Assumptions 1–2 (which need the plant's (A*, B*)) are checked by
//! the builder afterwards ([`crate::build::check_assumptions`]), so this module does not depend
//! on it.

mod controller;
pub(crate) mod custom;
mod plant;
mod simulation;
mod surface;
mod sweep;

use crate::raw::{RawMatrix, RawScenario};
use crate::spec::{num, ControllerSpec, Mat, Scenario, ScenarioError, Source};

pub(crate) use controller::control_error;
pub(crate) use simulation::check_budget;
pub(crate) use sweep::validate_spec;

struct V<'a> {
    src: &'a Source,
}

impl V<'_> {
    fn finite(&self, key: &str, x: f64) -> Result<f64, ScenarioError> {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self
                .src
                .invalid(key, format!("must be a finite number, got {}", num(x))))
        }
    }
    fn positive(&self, key: &str, x: f64) -> Result<f64, ScenarioError> {
        let x = self.finite(key, x)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self
                .src
                .invalid(key, format!("must be > 0, got {}", num(x))))
        }
    }
    fn nonneg(&self, key: &str, x: f64) -> Result<f64, ScenarioError> {
        let x = self.finite(key, x)?;
        if x >= 0.0 {
            Ok(x)
        } else {
            Err(self
                .src
                .invalid(key, format!("must be >= 0, got {}", num(x))))
        }
    }
    fn opt_finite(&self, key: &str, x: Option<f64>, default: f64) -> Result<f64, ScenarioError> {
        x.map_or(Ok(default), |x| self.finite(key, x))
    }
    fn opt_positive(&self, key: &str, x: Option<f64>, default: f64) -> Result<f64, ScenarioError> {
        x.map_or(Ok(default), |x| self.positive(key, x))
    }
    fn opt_nonneg(&self, key: &str, x: Option<f64>, default: f64) -> Result<f64, ScenarioError> {
        x.map_or(Ok(default), |x| self.nonneg(key, x))
    }
    /// A matrix of exactly `rows`×`cols` (`None` = any size, fixed by the first row).
    fn matrix(
        &self,
        key: &str,
        m: &RawMatrix,
        rows: Option<usize>,
        cols: Option<usize>,
    ) -> Result<Mat, ScenarioError> {
        let r = m.len();
        if r == 0 {
            return Err(self.src.invalid(
                key,
                "matrix has no rows (write it as an array of rows, e.g. [[1.0, 2.0]])",
            ));
        }
        let c = m[0].len();
        if let Some(want) = rows {
            if r != want {
                return Err(self.src.invalid(
                    key,
                    format!("expected {want} rows{}, got {r}", shape_hint(rows, cols)),
                ));
            }
        }
        for (i, row) in m.iter().enumerate() {
            let want = cols.unwrap_or(c);
            if row.len() != want {
                return Err(self.src.invalid(
                    format!("{key}[{i}]"),
                    format!(
                        "row {i} has {} columns, expected {want}{}",
                        row.len(),
                        shape_hint(rows, cols)
                    ),
                ));
            }
            for (j, &x) in row.iter().enumerate() {
                self.finite(&format!("{key}[{i}][{j}]"), x)?;
            }
        }
        if c == 0 {
            return Err(self.src.invalid(key, "matrix has no columns"));
        }
        Ok(Mat {
            rows: r,
            cols: c,
            data: m.iter().flatten().copied().collect(),
        })
    }
    fn choice<'s>(
        &self,
        key: &str,
        s: &'s str,
        allowed: &[&str],
    ) -> Result<&'s str, ScenarioError> {
        if allowed.contains(&s) {
            Ok(s)
        } else {
            Err(self.src.invalid(
                key,
                format!(
                    "unknown value \"{s}\", expected one of: {}",
                    allowed.join(", ")
                ),
            ))
        }
    }
}

fn shape_hint(rows: Option<usize>, cols: Option<usize>) -> String {
    match (rows, cols) {
        (Some(r), Some(c)) => format!(" (shape must be {r}×{c})"),
        _ => String::new(),
    }
}

/// Longest scenario `name` (it goes into every figure title and file report).
pub const MAX_NAME_CHARS: usize = 200;

/// Checks a parsed file table by table into a [`Scenario`] (Assumptions 1–2 excepted).
pub(crate) fn validate(raw: RawScenario, source: Source) -> Result<Scenario, ScenarioError> {
    let v = V { src: &source };
    let plant = plant::plant(&v, raw.plant)?;
    let (n, m) = plant.dims();
    let uncertainty = plant::uncertainty(&v, raw.uncertainty, &plant)?;
    let surface = surface::surface(&v, raw.surface, &raw.controller, m, n - m)?;
    let controller = controller::controller(&v, raw.controller, n, m, raw.simulation.t_final)?;
    let actuator = simulation::actuator(&v, raw.actuator)?;
    // [simulation] before the integrator: h_max defaults to dt_out.
    let simulation = simulation::simulation(&v, raw.simulation, &plant)?;
    let sliding = simulation::sliding(&v, raw.integrator.as_ref(), &simulation)?;
    if sliding.is_some()
        && !matches!(
            controller,
            ControllerSpec::PaperAsta { .. } | ControllerSpec::Sta { .. } | ControllerSpec::Msta(_)
        )
    {
        return Err(source.invalid(
            "integrator.sliding",
            "\"filippov\" needs a super-twisting-type law: controller.law = \"paper-asta\", \"sta\" or \"msta\"",
        ));
    }
    let integrator = simulation::integrator(&v, raw.integrator, &simulation)?;
    if simulation.discretisation == crate::spec::Discretisation::Implicit
        && matches!(
            controller,
            crate::spec::ControllerSpec::TsmcLmi { .. }
                | crate::spec::ControllerSpec::SmcNdo { .. }
        )
    {
        return Err(source.invalid(
            "simulation.discretisation",
            format!(
                "\"implicit\" is available for the reaching laws of eq. (26) (paper-asta, msta, sta, \
                 shtessel-asta, smc-sign, smc-sat, smc-tanh), not for law = \"{}\"",
                controller.law()
            ),
        ));
    }
    let sweep = validate_spec(raw.sweep, &source, &plant, &uncertainty, &simulation)?;
    if let (Some(_), Some(sw)) = (&sliding, &sweep) {
        // the event-located integration is continuous-time and locates the events of the
        // controller's own s: no random sample period, no noisy measurement of z
        if sw.ts.is_some() {
            return Err(source.invalid(
                "sweep.ts",
                "a random sample period makes the runs sampled-data; integrator.sliding = \"filippov\" needs continuous mode",
            ));
        }
        if sw.measurement_noise_std > 0.0 {
            return Err(source.invalid(
                "sweep.measurement_noise_std",
                "measurement noise is not supported with integrator.sliding = \"filippov\" (the sliding motion is located on the noise-free s)",
            ));
        }
    }
    let name = match raw.name {
        Some(n) if n.chars().count() > MAX_NAME_CHARS => {
            return Err(source.invalid(
                "name",
                format!(
                    "is {} characters long, more than the maximum {MAX_NAME_CHARS} (it titles every figure)",
                    n.chars().count()
                ),
            ))
        }
        Some(n) if !n.trim().is_empty() => n,
        Some(_) => return Err(source.invalid("name", "must not be empty")),
        None => source
            .file
            .file_stem()
            .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned()),
    };
    let sc = Scenario {
        name,
        description: raw.description.unwrap_or_default(),
        n,
        m,
        plant,
        uncertainty,
        surface,
        controller,
        actuator,
        integrator,
        sliding,
        simulation,
        sweep,
        source,
    };
    check_budget(&sc, "simulation.dt_out")?;
    Ok(sc)
}
