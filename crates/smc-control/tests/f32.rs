//! The paper's controller (eq. 26–28) in `f32`, the scalar of an FPU-only-single-precision
//! microcontroller, against the same controller in `f64`: one step at many states, and a whole
//! fixed-step closed loop on the paper's Lorenz example written with fixed-size arrays only.
//!
//! Tolerances are set for f32 (ε32 = 2^-23 ≈ 1.19e-7), from a first-order error bound:
//! `s` and `ṡ_drift` are short dot products with a componentwise rounding error
//! `≤ c ε32 Σ|terms|` (`M_s`, `M_d` below, computed in f64); the reaching law amplifies an error
//! δs by its Lipschitz constant at s, `g‖s‖^(-1/2) + k3` (plus `k2/‖s‖` for σ̇ and
//! `‖QB*‖/(4δ‖s‖^½)` for κ̂̇), and adds its own rounding `∝ g‖s‖^½ + k3‖s‖ + ‖σ‖`. States are
//! drawn with ‖s‖ ≥ 0.05 so that the bound is finite; `c = 64` covers the γ_k constants of
//! the ≤ 8-term sums and the ≤ 3 ulp of `powf`/`sqrt`.

use nalgebra::{U2, U3};
use proptest::prelude::*;
use smc_control::{PaperAsta, PaperAstaGains, SlidingModeController};
use smc_core::{ControlOutput, Controller, NominalModel, Real, SlidingSurface};
use smc_surface::LorenzSurface;

const EPS32: f64 = f32::EPSILON as f64;

/// The paper's nominal Lorenz model (eq. 42), generic over the scalar, fixed size, no_std-able.
#[derive(Clone, Copy, Debug)]
struct Lorenz;
impl<T: Real> NominalModel<T> for Lorenz {
    fn state_dim(&self) -> usize {
        3
    }
    fn input_dim(&self) -> usize {
        2
    }
    fn drift(&self, _t: T, z: &[T], out: &mut [T]) {
        let l = T::lit;
        out[0] = l(-8.0) * z[0] + l(8.0) * z[1];
        out[1] = l(60.0) * z[0] - z[1] - z[0] * z[2];
        out[2] = l(-10.0 / 3.0) * z[2] + z[0] * z[1];
    }
    fn input_matrix(&self, out: &mut [T]) {
        let (o, i) = (T::zero(), T::one());
        out.copy_from_slice(&[o, i, o, o, o, i]);
    }
}

impl smc_core::ModelDims for Lorenz {
    type N = U3;
    type M = U2;
    fn dims(&self) -> (U3, U2) {
        (U3, U2)
    }
}

type Ctl<T> = SlidingModeController<T, LorenzSurface<T>, Lorenz, PaperAsta<T>, U3, U2>;

fn controller<T: Real>() -> Ctl<T> {
    let s = LorenzSurface::<T>::paper_lorenz([T::lit(2.0), T::lit(4.0), T::lit(-5.0)]).unwrap();
    let law = PaperAsta::<T>::new(2, PaperAstaGains::LORENZ).unwrap();
    SlidingModeController::new(s, Lorenz, law).unwrap()
}

fn eval<T: Real>(c: &mut Ctl<T>, t: T, z: &[T; 3], w: &[T; 3]) -> ([T; 2], [T; 2], [T; 3]) {
    let (mut u, mut s, mut dw) = ([T::zero(); 2], [T::zero(); 2], [T::zero(); 3]);
    c.compute(
        t,
        z,
        w,
        ControlOutput {
            u: &mut u,
            s: &mut s,
            dw: &mut dw,
        },
    );
    (u, s, dw)
}

