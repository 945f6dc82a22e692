//! Faults the simulator survives and reports, on the paper's own controller where possible:
//! finite-time escape (non-finite state, divergence bound, step-size underflow), step budget,
//! a NaN in the nominal model (non-finite control), an overflowing adaptive gain (non-finite
//! controller memory), κ̂ runaway under sampling and measurement noise with and without the
//! adaptation safeguards (measured growth), actuator saturation, and a singular or
//! ill-conditioned QB* rejected at construction.

mod paper;
mod support;

use nalgebra::{Const, DMatrix, Dyn, U1, U2};
use paper::HandDuffing;
use smc_control::{
    AdaptationSafeguards, ControlError, ControllerOptions, PaperAsta, PaperAstaGains, Saturation,
    SlidingModeController,
};
use smc_core::{ControlOutput, Controller, NominalModel, Plant, PlantInput, StateLabel};
use smc_integrate::{DormandPrince, DpOptions, Rk4};
use smc_sim::{simulate, Component, Fault, Mode, SimOptions, SimOutcome, StopReason};
use smc_surface::{LinearSurface, NonlinearSurface};
use support::Gain;

const Z0: [f64; 2] = [1.0, -5.0];

/// ż = z² + u: from z(0) = 1 with u = 0 the solution 1/(1 − t) escapes at t = 1.
struct Escape;

impl Plant<f64> for Escape {
    fn state_dim(&self) -> usize {
        1
    }
    fn input_dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, z: &[f64], input: PlantInput<'_, f64>, dz: &mut [f64]) {
        dz[0] = z[0] * z[0] + input.u[0];
    }
}

fn escape(opts: &SimOptions, h: f64) -> SimOutcome {
    let mut rk = Rk4::new(h, 1).unwrap();
    simulate(Escape, Gain::new(0.0), &mut rk, &[1.0], opts).unwrap()
}

#[test]
fn finite_time_escape_stops_with_non_finite_state_time_and_last_finite_state() {
    let mut o = SimOptions::new(0.0, 2.0, 1e-2);
    o.divergence_bound = f64::INFINITY;
    let out = escape(&o, 1e-3);
    let Some(Fault::NonFinite {
        t,
        component,
        value,
        last_t,
        last_z,
        ..
    }) = out.stop.fault().cloned()
    else {
        panic!("expected a non-finite fault, got {:?}", out.stop);
    };
    eprintln!("escape: non-finite at t = {t}, last finite z = {last_z:?} at {last_t}");
    assert_eq!(component, Component::State(0));
    assert!(!value.is_finite());
    // RK4 overshoots the analytic escape time 1 by a few steps before overflowing.
    assert!((1.0..1.05).contains(&t), "{t}");
    assert!(last_t <= t && last_z[0].is_finite() && last_z[0] > 1e3);
    // The record is kept up to there: it ends at or before the last finite time, and its
    // points follow the exact solution 1/(1 − t) early on.
    let rec = &out.record;
    let t_end = rec.t(rec.len() - 1);
    assert!(t_end <= last_t + 1e-12 && t_end > 0.95, "{t_end}");
    let k = (0..rec.len()).find(|&k| rec.t(k) >= 0.5).unwrap();
    assert!((rec.z(k)[0] - 1.0 / (1.0 - rec.t(k))).abs() < 1e-6);
    assert!(out.stop.fault().unwrap().to_string().contains("state z[0]"));
}

#[test]
fn divergence_bound_stops_where_the_exact_solution_crosses_it() {
    let mut o = SimOptions::new(0.0, 2.0, 1e-2);
    o.divergence_bound = 1e3;
    let out = escape(&o, 1e-4);
    match out.stop.fault() {
        Some(Fault::Diverged { t, norm, bound }) => {
            // 1/(1 − t) = 1e3 at t = 0.999; the first accepted step beyond it.
            assert!((t - 0.999).abs() <= 2e-4, "{t}");
            assert!(*norm > 1e3 && *bound == 1e3);
        }
        other => panic!("expected divergence, got {other:?}"),
    }
    assert!(out.t_reached < 1.0);
}

