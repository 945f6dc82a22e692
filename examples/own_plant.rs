//! "Bring your own plant": a planar two-link manipulator under the paper's controller, from
//! the model to a Lyapunov property test. Walkthrough in `docs/own-plant.md`; the test
//! `tests/own_plant.rs` runs [`walkthrough`] and checks the numbers.
//!
//! Run with `cargo run --release --example own_plant`.
#![allow(dead_code)] // also compiled into tests/own_plant.rs and benches/own_plant.rs

use std::error::Error;

use nalgebra::{DMatrix, Matrix2, Vector2, U2, U4};
use proptest::test_runner::{Config, TestRunner};
use smc::control::{
    estimate_kappa, sliding_rate, KappaEstimate, PaperAsta, PaperAstaGains, Sampling,
    SlidingModeController, StateBox, Theorem2Lyapunov,
};
use smc::core::{ModelDims, NominalModel, Plant, PlantInput};
use smc::integrate::Rk4;
use smc::plant::{FnDisturbance, SurfaceScaled, UncertainPlant};
use smc::sim::{SimOptions, SimOutcome, Simulation};
use smc::surface::theorem1::{design, DesignTargets};
use smc::surface::{InitialState, NonlinearSurface};

// ---- 1. The plant -------------------------------------------------------------------------

/// Parameters of a planar two-link arm (uniform rods, angles from the horizontal).
#[derive(Clone, Copy, Debug)]
pub struct ArmParams {
    /// Link masses m1, m2 (kg).
    pub m: [f64; 2],
    /// Link lengths l1, l2 (m).
    pub l: [f64; 2],
    /// Distances of the centres of mass from the joints, lc1, lc2 (m).
    pub lc: [f64; 2],
    /// Moments of inertia about the centres of mass, I1, I2 (kg m²).
    pub inertia: [f64; 2],
    /// Gravity (m/s²).
    pub g: f64,
}

impl ArmParams {
    /// 1 kg, 1 m uniform rods: lc = l/2, I = m l²/12.
    pub const TEXTBOOK: Self = Self {
        m: [1.0, 1.0],
        l: [1.0, 1.0],
        lc: [0.5, 0.5],
        inertia: [1.0 / 12.0, 1.0 / 12.0],
        g: 9.81,
    };

    /// The inertia matrix M(q).
    pub fn mass(&self, q: Vector2<f64>) -> Matrix2<f64> {
        let ([m1, m2], [l1, _], [lc1, lc2], [i1, i2]) = (self.m, self.l, self.lc, self.inertia);
        let c2 = q[1].cos();
        let m11 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + i1 + i2;
        let m12 = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2;
        let m22 = m2 * lc2 * lc2 + i2;
        Matrix2::new(m11, m12, m12, m22)
    }

    /// Coriolis/centrifugal and gravity torques C(q, q̇)q̇ + g(q).
    pub fn bias(&self, q: Vector2<f64>, qd: Vector2<f64>) -> Vector2<f64> {
        let ([m1, m2], [l1, _], [lc1, lc2], g) = (self.m, self.l, self.lc, self.g);
        let h = -m2 * l1 * lc2 * q[1].sin();
        let coriolis = Vector2::new(h * qd[1] * (2.0 * qd[0] + qd[1]), -h * qd[0] * qd[0]);
        let c1 = q[0].cos();
        let c12 = (q[0] + q[1]).cos();
        let gravity = Vector2::new(
            (m1 * lc1 + m2 * l1) * g * c1 + m2 * lc2 * g * c12,
            m2 * lc2 * g * c12,
        );
        coriolis + gravity
    }
}

/// The arm in the regular form of eq. (5) about a set point `q_ref`: `z1 = q − q_ref`,
/// `z2 = q̇`, input `u = M(q)⁻¹τ` (the applied torque is `τ = M(q)u`), so that
///
/// `ż1 = z2`, `ż2 = f(z) + u`, `f(z) = −M(q)⁻¹(C(q, q̇)q̇ + g(q))`, i.e. `A* = [0 I; 0 0]`,
/// `B* = [0; I]` (B2 = I, constant).
#[derive(Clone, Copy, Debug)]
pub struct TwoLinkArm {
    /// Physical parameters.
    pub p: ArmParams,
    /// The set point q_ref (rad).
    pub q_ref: [f64; 2],
}

impl TwoLinkArm {
    fn q(&self, z: &[f64]) -> (Vector2<f64>, Vector2<f64>) {
        let q = Vector2::new(z[0] + self.q_ref[0], z[1] + self.q_ref[1]);
        (q, Vector2::new(z[2], z[3]))
    }

