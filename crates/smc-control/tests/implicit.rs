//! The implicit (backward-Euler) discretisation of the reaching laws (`smc_control::implicit`,
//! `ReachingLaw::implicit_step`, `Discretisation::Implicit`; docs/theory.md, "Implicit
//! discrete-time laws"):
//!
//! * the per-sample solvers solve their generalised equations (residual and set-valued sign
//!   membership checked directly, in f64 and f32);
//! * with no perturbation the sampled loop reaches `s = 0` exactly in finitely many samples
//!   (law level for every law with a set-valued sign, and through the controller on a plant
//!   whose sampled sliding dynamics are the nominal one-step map);
//! * the discrete Lyapunov decrease outside the band of docs/theory.md (property tests);
//! * actuator saturation: the conditioned implicit law keeps `|u| ≤ u_max` and does not wind up.

use nalgebra::{Const, SMatrix};
use proptest::prelude::*;
use smc_control::implicit::{
    positive_root, project_unit_ball, scalar_sat, scalar_sign, scalar_sta, scalar_tanh,
    unit_ball_sta, TANH_MAX_ITER,
};
use smc_control::*;
use smc_core::{ControlOutput, Controller, Real, Switching};
use smc_surface::LinearSurface;

fn norm<T: Real>(v: &[T]) -> T {
    smc_core::norm(v)
}

/// Checks `a y + (b0 + b1 x) ‖y‖^(-1/2) y + c ζ = p` and `ζ ∈ Sgn(y)` for the output of
/// [`unit_ball_sta`], with a relative tolerance `tol` on the scale of the terms.
fn check_unit_ball<T: Real>(p: &[T], a: T, b0: T, b1: T, c: T, tol: f64) -> Result<(), String> {
    let m = p.len();
    let (mut y, mut z) = ([T::zero(); 4], [T::zero(); 4]);
    let x = unit_ball_sta(p, a, b0, b1, c, &mut y[..m], &mut z[..m]);
    let ny = norm(&y[..m]);
    let nz = norm(&z[..m]);
    let scale = norm(p).to_f64() + c.to_f64() + 1e-300;
    if (x * x - ny).abs().to_f64() > tol * (ny.to_f64() + scale) {
        return Err(format!("x² = {} ≠ ‖y‖ = {}", x.to_f64(), ny.to_f64()));
    }
    if nz.to_f64() > 1.0 + tol {
        return Err(format!("‖ζ‖ = {} > 1", nz.to_f64()));
    }
    for i in 0..m {
        let phi = if ny > T::zero() {
            y[i] / ny.sqrt()
        } else {
            T::zero()
        };
        let res = a * y[i] + (b0 + b1 * x) * phi + c * z[i] - p[i];
        if res.abs().to_f64() > tol * scale {
            return Err(format!("residual {} at {i}", res.to_f64()));
        }
        if ny > T::zero() && (z[i] - y[i] / ny).abs().to_f64() > tol {
            return Err(format!("ζ ≠ y/‖y‖ at {i}"));
        }
    }
    Ok(())
}