#[test]
fn adaptive_step_underflows_before_the_escape_time() {
    let mut o = SimOptions::new(0.0, 2.0, 1e-2);
    o.divergence_bound = f64::INFINITY;
    let dp = DpOptions {
        rtol: 1e-8,
        atol: 1e-10,
        h_init: 0.0,
        h_min: 1e-9,
        h_max: 1e-2,
        max_steps: 1_000_000,
    };
    let mut st = DormandPrince::new(dp, 1).unwrap();
    let out = simulate(Escape, Gain::new(0.0), &mut st, &[1.0], &o).unwrap();
    eprintln!("escape under DP: {:?}", out.stop);
    match out.stop.fault() {
        Some(Fault::StepUnderflow { t, h }) => {
            assert!(*t > 0.99 && *t < 1.0, "{t}");
            assert!(*h < 1e-9);
        }
        other => panic!("expected step underflow, got {other:?}"),
    }
    // The kept record follows the exact solution to the tolerance.
    let rec = &out.record;
    for k in (0..rec.len()).filter(|&k| rec.t(k) <= 0.9) {
        let exact = 1.0 / (1.0 - rec.t(k));
        assert!(
            (rec.z(k)[0] - exact).abs() < 1e-5 * exact,
            "t = {}",
            rec.t(k)
        );
    }
}

#[test]
fn step_budget_stops_after_exactly_the_budget() {
    let mut o = SimOptions::new(0.0, 1.0, 1e-2);
    o.max_steps = 100;
    let mut rk = Rk4::new(1e-3, 4).unwrap();
    let ctl = duffing_controller(PaperAsta::new(1, PaperAstaGains::DUFFING).unwrap());
    let out = simulate(HandDuffing, ctl, &mut rk, &Z0, &o).unwrap();
    match out.stop.fault() {
        Some(Fault::StepBudgetExhausted { t, steps, budget }) => {
            assert_eq!((*steps, *budget), (100, "simulation"));
            assert!((t - 0.1).abs() < 1e-12, "{t}");
        }
        other => panic!("expected budget, got {other:?}"),
    }
}

type DuffingCtl = SlidingModeController<
    f64,
    NonlinearSurface<f64, Const<2>, Const<1>>,
    HandDuffing,
    PaperAsta<f64>,
    U2,
    U1,
>;

fn duffing_controller(law: PaperAsta<f64>) -> DuffingCtl {
    SlidingModeController::new(
        NonlinearSurface::paper_duffing(Z0).unwrap(),
        HandDuffing,
        law,
    )
    .unwrap()
}

/// HandDuffing's nominal model, NaN from `t_bad` on (a model bug, say).
struct BadModel {
    t_bad: f64,
}

impl smc_core::ModelDims for BadModel {
    type N = nalgebra::U2;
    type M = nalgebra::U1;
    fn dims(&self) -> (nalgebra::U2, nalgebra::U1) {
        (nalgebra::U2, nalgebra::U1)
    }
}

impl NominalModel<f64> for BadModel {
    fn state_dim(&self) -> usize {
        2
    }
    fn input_dim(&self) -> usize {
        1
    }
    fn drift(&self, t: f64, z: &[f64], out: &mut [f64]) {
        HandDuffing.drift(t, z, out);
        if t >= self.t_bad {
            out[1] = f64::NAN;
        }
    }
    fn input_matrix(&self, out: &mut [f64]) {
        HandDuffing.input_matrix(out);
    }
}

#[test]
fn nan_in_the_nominal_model_is_a_non_finite_control_of_the_paper_controller() {
    let ctl = SlidingModeController::new(
        NonlinearSurface::paper_duffing(Z0).unwrap(),
        BadModel { t_bad: 0.5 },
        PaperAsta::new(1, PaperAstaGains::DUFFING).unwrap(),
    )
    .unwrap();
    let o = SimOptions::new(0.0, 2.0, 1e-2);
    let mut rk = Rk4::new(1e-3, 4).unwrap();
    let out = simulate(HandDuffing, ctl, &mut rk, &Z0, &o).unwrap();
    let f = out.stop.fault().cloned().expect("fault");
    eprintln!("{f}");
    match &f {
        Fault::NonFinite {
            t,
            component,
            last_t,
            last_z,
            last_w,
            ..
        } => {
            assert_eq!(*component, Component::Control(0));
            // The RK4 stage that first reaches t ≥ 0.5 is inside the step from 0.499.
            assert!((0.499 - 1e-9..=0.5 + 1e-9).contains(t), "{t}");
            assert!((last_t - 0.499).abs() < 1e-9, "{last_t}");
            assert!(last_z.iter().chain(last_w).all(|x| x.is_finite()));
            // The last finite state is the state the record would hold: the loop without the
            // bug, run to 0.499, agrees with it.
            let mut o2 = SimOptions::new(0.0, 0.499, 1e-3);
            o2.dt_out = 0.499;
            let mut rk2 = Rk4::new(1e-3, 4).unwrap();
            let good = simulate(
                HandDuffing,
                duffing_controller(PaperAsta::new(1, PaperAstaGains::DUFFING).unwrap()),
                &mut rk2,
                &Z0,
                &o2,
            )
            .unwrap();
            for (a, b) in last_z.iter().zip(&good.final_z) {
                assert!((a - b).abs() < 1e-9, "{a} vs {b}");
            }
        }
        other => panic!("{other:?}"),
    }
    assert!(f.to_string().contains("control u[0]") && f.to_string().contains("t = 0.5"));
    let rec = &out.record;
    assert!((rec.t(rec.len() - 1) - 0.49).abs() < 1e-9);
}