/// The first-order bound of the module docs at (z, w), in f64.
fn bound(z: &[f64; 3], w: &[f64; 3]) -> f64 {
    let surf = LorenzSurface::<f64>::paper_lorenz([2.0, 4.0, -5.0]).unwrap();
    let lin = surf.q() + surf.gamma_padded() * surf.z1_initial_norm();
    let lam = surf.lambda_padded();
    let mut a = [0.0; 3];
    NominalModel::<f64>::drift(&Lorenz, 0.0, z, &mut a);
    // magnitudes of the drift terms
    let ma = [
        8.0 * (z[0].abs() + z[1].abs()),
        60.0 * z[0].abs() + z[1].abs() + (z[0] * z[2]).abs(),
        10.0 / 3.0 * z[2].abs() + (z[0] * z[1]).abs(),
    ];
    let r = z[0].abs();
    let al = surf.alpha();
    let f = r.max(surf.epsilon()).powf(al - 1.0);
    let (mut ms, mut md) = (0.0f64, 0.0f64);
    for i in 0..2 {
        let mut si = lam[(i, 0)].abs() * r.powf(al);
        let mut di = lam[(i, 0)].abs() * f * ma[0];
        for j in 0..3 {
            si += (lin[(i, j)] * z[j]).abs();
            di += lin[(i, j)].abs() * ma[j];
        }
        ms = ms.max(si);
        md = md.max(di);
    }
    let mut s = [0.0; 2];
    surf.value(z, &mut s);
    let ns = (s[0] * s[0] + s[1] * s[1]).sqrt();
    let g = 2.1 + w[2];
    let lip = g / ns.sqrt() + 10.0 + 0.2 / ns + 1.0 / (4.0 * 0.15 * ns.sqrt());
    let own = g * ns.sqrt() + 10.0 * ns + w[0].abs() + w[1].abs();
    64.0 * EPS32 * (md + lip * ms + own)
}

proptest! {
    #[test]
    fn one_step_f32_matches_f64(
        z32 in prop::array::uniform3(-10.0f32..10.0),
        sig in prop::array::uniform2(-2.0f32..2.0),
        kappa in 0.5f32..5.0,
        t in 0.0f32..3.0,
    ) {
        let z = z32.map(f64::from);
        let w32 = [sig[0], sig[1], kappa];
        let w = w32.map(f64::from);
        let (u, s, dw) = eval(&mut controller::<f64>(), t as f64, &z, &w);
        prop_assume!((s[0] * s[0] + s[1] * s[1]).sqrt() >= 0.05);
        let (u32_, s32, dw32) = eval(&mut controller::<f32>(), t, &z32, &w32);
        let b = bound(&z, &w);
        for (x, y) in u32_.iter().chain(&s32).chain(&dw32).zip(u.iter().chain(&s).chain(&dw)) {
            prop_assert!((*x as f64 - y).abs() <= b, "f32 {x} vs f64 {y}, bound {b:e}");
        }
    }
}

/// The paper's Lorenz truth plant (eq. 41–42 with its uncertainty, scaled by ‖s‖^½), by hand.
fn plant_rhs<T: Real>(t: T, z: &[T; 3], u: &[T; 2], s: &[T; 2], dz: &mut [T; 3]) {
    let l = T::lit;
    let ns = (s[0] * s[0] + s[1] * s[1]).sqrt();
    let k = ns.sqrt();
    let s2t = (l(2.0) * t).sin();
    let h = l(0.5) * z[0] * z[0];
    let d1 = k * (h + s2t * z[0] + l(0.2) * z[1] + z[2] + t / l(6.0) + s2t * s2t)
        + l(0.1) * u[0]
        + l(0.5) * u[1];
    let d2 = k * (h + l(0.3) * z[0].cos() + l(0.5) * z[1] * z[2]) + l(0.7) * u[1];
    let mut a = [T::zero(); 3];
    NominalModel::<T>::drift(&Lorenz, t, z, &mut a);
    dz[0] = a[0];
    dz[1] = a[1] + u[0] + d1;
    dz[2] = a[2] + u[1] + d2;
}

/// Closed-loop right-hand side on y = [z; σ; κ̂] (controller memory is state).
fn loop_rhs<T: Real>(c: &mut Ctl<T>, t: T, y: &[T; 6], dy: &mut [T; 6]) {
    let z = [y[0], y[1], y[2]];
    let w = [y[3], y[4], y[5]];
    let (u, s, dw) = eval(c, t, &z, &w);
    let mut dz = [T::zero(); 3];
    plant_rhs(t, &z, &u, &s, &mut dz);
    dy[..3].copy_from_slice(&dz);
    dy[3..].copy_from_slice(&dw);
}