fn vec_strategy() -> impl Strategy<Value = Vec<f64>> {
    // magnitudes from 1e-8 to 1e2: both branches (‖p‖ ≤ c and > c) are hit
    (1usize..=4, -8.0f64..2.0).prop_flat_map(|(m, e)| {
        prop::collection::vec(-1.0f64..1.0, m)
            .prop_map(move |v| v.iter().map(|x| x * 10f64.powf(e)).collect())
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// The unit-ball generalised equation is solved (f64 to rounding, f32 to its ε).
    #[test]
    fn unit_ball_sta_solves_its_equation(
        p in vec_strategy(),
        a in 1.0f64..2.0, b0 in 0.0f64..1.0, b1 in 0.0f64..0.5, lc in -12.0f64..-1.0,
    ) {
        let c = 10f64.powf(lc);
        check_unit_ball(&p, a, b0, b1, c, 1e-12).map_err(TestCaseError::fail)?;
        let p32: Vec<f32> = p.iter().map(|&x| x as f32).collect();
        check_unit_ball(&p32, a as f32, b0 as f32, b1 as f32, c as f32, 2e-5)
            .map_err(TestCaseError::fail)?;
    }

    /// The scalar solvers: residual and sign membership.
    #[test]
    fn scalar_solvers_solve_their_equations(
        p in -10.0f64..10.0, a in 1.0f64..2.0, c in 0.0f64..1.0, phi in 1e-3f64..1.0,
        b in 0.0f64..1.0,
    ) {
        let tol = 1e-12 * (p.abs() + c + 1.0);
        // sign: a y + c ζ = p, ζ ∈ Sgn(y)
        let (y, z) = scalar_sign(p, a, c);
        prop_assert!((a * y + c * z - p).abs() <= tol);
        prop_assert!(z.abs() <= 1.0 + 1e-15);
        if y != 0.0 { prop_assert_eq!(z, y.signum()); }
        // sta: a y + b sig^½(y) + c ζ = p
        let (y, z) = scalar_sta(p, a, b, c);
        let sh = y.abs().sqrt() * y.signum();
        prop_assert!((a * y + b * sh + c * z - p).abs() <= tol, "sta residual");
        prop_assert!(z.abs() <= 1.0 + 1e-15);
        if y != 0.0 { prop_assert_eq!(z, y.signum()); }
        // sat: a y + c sat(y/φ) = p
        let y = scalar_sat(p, a, c, phi);
        prop_assert!((a * y + c * (y / phi).clamp(-1.0, 1.0) - p).abs() <= tol, "sat residual");
        // tanh: a y + c tanh(y/φ) = p, in at most TANH_MAX_ITER iterations
        let (y, it) = scalar_tanh(p, a, c, phi);
        prop_assert!(it <= TANH_MAX_ITER);
        prop_assert!((a * y + c * (y / phi).tanh() - p).abs() <= 1e-10 * (p.abs() + 1.0),
            "tanh residual {} after {it}", a * y + c * (y / phi).tanh() - p);
        // f32 tanh
        let (y32, _) = scalar_tanh(p as f32, a as f32, c as f32, phi as f32);
        let r32 = (a as f32) * y32 + (c as f32) * (y32 / phi as f32).tanh() - p as f32;
        prop_assert!((r32.abs() as f64) <= 1e-5 * (p.abs() + 1.0), "f32 tanh residual {r32}");
    }
}

#[test]
fn helpers_hand_cases() {
    let mut o = [0.0f64; 2];
    assert_eq!(project_unit_ball(&[3.0, 4.0], &mut o), 5.0);
    assert_eq!(o, [0.6, 0.8]);
    // x² + 2x − 3 = 0 → x = 1
    assert_eq!(positive_root(1.0f64, 2.0, 3.0), 1.0);
    // soft thresholding by c = 0.5, then /a
    assert_eq!(scalar_sign(2.0f64, 2.0, 0.5), (0.75, 1.0));
    assert_eq!(scalar_sign(0.25f64, 2.0, 0.5), (0.0, 0.5));
}

/// One nominal sample of a law: `ŝ⁺ = s − ts r + ts ρ`, `w⁺ = w + ts ẇ` (projected).
fn law_sample<L: ReachingLaw<f64>>(
    law: &mut L,
    qb: f64,
    ts: f64,
    s: &mut [f64],
    w: &mut [f64],
    rho: &[f64],
) -> Vec<f64> {
    let m = s.len();
    let ctx = LawContext { qb_norm: qb };
    let (mut r, mut dw) = (vec![0.0; m], vec![0.0; w.len()]);
    law.implicit_step(&ctx, ts, s, w, &mut r, &mut dw);
    for i in 0..m {
        s[i] += ts * (rho[i] - r[i]);
    }
    for (wi, d) in w.iter_mut().zip(&dw) {
        *wi += ts * d;
    }
    law.project(w);
    r
}

/// Runs the unperturbed nominal sampled loop and returns the first sample from which `s` is
/// exactly zero for the rest of the run (`None` if it never settles).
fn exact_reaching<L: ReachingLaw<f64>>(mut law: L, s0: &[f64], ts: f64, n: usize) -> Option<usize> {
    let m = s0.len();
    let mut s = s0.to_vec();
    let mut w = vec![0.0; law.memory_dim()];
    law.init(&mut w);
    assert!(law.supports_implicit());
    let zero = vec![0.0; m];
    let mut first = None;
    for k in 0..n {
        law_sample(&mut law, 1.0, ts, &mut s, &mut w, &zero);
        assert!(s.iter().chain(&w).all(|x| x.is_finite()));
        if s.iter().all(|&x| x == 0.0) {
            first.get_or_insert(k + 1);
        } else {
            first = None;
        }
    }
    first
}

/// d = 0: every law with a set-valued sign reaches s = 0 *exactly* in finitely many samples and
/// stays there (the explicit laws never do: they ring at a level set by Ts).
#[test]
fn unperturbed_laws_reach_zero_exactly() {
    let cases: [(f64, usize); 3] = [(1e-3, 20_000), (5e-3, 4000), (1e-2, 2000)];
    for (ts, n) in cases {
        let lorenz = PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap();
        let k = exact_reaching(lorenz, &[0.8, -0.6], ts, n);
        assert!(k.is_some(), "paper-asta (Lorenz gains), Ts = {ts}");
        let duffing = PaperAsta::new(1, PaperAstaGains::DUFFING).unwrap();
        assert!(
            exact_reaching(duffing, &[2.0], ts, n).is_some(),
            "paper-asta (Duffing), Ts = {ts}"
        );
        let msta = UnitVectorSta::new(
            2,
            UnitVectorStaGains {
                k1: 2.0,
                k2: 1.0,
                k3: 1.0,
            },
        )
        .unwrap();
        assert!(
            exact_reaching(msta, &[0.5, 0.5], ts, n).is_some(),
            "msta, Ts = {ts}"
        );
        let sta = SuperTwisting::new(2, SuperTwistingGains { k1: 3.0, k2: 2.0 }).unwrap();
        assert!(
            exact_reaching(sta, &[1.0, -0.3], ts, n).is_some(),
            "sta, Ts = {ts}"
        );
        let stp = AdaptiveSuperTwisting::new(
            1,
            AdaptiveStaParams {
                omega1: 10.0,
                gamma1: 2.0,
                mu: 1e-3,
                alpha_min: 0.1,
                eta: 0.5,
                epsilon: 1.0,
                lambda: 1.0,
                alpha0: 1.0,
            },
        )
        .unwrap();
        assert!(
            exact_reaching(stp, &[1.0], ts, n).is_some(),
            "shtessel-asta, Ts = {ts}"
        );
        let sign = FirstOrderSmc::new(
            2,
            FirstOrderSmcParams {
                k: 2.0,
                proportional: 1.0,
                switching: Switching::Sign,
            },
        )
        .unwrap();
        // the soft threshold removes Ts K per sample: exactly ⌈|s0|/(Ts K)⌉-ish samples
        let k = exact_reaching(sign, &[1.0, -0.5], ts, n).expect("smc-sign");
        assert!(
            (k as f64) <= 1.0 / (ts * 2.0) + 1.0,
            "smc-sign took {k} samples"
        );
    }
}

/// The implicit κ̂ stops exactly once the sample ends on the surface (no drift ∝ Ts).
#[test]
fn implicit_kappa_stops_after_reaching() {
    for ts in [1e-3, 1e-2] {
        let mut law = PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap();
        let (mut s, mut w) = (vec![0.5, 0.2], vec![0.0; 3]);
        law.init(&mut w);
        let zero = [0.0; 2];
        let n = (2.0 / ts) as usize;
        let mut hist = Vec::with_capacity(n);
        for _ in 0..n {
            law_sample(&mut law, 1.0, ts, &mut s, &mut w, &zero);
            hist.push((s[0] != 0.0 || s[1] != 0.0, w[2]));
        }
        let last_off = hist
            .iter()
            .rposition(|h| h.0)
            .expect("starts off the surface");
        assert!(last_off < n / 2, "s ≠ 0 until sample {last_off} of {n}");
        let k0 = hist[last_off + 1].1;
        assert!(
            hist[last_off + 1..].iter().all(|h| h.1 == k0),
            "κ̂ moved on s = 0 (Ts = {ts})"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Lyapunov decrease (docs/theory.md, "Discrete Lyapunov decrease").

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    /// First-order sign law, V = |s_i| per component, perturbation |ρ_i| ≤ D < K:
    /// outside the band |s_i| ≤ Ts K, V_{k+1} ≤ V_k − Ts (K − D); inside it, |s_{k+1}| ≤ Ts D.
    #[test]
    fn sign_law_lyapunov_decrease(
        s in prop::collection::vec(-1.0f64..1.0, 1..=3),
        k in 0.5f64..5.0, q in 0.0f64..3.0, frac in 0.0f64..0.95, lts in -4.0f64..-1.0,
        dir in prop::collection::vec(-1.0f64..1.0, 3),
    ) {
        let ts = 10f64.powf(lts);
        let m = s.len();
        let mut law = FirstOrderSmc::new(m, FirstOrderSmcParams {
            k, proportional: q, switching: Switching::Sign,
        }).unwrap();
        let d = frac * k;
        let rho: Vec<f64> = dir[..m].iter().map(|x| x * d).collect();
        let mut s1 = s.clone();
        law_sample(&mut law, 1.0, ts, &mut s1, &mut [], &rho);
        for i in 0..m {
            let (v0, v1) = (s[i].abs(), s1[i].abs());
            let slack = 1e-12 * (v0 + 1.0);
            if v0 > ts * k {
                prop_assert!(v1 <= v0 - ts * (k - d) + slack, "V {v0} → {v1}");
            } else {
                prop_assert!(v1 <= ts * d + slack, "band: {v0} → {v1}");
            }
        }
    }

    /// The paper's implicit law (eq. 26–28), V = ‖p‖, p = s + Ts σ, with the residual
    /// δ = σ + ρ (‖δ‖ ≤ Δ): for x = ‖ŝ⁺‖^½ ≥ √c (c = Ts² k2),
    /// V_{k+1} ≤ V_k − Ts (g x + k3 x² + 2 Ts k2 − Δ), g = k1 + ‖QB*‖ κ̂⁺; otherwise
    /// V_{k+1} ≤ c + Ts Δ. Outside the band (x > max(Δ/g, √c)) V decreases strictly.
    #[test]
    fn paper_law_lyapunov_decrease(
        s in prop::collection::vec(-1.0f64..1.0, 1..=3),
        sig in prop::collection::vec(-5.0f64..5.0, 3),
        dir in prop::collection::vec(-1.0f64..1.0, 3),
        ls in -7.0f64..0.0, kappa in 0.0f64..5.0, qb in 0.1f64..3.0,
        k1 in 0.5f64..20.0, k2 in 0.05f64..5.0, k3 in 0.0f64..10.0,
        delta in 0.1f64..1.0, lts in -4.0f64..-1.5, ldel in -6.0f64..0.0,
    ) {
        let m = s.len();
        let ts = 10f64.powf(lts);
        let scale = 10f64.powf(ls);
        let s: Vec<f64> = s.iter().map(|x| x * scale).collect();
        let mut law = PaperAsta::new(m, PaperAstaGains {
            k1, k2, k3: k3.max(1e-3), delta, kappa_hat0: kappa,
        }).unwrap();
        let mut w: Vec<f64> = sig[..m].to_vec();
        w.push(kappa);
        // ρ = −σ + δ with ‖δ‖ ≤ Δ
        let big_delta = 10f64.powf(ldel);
        let nd = norm(&dir[..m]).max(1e-12);
        let rho: Vec<f64> = (0..m).map(|i| -w[i] + big_delta * dir[i] / nd).collect();
        let p0: Vec<f64> = (0..m).map(|i| s[i] + ts * w[i]).collect();
        let v0 = norm(&p0);
        let mut s1 = s.clone();
        let mut w1 = w.clone();
        let r = law_sample(&mut law, qb, ts, &mut s1, &mut w1, &rho);
        // ŝ⁺ = s − Ts r, independent of the solver's internals
        let shat: Vec<f64> = (0..m).map(|i| s[i] - ts * r[i]).collect();
        let x = norm(&shat).sqrt();
        let p1: Vec<f64> = (0..m).map(|i| s1[i] + ts * w1[i]).collect();
        let v1 = norm(&p1);
        let c = ts * ts * k2;
        let g = k1 + qb * w1[m];
        let slack = 1e-10 * (v0 + ts * (g * x + w.iter().map(|v| v.abs()).sum::<f64>()) + c);
        if x * x >= c {
            let bound = v0 - ts * (g * x + k3.max(1e-3) * x * x + 2.0 * ts * k2 - big_delta);
            prop_assert!(v1 <= bound + slack, "V {v0} → {v1} > {bound} (x = {x})");
            if x > big_delta / g {
                prop_assert!(v1 < v0 + slack, "no decrease outside the band");
            }
        } else {
            prop_assert!(v1 <= c + ts * big_delta + slack, "band: {v0} → {v1}");
        }
        // κ̂ is monotone without leakage and grows by exactly Ts ‖QB*‖ x/(2δ); when the sample
        // ends on the surface (‖p‖ ≤ c: ŝ⁺ = 0, x = 0 in closed form) it does not move at all —
        // there the x recomputed from s − Ts r is rounding noise of a cancellation, not x
        let dk = w1[m] - kappa;
        if norm(&p0) <= c {
            prop_assert!(dk == 0.0, "on the surface Δκ̂ = {dk}");
        } else {
            prop_assert!((dk - ts * qb * x / (2.0 * delta)).abs() <= 1e-12 * (1.0 + kappa), "Δκ̂ {dk}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Through the controller: a plant whose sampled sliding dynamics are the nominal one-step map.

/// `ż1 = 0`, `ż2 = u + d` (n = 2, m = 1, `B* = [0; 1]`, zero drift): with `s = υ z1 + z2` and a
/// zero-order hold, `s_{k+1} = s_k + Ts (u_k + d)` exactly.
#[derive(Clone)]
struct Integrator;
impl smc_core::ModelDims for Integrator {
    type N = Const<2>;
    type M = Const<1>;
    fn dims(&self) -> (Const<2>, Const<1>) {
        (Const, Const)
    }
}
impl<T: Real> smc_core::NominalModel<T> for Integrator {
    fn state_dim(&self) -> usize {
        2
    }
    fn input_dim(&self) -> usize {
        1
    }
    fn drift(&self, _t: T, _z: &[T], out: &mut [T]) {
        out[0] = T::zero();
        out[1] = T::zero();
    }
    fn input_matrix(&self, out: &mut [T]) {
        out.copy_from_slice(&[T::zero(), T::one()]);
    }
}

type IntCtl<T> = SlidingModeController<
    T,
    LinearSurface<T, Const<2>, Const<1>>,
    Integrator,
    PaperAsta<T>,
    Const<2>,
    Const<1>,
>;

fn integrator_controller<T: Real>(
    ts: f64,
    gains: PaperAstaGains,
    saturation: Option<Saturation>,
) -> IntCtl<T> {
    let surface =
        LinearSurface::<T, Const<2>, Const<1>>::new(&SMatrix::<T, 1, 1>::new(T::lit(0.5))).unwrap();
    let law = PaperAsta::new(1, gains).unwrap();
    let options = ControllerOptions {
        discretisation: Discretisation::Implicit { sample_period: ts },
        saturation,
        ..ControllerOptions::default()
    };
    SlidingModeController::with_options(surface, Integrator, law, options).unwrap()
}

/// Per sample: (s, u, w after the sample).
fn run_integrator<T: Real>(
    c: &mut IntCtl<T>,
    ts: f64,
    z0: [f64; 2],
    d: f64,
    n: usize,
) -> Vec<(T, T, [T; 2])> {
    let ts_t = T::lit(ts);
    let mut z = [T::lit(z0[0]), T::lit(z0[1])];
    let mut w = [T::zero(); 2];
    c.init_memory(T::zero(), &z, &mut w);
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let (mut u, mut s, mut dw) = ([T::zero()], [T::zero()], [T::zero(); 2]);
        c.compute(
            T::lit(k as f64 * ts),
            &z,
            &w,
            ControlOutput {
                u: &mut u,
                s: &mut s,
                dw: &mut dw,
            },
        );
        z[1] += ts_t * (u[0] + T::lit(d));
        c.advance_sampled(ts_t, &mut w, &dw);
        out.push((s[0], u[0], w));
    }
    out
}

/// d = 0 through the controller, f64 and f32: s_k = 0 exactly from a finite sample on.
#[test]
fn controller_reaches_zero_exactly_f64_f32() {
    let ts = 1e-3;
    let g = PaperAstaGains::DUFFING;
    let mut c64 = integrator_controller::<f64>(ts, g, None);
    assert_eq!(c64.implicit_sample_period(), Some(ts));
    let tr = run_integrator(&mut c64, ts, [1.0, -5.0], 0.0, 5000);
    let k64 = tr.iter().rposition(|x| x.0 != 0.0).map_or(0, |k| k + 1);
    assert!(k64 < 4000, "f64: s ≠ 0 until sample {k64}");
    let mut c32 = integrator_controller::<f32>(ts, g, None);
    let tr = run_integrator(&mut c32, ts, [1.0, -5.0], 0.0, 5000);
    let k32 = tr.iter().rposition(|x| x.0 != 0.0).map_or(0, |k| k + 1);
    assert!(k32 < 4000, "f32: s ≠ 0 until sample {k32}");
    // f32 settles within 10 % of the f64 sample count (rounding near the threshold ‖p‖ ≤ Ts²k2)
    assert!(k64.abs_diff(k32) * 10 <= k64, "f64 {k64} vs f32 {k32}");
}

/// Constant perturbation d through the controller: the fixed point of docs/theory.md,
/// `s* = Ts d` (the nominal prediction does not see the coming sample's d), `σ* = −d`, is
/// reached and held with u constant (no switching).
#[test]
fn controller_constant_perturbation_fixed_point() {
    let ts = 1e-3;
    let d = 0.7;
    let mut c = integrator_controller::<f64>(ts, PaperAstaGains::DUFFING, None);
    let tr = run_integrator(&mut c, ts, [1.0, -5.0], d, 20_000);
    for x in &tr[15_000..] {
        assert!((x.0 - ts * d).abs() <= 1e-12, "s = {} ≠ Ts d", x.0);
        assert!((x.2[0] + d).abs() <= 1e-9, "σ = {} ≠ −d", x.2[0]);
        assert!((x.1 + d).abs() <= 1e-9, "u = {} ≠ −d", x.1);
    }
}

/// Saturation: |u| ≤ u_max; the conditioned implicit law (`AntiWindup::ConditionalIntegration`)
/// leaves saturation without overshoot and with σ consistent, while the unconditioned one
/// (`AntiWindup::None`) winds σ up and overshoots.
#[test]
fn saturated_implicit_law_does_not_wind_up() {
    let ts = 1e-3;
    let u_max = 2.0;
    let d = 0.7;
    let sat = |aw| Saturation {
        u_max,
        anti_windup: aw,
        freeze_adaptation: true,
    };
    // a fast integral (k2 = 5) so that an unconditioned σ winds up visibly
    let g = PaperAstaGains {
        k1: 3.0,
        k2: 5.0,
        k3: 0.1,
        delta: 0.85,
        kappa_hat0: 1.0,
    };
    let mut cond =
        integrator_controller::<f64>(ts, g, Some(sat(AntiWindup::ConditionalIntegration)));
    let mut none = integrator_controller::<f64>(ts, g, Some(sat(AntiWindup::None)));
    let n = 20_000;
    let tc = run_integrator(&mut cond, ts, [0.0, 5.0], d, n);
    let tn = run_integrator(&mut none, ts, [0.0, 5.0], d, n);
    for tr in [&tc, &tn] {
        assert!(tr.iter().all(|x| x.1.abs() <= u_max), "|u| > u_max");
    }
    // s0 = 5 > 0 decreases at most at (u_max − d) per second: saturated for ≈ 3.8 s
    let overshoot = |tr: &[(f64, f64, [f64; 2])]| tr.iter().map(|x| -x.0).fold(0.0, f64::max);
    let (oc, on) = (overshoot(&tc), overshoot(&tn));
    println!("overshoot below s = 0: conditioned {oc:e}, unconditioned {on:e}");
    // measured: conditioned 3.0e-3 (one sample's transition out of saturation), unconditioned
    // 2.78 (σ wound up by k2 × 3.8 s while saturated)
    assert!(oc <= 1e-2, "conditioned law overshoots by {oc}");
    assert!(
        on > 1.0,
        "the unconditioned law was expected to wind up (overshoot {on})"
    );
    assert!(oc * 100.0 < on);
    // conditioned: the fixed point s = Ts d, σ = −d at the end
    let last = tc.last().unwrap();
    assert!((last.0 - ts * d).abs() < 1e-12);
    assert!((last.2[0] + d).abs() < 1e-9);
}
