//! Assumptions 1–2 of the paper on the plant's pair, checked when a scenario is parsed, so that a
//! design the theory excludes is bad input (exit code 2 in `smc`) instead of a run.

use nalgebra::DMatrix;
use smc_linalg::{check_controllable, input_rank, Tolerance};

use crate::spec::{Mat, PlantSpec, Scenario, ScenarioError, Source};

fn dmat(m: &Mat) -> DMatrix<f64> {
    DMatrix::from_row_slice(m.rows, m.cols, &m.data)
}

/// Assumption 2 (rank B = m) and Assumption 1 ((A, B) controllable, PBH test per eigenvalue)
/// for `plant.a`, `plant.b`. The messages carry the numbers of smc-linalg's reports (the
/// failing eigenvalue, its PBH rank, σ_min and the tolerance).
fn linear_pair(src: &Source, a: &Mat, b: &Mat) -> Result<(), ScenarioError> {
    let (am, bm) = (dmat(a), dmat(b));
    input_rank(&bm, Tolerance::Auto)
        .and_then(|r| r.check())
        .map_err(|e| src.rejected("plant.b", e))?;
    check_controllable(&am, &bm, Tolerance::Auto)
        .map_err(|e| src.rejected_in("plant.a", "Assumption 1 fails", e))?;
    Ok(())
}

/// Assumption 1 for the named systems (duffing, lorenz, chen, hyper-rossler), whose parameters
/// may make the pair uncontrollable (e.g. Lorenz with `a = 0`: z1 never sees the input). The
/// pair (A*, B*) is the builder's (`crate::build::pair`); reported at `plant`.
fn named_system(sc: &Scenario) -> Result<(), ScenarioError> {
    if matches!(sc.plant, PlantSpec::Linear { .. }) {
        return Ok(()); // checked on the matrices as given, see `linear_pair`
    }
    let (a, b) = super::pair(sc)?;
    check_controllable(&a, &b, Tolerance::Auto).map_err(|e| {
        let context = if matches!(sc.plant, PlantSpec::Custom(_)) {
            "Assumption 1 fails for the linearization of system = \"custom\" at z = 0 \
             (A* = ∂f/∂z, B* = [0; B2] at t = 0, z = 0)"
                .to_string()
        } else {
            format!(
                "Assumption 1 fails for system = \"{}\" with these parameters",
                sc.plant.name()
            )
        };
        sc.source.rejected_in("plant", &context, e)
    })?;
    Ok(())
}

/// Assumption 1 for the linearization `(A* + T ∂f/∂x T⁻¹, B*)` at z = 0 of a linear plant
/// with an expression nonlinearity `plant.f` (the pair the design checks use), at `plant.f`.
fn linearized_linear(sc: &Scenario) -> Result<(), ScenarioError> {
    let PlantSpec::Linear {
        nonlinearity: crate::spec::Nonlinearity::Expression(e),
        ..
    } = &sc.plant
    else {
        return Ok(());
    };
    if e.f.is_none() {
        return Ok(());
    }
    let (a, b) = super::pair(sc)?;
    check_controllable(&a, &b, Tolerance::Auto).map_err(|err| {
        sc.source.rejected_in(
            "plant.f",
            "Assumption 1 fails for the linearization at x = 0 (A* + T ∂f/∂x T⁻¹, B*) of the plant with f",
            err,
        )
    })?;
    Ok(())
}

/// Assumptions 1–2 for the scenario's plant: on the matrices as given (`plant.a`, `plant.b`),
/// or on the named system's (A*, B*) with the file's parameters (`plant`).
pub fn check_assumptions(sc: &Scenario) -> Result<(), ScenarioError> {
    match &sc.plant {
        // Given outside regular form: the file's (A, B) at its keys, then (A*, B*) (the same
        // verdicts in exact arithmetic, T being invertible; checked so rounding cannot hide).
        PlantSpec::Linear {
            a,
            b,
            transform: Some(t),
            ..
        } => {
            super::check_linear_expressions(sc)?;
            linear_pair(&sc.source, &t.a_x, &t.b_x)?;
            linear_pair(&sc.source, a, b)?;
            linearized_linear(sc)
        }
        PlantSpec::Linear { a, b, .. } => {
            super::check_linear_expressions(sc)?;
            linear_pair(&sc.source, a, b)?;
            linearized_linear(sc)
        }
        // The caller's model is checked when the controller is built around it.
        PlantSpec::External { .. } => Ok(()),
        // finite at z(0) first (the linearization needs finite values), then Assumption 1 on
        // the linearization at z = 0
        PlantSpec::Custom(_) => {
            super::check_custom(sc)?;
            named_system(sc)
        }
        _ => named_system(sc),
    }
}