/// Fixed-step RK4 over fixed-size arrays (what an embedded target would run); returns z on a
/// 10 ms grid.
fn run<T: Real>(h: f64, t_final: f64) -> Vec<[f64; 3]> {
    let mut c = controller::<T>();
    let l = T::lit;
    let mut y = [l(2.0), l(4.0), l(-5.0), T::zero(), T::zero(), T::one()];
    let steps = (t_final / h).round() as usize;
    let every = (1e-2 / h).round() as usize;
    let hh = l(h);
    let mut out = vec![[2.0, 4.0, -5.0]];
    for k in 0..steps {
        let t = l(k as f64 * h);
        let (mut k1, mut k2, mut k3, mut k4) = (
            [T::zero(); 6],
            [T::zero(); 6],
            [T::zero(); 6],
            [T::zero(); 6],
        );
        let mut tmp = [T::zero(); 6];
        loop_rhs(&mut c, t, &y, &mut k1);
        for i in 0..6 {
            tmp[i] = y[i] + hh * l(0.5) * k1[i];
        }
        loop_rhs(&mut c, t + hh * l(0.5), &tmp, &mut k2);
        for i in 0..6 {
            tmp[i] = y[i] + hh * l(0.5) * k2[i];
        }
        loop_rhs(&mut c, t + hh * l(0.5), &tmp, &mut k3);
        for i in 0..6 {
            tmp[i] = y[i] + hh * k3[i];
        }
        loop_rhs(&mut c, t + hh, &tmp, &mut k4);
        for i in 0..6 {
            y[i] += hh / l(6.0) * (k1[i] + l(2.0) * (k2[i] + k3[i]) + k4[i]);
        }
        if (k + 1) % every == 0 {
            out.push([y[0].to_f64(), y[1].to_f64(), y[2].to_f64()]);
        }
    }
    out
}

/// The f32 loop reproduces the f64 loop: during the reaching phase (‖s‖ large, the law smooth)
/// to the propagated rounding level, and afterwards both settle near 0.
///
/// Measured (h = 1e-4, 3 s): max |z32 − z64| over [0, 0.5] s = 2.6e-6 (f32 rounding of
/// |z| ≤ 5 is 3e-7 per operation, accumulated over 5000 steps); residual max ‖z‖ over
/// [2, 3] s = 6.4e-8 in f32 and 5.9e-8 in f64 — f32 keeps its relative precision at small
/// magnitudes, and the residual is set by the disturbance, not by the scalar. Bounds:
/// 1e-4 ≈ 170 ε32 · max|z| for the gap, 1e-6 for both residuals.
#[test]
fn closed_loop_rk4_in_f32_tracks_f64_and_converges() {
    let a = run::<f64>(1e-4, 3.0);
    let b = run::<f32>(1e-4, 3.0);
    assert_eq!(a.len(), 301);
    assert_eq!(b.len(), 301);
    let mut early = 0.0f64;
    for k in 0..=50 {
        for i in 0..3 {
            early = early.max((a[k][i] - b[k][i]).abs());
        }
    }
    let resid = |v: &[[f64; 3]]| {
        v[200..]
            .iter()
            .map(|z| (z[0] * z[0] + z[1] * z[1] + z[2] * z[2]).sqrt())
            .fold(0.0, f64::max)
    };
    let (r64, r32) = (resid(&a), resid(&b));
    eprintln!(
        "max |z32 - z64| on [0, 0.5] s = {early:e}; residual after 2 s: f64 {r64:e}, f32 {r32:e}"
    );
    assert!(r64 < 1e-6, "f64 residual {r64:e}");
    assert!(r32 < 1e-6, "f32 residual {r32:e}");
    assert!(early < 1e-4, "f32 vs f64 early-phase gap {early:e}");
}