    /// The torque τ = M(q)u that realises the input u at state z.
    pub fn torque(&self, z: &[f64], u: &[f64]) -> Vector2<f64> {
        self.p.mass(self.q(z).0) * Vector2::new(u[0], u[1])
    }
}

impl NominalModel<f64> for TwoLinkArm {
    fn state_dim(&self) -> usize {
        4
    }
    fn input_dim(&self) -> usize {
        2
    }
    fn drift(&self, _t: f64, z: &[f64], out: &mut [f64]) {
        let (q, qd) = self.q(z);
        let f = -self
            .p
            .mass(q)
            .lu()
            .solve(&self.p.bias(q, qd))
            .expect("M(q) is positive definite");
        out.copy_from_slice(&[z[2], z[3], f[0], f[1]]);
    }
    fn input_matrix(&self, out: &mut [f64]) {
        // B* = [0; I], column-major 4×2
        out.copy_from_slice(&[0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    }
}

/// Fixed sizes: n = 4, m = 2 (the controller takes its dimension types from here).
impl ModelDims for TwoLinkArm {
    type N = U4;
    type M = U2;
    fn dims(&self) -> (U4, U2) {
        (U4, U2)
    }
}

/// The set point and the start: from q = (0, 0) (both links horizontal) to q_ref.
pub const Q_REF: [f64; 2] = [std::f64::consts::FRAC_PI_4, -std::f64::consts::FRAC_PI_3];
/// z(0) = [q(0) − q_ref; q̇(0)].
pub const Z0: [f64; 4] = [-Q_REF[0], -Q_REF[1], 0.0, 0.0];

/// The arm with the textbook parameters about [`Q_REF`].
pub fn arm() -> TwoLinkArm {
    TwoLinkArm {
        p: ArmParams::TEXTBOOK,
        q_ref: Q_REF,
    }
}

/// The truth: the arm plus a matched perturbation that fades with ‖s‖^(1/2) (Assumption 4,
/// eq. 25): d = ‖s‖^(1/2) [0.8 sin 2t; 0.5 cos 3t + 0.3 q̇1].
pub fn truth() -> impl Plant<f64> + Clone {
    let d = FnDisturbance::new(
        2,
        |t: f64, z: &[f64], _: PlantInput<'_, f64>, d: &mut [f64]| {
            d[0] = 0.8 * (2.0 * t).sin();
            d[1] = 0.5 * (3.0 * t).cos() + 0.3 * z[2];
        },
    );
    UncertainPlant::new(arm(), SurfaceScaled::new(d, 0.5).expect("p = 1/2")).expect("sizes agree")
}

// ---- 2. Surface (Theorem 1) and controller (Theorem 2) ------------------------------------

/// Theorem 1's targets: χ, η, θ of eq. (12)–(13) and α of eq. (9).
pub const TARGETS: DesignTargets<f64> = DesignTargets {
    chi: 4.0,
    eta: 2.0,
    theta: 0.5,
    alpha: 0.7,
};

/// The gains of the law (26)–(28).
pub const GAINS: PaperAstaGains = PaperAstaGains {
    k1: 4.0,
    k2: 1.0,
    k3: 5.0,
    delta: 0.5,
    kappa_hat0: 0.5,
};

/// The controller's type: the one place the sizes are spelled out (the surface's `U4, U2` are
/// not implied by anything else; the controller's are the model's, via `ModelDims`).
pub type ArmController =
    SlidingModeController<f64, NonlinearSurface<f64, U4, U2>, TwoLinkArm, PaperAsta<f64>, U4, U2>;

/// The paper's controller for the arm: surface from the Theorem 1 designer, law (26)–(28).
pub fn controller() -> Result<ArmController, Box<dyn Error>> {
    // Regular-form blocks: ż1 = A11 z1 + A12 z2 with A11 = 0, A12 = I.
    let (a11, a12) = (DMatrix::zeros(2, 2), DMatrix::identity(2, 2));
    let d = design(&a11, &a12, TARGETS)?;
    let report = d.analyze(&a11, &a12, 1e-12)?;
    assert!(report.satisfied(), "{report}");
    let surface = d.surface(InitialState::Z(&Z0))?;
    let law = PaperAsta::new(2, GAINS)?;
    Ok(SlidingModeController::new(surface, arm(), law)?)
}

// ---- 3. Simulation ------------------------------------------------------------------------

/// 10 s with RK4, h = 1e-4, recorded every 1 ms.
pub fn simulate() -> Result<SimOutcome, Box<dyn Error>> {
    let opts = SimOptions::new(0.0, 10.0, 1e-3);
    let mut sim = Simulation::new(truth(), controller()?, &opts)?;
    let mut rk4 = Rk4::new(1e-4, sim.ode_dim())?;
    let out = sim.run(&mut rk4, &Z0)?;
    if !out.stop.is_completed() {
        return Err(format!("run stopped: {:?}", out.stop).into());
    }
    Ok(out)
}

// ---- 4. κ of Assumption 4 and the Lyapunov property test ---------------------------------

/// The region the property test covers: t ∈ [0, 10], |z1_i| ≤ 1.5, |z2_i| ≤ 3.
pub fn region() -> StateBox {
    StateBox {
        t: (0.0, 10.0),
        lo: vec![-1.5, -1.5, -3.0, -3.0],
        hi: vec![1.5, 1.5, 3.0, 3.0],
    }
}

/// κ of eq. (25) estimated over [`region`] from 20 000 seeded random points.
pub fn kappa() -> Result<KappaEstimate, Box<dyn Error>> {
    let mut plant = truth();
    let mut ctl = controller()?;
    let sampling = Sampling::Random {
        points: 20_000,
        seed: 2024,
    };
    Ok(estimate_kappa(
        &mut plant,
        &mut ctl,
        None,
        &region(),
        sampling,
        1e-9,
    )?)
}

/// Property test of eq. (38) on the arm: at random (t, z, σ, κ̂) in the region, with κ the
/// estimate plus a 10 % margin, V̇2 ≤ −½(k1‖s‖^(1/2) + k3‖s‖). Returns the number of cases.
pub fn lyapunov_property_test(kappa: f64, cases: u32) -> Result<u32, Box<dyn Error>> {
    let lyap = Theorem2Lyapunov::new(&GAINS, 1.1 * kappa)?;
    let b = region();
    let z = (
        b.lo[0]..b.hi[0],
        b.lo[1]..b.hi[1],
        b.lo[2]..b.hi[2],
        b.lo[3]..b.hi[3],
    );
    let memory = (-5.0..5.0, -5.0..5.0, 0.0..10.0);
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner = TestRunner::new(config);
    runner.run(&(b.t.0..b.t.1, z, memory), |(t, z, (s1, s2, kh))| {
        let (mut plant, mut ctl) = (truth(), controller().unwrap());
        let z = [z.0, z.1, z.2, z.3];
        let w = [s1, s2, kh];
        let lr = sliding_rate(&mut plant, &mut ctl, t, &z, &w);
        let rate = lyap.rate_of_memory(&lr.s, &lr.s_dot, &w, &lr.w_dot);
        proptest::prop_assert!(
            rate.holds(1e-9),
            "eq. (38) fails at t = {t}, z = {z:?}: {rate:?}"
        );
        Ok(())
    })?;
    Ok(cases)
}

// ---- 5. Putting it together --------------------------------------------------------------

/// The walkthrough's numbers.
#[derive(Debug)]
pub struct Walkthrough {
    /// The run.
    pub run: SimOutcome,
    /// The κ estimate.
    pub kappa: KappaEstimate,
    /// Property-test cases passed.
    pub cases: u32,
}

/// Simulate, estimate κ, property-test eq. (38).
pub fn walkthrough() -> Result<Walkthrough, Box<dyn Error>> {
    let run = simulate()?;
    let kappa = kappa()?;
    let cases = lyapunov_property_test(kappa.kappa, 256)?;
    Ok(Walkthrough { run, kappa, cases })
}

fn main() -> Result<(), Box<dyn Error>> {
    let w = walkthrough()?;
    let m = &w.run.metrics;
    println!("two-link arm, z(0) = {Z0:?}, q_ref = {Q_REF:?}");
    println!(
        "reaching time (‖s‖ < 1e-2 from then on): {:?} s",
        m.reaching_time
    );
    println!(
        "time ‖z‖ < 1e-3 from then on:          {:?} s",
        m.convergence_time_1e3
    );
    println!(
        "final κ̂ = {:?}, max |u| = {:?}",
        m.final_kappa_hat, m.max_abs_u
    );
    let last = w.run.record.last().expect("recorded");
    println!(
        "final torque τ = {:?} N m",
        arm().torque(last.z, last.u).as_slice()
    );
    println!(
        "κ estimate (eq. 25): {:.4} at t = {:.3}, z = {:?} ({} points, {} skipped)",
        w.kappa.kappa, w.kappa.worst_t, w.kappa.worst_z, w.kappa.evaluated, w.kappa.skipped
    );
    println!("eq. (38) property test: {} cases passed", w.cases);
    Ok(())
}