#[test]
fn overflowing_adaptive_gain_is_named_as_kappa_hat() {
    // δ at the smallest subnormal: κ̂' = ‖QB*‖ ‖s‖^½ / (2δ) = +∞ at the first sample.
    let gains = PaperAstaGains {
        delta: 5e-324,
        ..PaperAstaGains::DUFFING
    };
    let ctl = duffing_controller(PaperAsta::new(1, gains).unwrap());
    let o = SimOptions::new(0.0, 1.0, 1e-2).with_mode(Mode::Sampled {
        ts: 1e-3,
        substeps: 10,
    });
    let mut rk = Rk4::new(1e-4, 2).unwrap();
    let out = simulate(HandDuffing, ctl, &mut rk, &Z0, &o).unwrap();
    let f = out.stop.fault().cloned().expect("fault");
    eprintln!("{f}");
    match &f {
        Fault::NonFinite {
            component: Component::Memory(i, label),
            t,
            last_w,
            ..
        } => {
            assert_eq!((*i, label.name), (1, "kappa_hat"));
            assert!(*t <= 1e-3 + 1e-12, "{t}");
            assert_eq!(last_w[1], 1.0, "κ̂(0) is the last finite gain");
        }
        other => panic!("{other:?}"),
    }
    assert!(f.to_string().contains("kappa_hat"));
}

/// Sees `z + ν`, ν ~ N(0, std²) i.i.d. per sample instant (SplitMix64 + Box–Muller), so the
/// noise is a function of the sample index alone.
struct Noisy<C> {
    inner: C,
    std: f64,
    ts: f64,
    buf: Vec<f64>,
}

fn splitmix(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn normal(k: u64) -> f64 {
    let a = splitmix(k);
    let b = splitmix(a);
    let u1 = ((a >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
    let u2 = (b >> 11) as f64 / (1u64 << 53) as f64;
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

impl<C: Controller<f64>> Controller<f64> for Noisy<C> {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn state_dim(&self) -> usize {
        self.inner.state_dim()
    }
    fn input_dim(&self) -> usize {
        self.inner.input_dim()
    }
    fn memory_dim(&self) -> usize {
        self.inner.memory_dim()
    }
    fn init_memory(&self, t0: f64, z0: &[f64], w0: &mut [f64]) {
        self.inner.init_memory(t0, z0, w0);
    }
    fn start(&mut self, t0: f64, z0: &[f64], w0: &mut [f64]) {
        self.inner.start(t0, z0, w0);
    }
    fn compute(&mut self, t: f64, z: &[f64], w: &[f64], out: ControlOutput<'_, f64>) {
        let k = (t / self.ts).round() as u64;
        self.buf.clear();
        for (i, zi) in z.iter().enumerate() {
            self.buf
                .push(zi + self.std * normal(k.wrapping_mul(7) ^ i as u64));
        }
        self.inner.compute(t, &self.buf, w, out);
    }
    fn advance_sampled(&self, ts: f64, w: &mut [f64], dw: &[f64]) {
        self.inner.advance_sampled(ts, w, dw);
    }
    fn project(&self, w: &mut [f64]) {
        self.inner.project(w);
    }
    fn memory_label(&self, i: usize) -> StateLabel {
        self.inner.memory_label(i)
    }
}

const TS: f64 = 1e-3;
const T_END: f64 = 20.0;

/// The paper's Duffing loop, sampled at 1 kHz with measurement noise of std 1e-3, for 20 s.
fn noisy_run(safe: AdaptationSafeguards) -> SimOutcome {
    let law = PaperAsta::with_safeguards(1, PaperAstaGains::DUFFING, safe).unwrap();
    let ctl = Noisy {
        inner: duffing_controller(law),
        std: 1e-3,
        ts: TS,
        buf: Vec::new(),
    };
    // The record at every sample instant, so it holds each sampled s_k.
    let o = SimOptions::new(0.0, T_END, TS).with_mode(Mode::Sampled {
        ts: TS,
        substeps: 10,
    });
    let mut rk = Rk4::new(TS / 10.0, 2).unwrap();
    let out = simulate(HandDuffing, ctl, &mut rk, &Z0, &o).unwrap();
    assert!(out.stop.is_completed(), "{:?}", out.stop);
    out
}

fn kappa_at(out: &SimOutcome, t: f64) -> f64 {
    let rec = &out.record;
    let k = (0..rec.len()).find(|&k| rec.t(k) >= t - 1e-9).unwrap();
    rec.w(k)[1]
}

#[test]
fn kappa_hat_runaway_under_sampling_and_noise_and_the_three_safeguards() {
    let half = T_END / 2.0;
    // (1) No safeguard: κ̂ grows for ever; each sample adds Ts ‖QB*‖ ‖s_k‖^½ / (2δ) (eq. 28,
    // Euler over one sample, ‖QB*‖ = 1 here).
    let raw = noisy_run(AdaptationSafeguards::default());
    let rec = &raw.record;
    let (k0, k1) = (
        (0..rec.len()).find(|&k| rec.t(k) >= half - 1e-9).unwrap(),
        rec.len() - 1,
    );
    let predicted: f64 = (k0..k1)
        .map(|k| TS * rec.s(k)[0].abs().sqrt() / (2.0 * PaperAstaGains::DUFFING.delta))
        .sum();
    let growth = rec.w(k1)[1] - rec.w(k0)[1];
    let s_max = (k0..=k1).map(|k| rec.s(k)[0].abs()).fold(0.0, f64::max);
    eprintln!(
        "no safeguard: κ̂({half}) = {:.4}, κ̂({T_END}) = {:.4}, growth {growth:.4} over {half} s \
         ({:.4}/s), predicted {predicted:.4}; max |s| in the second half {s_max:.3e}",
        rec.w(k0)[1],
        rec.w(k1)[1],
        growth / half
    );
    assert!(growth > 0.05, "{growth}");
    assert!((growth - predicted).abs() < 1e-9 * predicted.max(1.0));

    // (2) Dead zone above the noise/sampling floor of ‖s‖: κ̂ frozen in the second half.
    let dz = noisy_run(AdaptationSafeguards {
        dead_zone: 2.0 * s_max,
        ..AdaptationSafeguards::default()
    });
    let g_dz = kappa_at(&dz, T_END) - kappa_at(&dz, half);
    eprintln!(
        "dead zone {:.3e}: κ̂({T_END}) = {:.4}, growth {g_dz:.3e}",
        2.0 * s_max,
        kappa_at(&dz, T_END)
    );
    assert!(g_dz.abs() < 1e-12, "{g_dz}");

    // (3) Leakage ℓ = 1 towards κ̂(0): κ̂ settles where ℓ(κ̂ − κ̂0) balances the mean rate.
    let lk = noisy_run(AdaptationSafeguards {
        leakage: 1.0,
        ..AdaptationSafeguards::default()
    });
    let g_lk = kappa_at(&lk, T_END) - kappa_at(&lk, half);
    let mean_rate = predicted / (T_END - half);
    eprintln!(
        "leakage 1: κ̂({T_END}) = {:.4}, growth {g_lk:.3e}; balance κ̂0 + rate/ℓ = {:.4}",
        kappa_at(&lk, T_END),
        1.0 + mean_rate
    );
    assert!(g_lk.abs() < 0.05 * growth, "{g_lk} vs {growth}");
    let k_end = kappa_at(&lk, T_END);
    assert!(k_end < kappa_at(&raw, T_END));

    // (4) Bound κ̂ ≤ 1.5: reached and never exceeded.
    let bd = noisy_run(AdaptationSafeguards {
        kappa_max: 1.5,
        ..AdaptationSafeguards::default()
    });
    let kmax = (0..bd.record.len())
        .map(|k| bd.record.w(k)[1])
        .fold(0.0, f64::max);
    eprintln!("bound 1.5: max κ̂ = {kmax}");
    assert!(
        kappa_at(&raw, T_END) > 1.5,
        "the bound must be active for the test to mean anything"
    );
    assert!(kmax <= 1.5 + 1e-12 && (kappa_at(&bd, T_END) - 1.5).abs() < 1e-12);
}

#[test]
fn actuator_saturation_bounds_u_and_the_run_completes() {
    let o = SimOptions::new(0.0, 7.0, 1e-3);
    let run = |sat: Option<Saturation>| {
        let law = PaperAsta::new(1, PaperAstaGains::DUFFING).unwrap();
        let opts = ControllerOptions {
            saturation: sat,
            ..ControllerOptions::default()
        };
        let ctl = SlidingModeController::with_options(
            NonlinearSurface::paper_duffing(Z0).unwrap(),
            HandDuffing,
            law,
            opts,
        )
        .unwrap();
        let mut rk = Rk4::new(1e-4, 4).unwrap();
        simulate(HandDuffing, ctl, &mut rk, &Z0, &o).unwrap()
    };
    let free = run(None);
    let u_free = free.metrics.max_abs_u[0];
    let u_max = 0.5 * u_free;
    let sat = run(Some(Saturation::new(u_max)));
    assert!(matches!(sat.stop, StopReason::Completed));
    let u_sat = (0..sat.record.len())
        .map(|k| sat.record.u(k)[0].abs())
        .fold(0.0, f64::max);
    eprintln!(
        "saturation: unsaturated max|u| = {u_free:.3}, u_max = {u_max:.3}, saturated max|u| = {u_sat:.3}, \
         ‖z(7)‖ = {:.3e} (free {:.3e}), κ̂(7) = {:?} (free {:?})",
        sat.metrics.final_norm_z,
        free.metrics.final_norm_z,
        sat.metrics.final_kappa_hat,
        free.metrics.final_kappa_hat
    );
    assert!(u_sat <= u_max * (1.0 + 1e-12));
    assert!((u_sat - u_max).abs() < 1e-9, "the limit is reached");
    assert!(sat
        .record
        .z(sat.record.len() - 1)
        .iter()
        .all(|x| x.is_finite()));
}

/// ż = [0 0; …] z + B* u with B* = [0 0; B2] (n = 3, m = 2, no drift).
struct Model2 {
    b2: [[f64; 2]; 2],
}

impl smc_core::ModelDims for Model2 {
    type N = nalgebra::Dyn;
    type M = nalgebra::Dyn;
    fn dims(&self) -> (nalgebra::Dyn, nalgebra::Dyn) {
        (nalgebra::Dyn(3), nalgebra::Dyn(2))
    }
}

impl NominalModel<f64> for Model2 {
    fn state_dim(&self) -> usize {
        3
    }
    fn input_dim(&self) -> usize {
        2
    }
    fn drift(&self, _t: f64, _z: &[f64], out: &mut [f64]) {
        out.fill(0.0);
    }
    fn input_matrix(&self, out: &mut [f64]) {
        // Column-major 3×2: rows 1, 2 carry B2.
        out.copy_from_slice(&[
            0.0,
            self.b2[0][0],
            self.b2[1][0],
            0.0,
            self.b2[0][1],
            self.b2[1][1],
        ]);
    }
}

fn qb_controller(b2: [[f64; 2]; 2]) -> Result<f64, ControlError> {
    let surface =
        LinearSurface::<f64, Dyn, Dyn>::new(&DMatrix::from_row_slice(2, 1, &[1.0, 0.5])).unwrap();
    let law = PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap();
    SlidingModeController::new(surface, Model2 { b2 }, law).map(|c| c.qb_condition())
}

#[test]
fn singular_and_ill_conditioned_qb_star_are_rejected_at_construction() {
    // Q = [Υ I] and B* = [0; B2] give QB* = B2 exactly.
    assert!((qb_controller([[1.0, 0.0], [0.0, 1.0]]).unwrap() - 1.0).abs() < 1e-12);
    assert!((qb_controller([[2.0, 0.0], [0.0, 0.5]]).unwrap() - 4.0).abs() < 1e-12);
    match qb_controller([[1.0, 1.0], [1.0, 1.0]]) {
        Err(ControlError::IllConditioned { condition, .. }) => {
            assert!(condition > 1e15 || condition.is_infinite(), "{condition}")
        }
        other => panic!("singular QB* accepted: {other:?}"),
    }
    // [[1, 1], [1, 1 + e]] is symmetric positive definite with eigenvalues
    // ((2 + e) ± √((2 + e)² − 4e))/2: condition ≈ 4/e = 4e10 > the default 1e8.
    let e: f64 = 1e-10;
    let disc = ((2.0 + e) * (2.0 + e) - 4.0 * e).sqrt();
    let expect = (2.0 + e + disc) / (2.0 + e - disc);
    match qb_controller([[1.0, 1.0], [1.0, 1.0 + e]]) {
        Err(ControlError::IllConditioned {
            condition,
            threshold,
            ..
        }) => {
            eprintln!(
                "ill-conditioned: cond = {condition:e} (exact {expect:e}), threshold {threshold:e}"
            );
            assert!(
                (condition / expect - 1.0).abs() < 1e-3,
                "{condition} vs {expect}"
            );
            assert_eq!(threshold, 1e8);
        }
        other => panic!("ill-conditioned QB* accepted: {other:?}"),
    }
}
