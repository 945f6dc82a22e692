//! Closed-loop tests of the reconstructions on the paper's two examples (Section IV), with the
//! plants written locally (smc-plant / smc-sim had not landed when these were written) and a
//! plain fixed-step RK4 over `[z; w]`.

use nalgebra::DMatrix;
use smc_compare::{SmcNdo, SmcNdoParams, Switching, TsmcLmi};
use smc_core::{ControlOutput, Controller, NominalModel};

/// Nominal model `a(t,z) = A z + B f(t,z)` with a function pointer for f.
#[derive(Clone)]
struct Nominal {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    f: fn(f64, &[f64], &mut [f64]),
}

impl NominalModel<f64> for Nominal {
    fn state_dim(&self) -> usize {
        self.a.nrows()
    }
    fn input_dim(&self) -> usize {
        self.b.ncols()
    }
    fn drift(&self, t: f64, z: &[f64], out: &mut [f64]) {
        let (n, m) = (self.a.nrows(), self.b.ncols());
        let mut f = [0.0; 4];
        (self.f)(t, z, &mut f[..m]);
        for i in 0..n {
            let mut acc = 0.0;
            for j in 0..n {
                acc += self.a[(i, j)] * z[j];
            }
            for j in 0..m {
                acc += self.b[(i, j)] * f[j];
            }
            out[i] = acc;
        }
    }
    fn input_matrix(&self, out: &mut [f64]) {
        out.copy_from_slice(self.b.as_slice());
    }
}

const L_EXC: f64 = 3.97;
const OMEGA: f64 = 0.68;

fn duffing_f(t: f64, z: &[f64], f: &mut [f64]) {
    f[0] = -z[0].powi(3) + L_EXC * (OMEGA * t).cos();
}

fn lorenz_f(_t: f64, z: &[f64], f: &mut [f64]) {
    f[0] = -z[0] * z[2];
    f[1] = z[0] * z[1];
}

fn duffing_model() -> Nominal {
    let (a, b) = smc_compare::paper_duffing_pair();
    Nominal { a, b, f: duffing_f }
}

fn lorenz_model() -> Nominal {
    let (a, b) = smc_compare::paper_lorenz_pair();
    Nominal { a, b, f: lorenz_f }
}

/// The paper's Duffing uncertainty: d = ½cos(5πt) + ⅕ sin z1 + 2 z1 z2 + 0.1 u.
fn duffing_d(t: f64, z: &[f64], u: &[f64], _s_norm: f64, d: &mut [f64]) {
    d[0] = 0.5 * (5.0 * std::f64::consts::PI * t).cos()
        + 0.2 * z[0].sin()
        + 2.0 * z[0] * z[1]
        + 0.1 * u[0];
}

/// The paper's Lorenz uncertainty, with the ‖s‖^(1/2) factor supplied by the caller.
fn lorenz_d(t: f64, z: &[f64], u: &[f64], s_norm: f64, d: &mut [f64]) {
    let r = s_norm.sqrt();
    let row = (2.0 * t).sin() * z[0] + 0.2 * z[1] + z[2];
    d[0] =
        r * (0.5 * z[0] * z[0] + row + t / 6.0 + (2.0 * t).sin().powi(2)) + 0.1 * u[0] + 0.5 * u[1];
    d[1] = r * (0.5 * z[0] * z[0] + 0.3 * z[0].cos() + 0.5 * z[1] * z[2]) + 0.7 * u[1];
}

/// The paper's surface (9) for the Lorenz example, for the ‖s‖ factor of the uncertainty.
fn paper_lorenz_surface_norm(z: &[f64], z1_0: f64) -> f64 {
    let z1 = z[0];
    let a1 = z1.abs();
    let nl = if a1 > 0.0 { a1.powf(0.75 - 1.0) } else { 0.0 };
    let s1 = 1.05 * z1 + z[1] + (0.1 * nl + 0.02 * z1_0.abs()) * z1;
    let s2 = -0.25 * z1 + z[2] + (1.0 * nl + 0.2 * z1_0.abs()) * z1;
    (s1 * s1 + s2 * s2).sqrt()
}

#[derive(Clone, Copy, PartialEq)]
enum SFactor {
    Own,
    PaperSurface,
}

struct Run {
    final_norm: f64,
    max_norm: f64,
    max_d: f64,
    max_u: f64,
    /// max ‖z‖ over the last 10 % of the run
    tail_norm: f64,
}

/// RK4 on [z; w] with the truth model ż = A z + B (f + u + d).
fn simulate<C: Controller<f64>>(
    ctrl: &mut C,
    nominal: &Nominal,
    d_fn: fn(f64, &[f64], &[f64], f64, &mut [f64]),
    s_factor: SFactor,
    z0: &[f64],
    t_end: f64,
    h: f64,
) -> Run {
    let n = nominal.state_dim();
    let m = nominal.input_dim();
    let k = ctrl.memory_dim();
    let mut y = vec![0.0; n + k];
    y[..n].copy_from_slice(z0);
    ctrl.init_memory(0.0, z0, &mut y[n..]);
    let z1_0 = z0[0];
    let mut u = vec![0.0; m];
    let mut s = vec![0.0; m];
    let mut dw = vec![0.0; k];
    let mut d = vec![0.0; m];
    let mut drift = vec![0.0; n];
    let mut rhs = |t: f64, y: &[f64], dy: &mut [f64], stats: &mut (f64, f64)| {
        let (z, w) = y.split_at(n);
        ctrl.compute(
            t,
            z,
            w,
            ControlOutput {
                u: &mut u,
                s: &mut s,
                dw: &mut dw,
            },
        );
        let s_norm = match s_factor {
            SFactor::Own => s.iter().map(|v| v * v).sum::<f64>().sqrt(),
            SFactor::PaperSurface => paper_lorenz_surface_norm(z, z1_0),
        };
        d_fn(t, z, &u, s_norm, &mut d);
        nominal.drift(t, z, &mut drift);
        for i in 0..n {
            let mut acc = drift[i];
            for j in 0..m {
                acc += nominal.b[(i, j)] * (u[j] + d[j]);
            }
            dy[i] = acc;
        }
        dy[n..].copy_from_slice(&dw);
        stats.0 = stats.0.max(d.iter().map(|v| v * v).sum::<f64>().sqrt());
        stats.1 = stats.1.max(u.iter().map(|v| v * v).sum::<f64>().sqrt());
    };
    let dim = n + k;
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (
        vec![0.0; dim],
        vec![0.0; dim],
        vec![0.0; dim],
        vec![0.0; dim],
        vec![0.0; dim],
    );
    let steps = (t_end / h).round() as usize;
    let mut stats = (0.0f64, 0.0f64);
    let mut max_norm = 0.0f64;
    let mut tail_norm = 0.0f64;
    let znorm = |y: &[f64]| y[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
    for step in 0..steps {
        let t = step as f64 * h;
        rhs(t, &y, &mut k1, &mut stats);
        for i in 0..dim {
            tmp[i] = y[i] + 0.5 * h * k1[i];
        }
        rhs(t + 0.5 * h, &tmp, &mut k2, &mut stats);
        for i in 0..dim {
            tmp[i] = y[i] + 0.5 * h * k2[i];
        }
        rhs(t + 0.5 * h, &tmp, &mut k3, &mut stats);
        for i in 0..dim {
            tmp[i] = y[i] + h * k3[i];
        }
        rhs(t + h, &tmp, &mut k4, &mut stats);
        for i in 0..dim {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        let nz = znorm(&y);
        assert!(nz.is_finite(), "state blew up at t = {t}");
        max_norm = max_norm.max(nz);
        if step as f64 >= 0.9 * steps as f64 {
            tail_norm = tail_norm.max(nz);
        }
    }
    Run {
        final_norm: znorm(&y),
        max_norm,
        max_d: stats.0,
        max_u: stats.1,
        tail_norm,
    }
}

fn report(name: &str, r: &Run) {
    eprintln!(
        "{name}: final ‖z‖ = {:.3e}, tail max ‖z‖ = {:.3e}, max ‖z‖ = {:.3}, max ‖d‖ = {:.3}, max ‖u‖ = {:.3}",
        r.final_norm, r.tail_norm, r.max_norm, r.max_d, r.max_u
    );
}

#[test]
fn tsmc_lmi_stabilises_duffing() {
    let mut c = TsmcLmi::paper_duffing(duffing_model()).unwrap();
    let m = c.design().margins;
    eprintln!(
        "Duffing LMI: λmax = {:.4e}, normalized margin = {:.4}, abscissa(A+BF) = {:.4}, F = {}",
        m.lmi_max_eig,
        m.normalized_margin,
        m.closed_loop_abscissa,
        c.design().f
    );
    let r = simulate(
        &mut c,
        &duffing_model(),
        duffing_d,
        SFactor::Own,
        &[1.0, -5.0],
        7.0,
        1e-4,
    );
    report("TSMC-LMI Duffing", &r);
    assert!(r.tail_norm < 1e-2, "not stabilised: {}", r.tail_norm);
    // The method's own assumption ‖d‖ ≤ d̄ must have held for the guarantee to apply.
    assert!(
        r.max_d <= c.params().d_bar,
        "d̄ = {} violated: {}",
        c.params().d_bar,
        r.max_d
    );
}

#[test]
fn smc_ndo_stabilises_duffing() {
    let mut c = SmcNdo::paper_duffing(duffing_model()).unwrap();
    let r = simulate(
        &mut c,
        &duffing_model(),
        duffing_d,
        SFactor::Own,
        &[1.0, -5.0],
        7.0,
        1e-4,
    );
    report("SMC-NDO Duffing", &r);
    assert!(r.tail_norm < 1e-2, "not stabilised: {}", r.tail_norm);
}

#[test]
fn both_stabilise_lorenz_with_either_s_factor() {
    for factor in [SFactor::Own, SFactor::PaperSurface] {
        let tag = if factor == SFactor::Own {
            "own s"
        } else {
            "paper s"
        };
        let mut c = TsmcLmi::paper_lorenz(lorenz_model()).unwrap();
        if factor == SFactor::Own {
            let m = c.design().margins;
            eprintln!(
                "Lorenz LMI: λmax = {:.4e}, normalized margin = {:.4}, abscissa(A+BF) = {:.4}, F = {}",
                m.lmi_max_eig,
                m.normalized_margin,
                m.closed_loop_abscissa,
                c.design().f
            );
        }
        let r = simulate(
            &mut c,
            &lorenz_model(),
            lorenz_d,
            factor,
            &[2.0, 4.0, -5.0],
            3.0,
            1e-4,
        );
        report(&format!("TSMC-LMI Lorenz ({tag})"), &r);
        assert!(
            r.tail_norm < 1e-2,
            "TSMC-LMI Lorenz ({tag}): {}",
            r.tail_norm
        );

        let mut c = SmcNdo::paper_lorenz(lorenz_model()).unwrap();
        let r = simulate(
            &mut c,
            &lorenz_model(),
            lorenz_d,
            factor,
            &[2.0, 4.0, -5.0],
            3.0,
            1e-4,
        );
        report(&format!("SMC-NDO Lorenz ({tag})"), &r);
        assert!(
            r.tail_norm < 1e-2,
            "SMC-NDO Lorenz ({tag}): {}",
            r.tail_norm
        );
    }
}

/// Constant disturbance, no switching: the estimation error must decay exactly like
/// `e^(−L B t)` (here L B = ℓ I), independent of the state trajectory.
#[test]
fn ndo_error_decays_at_the_gain_rate() {
    for ell in [2.0, 5.0] {
        let model = duffing_model();
        let b = model.b.clone();
        let params = SmcNdoParams {
            surface: DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
            k: 1.0,
            epsilon: 0.0,
            switching: Switching::Sign,
            observer_gain: SmcNdoParams::scalar_observer_gain(ell, &b).unwrap(),
            d_hat0: Vec::new(),
            sample_period: None,
        };
        let mut c = SmcNdo::new(model.clone(), params).unwrap();
        let d0 = 1.7;
        fn const_d(_t: f64, _z: &[f64], _u: &[f64], _s: f64, d: &mut [f64]) {
            d[0] = 1.7;
        }
        // Integrate manually and sample d̃(t) at t = 0.5, 1.0.
        let n = 2;
        let mut y = vec![0.5, -0.3, 0.0];
        c.init_memory(0.0, &[0.5, -0.3], &mut y[n..]);
        let h = 1e-4;
        let mut u = [0.0];
        let mut s = [0.0];
        let mut dw = [0.0];
        let mut d = [0.0];
        let mut drift = [0.0; 2];
        let mut f = |t: f64, y: &[f64], dy: &mut [f64], c: &mut SmcNdo<Nominal>| {
            c.compute(
                t,
                &y[..n],
                &y[n..],
                ControlOutput {
                    u: &mut u,
                    s: &mut s,
                    dw: &mut dw,
                },
            );
            const_d(t, &y[..n], &u, 0.0, &mut d);
            model.drift(t, &y[..n], &mut drift);
            dy[0] = drift[0];
            dy[1] = drift[1] + u[0] + d[0];
            dy[2] = dw[0];
        };
        let mut t = 0.0;
        let mut checks = vec![];
        let (mut k1, mut k2, mut k3, mut k4, mut tmp) =
            ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
        for step in 1..=10_000 {
            f(t, &y, &mut k1, &mut c);
            for i in 0..3 {
                tmp[i] = y[i] + 0.5 * h * k1[i];
            }
            f(t + 0.5 * h, &tmp, &mut k2, &mut c);
            for i in 0..3 {
                tmp[i] = y[i] + 0.5 * h * k2[i];
            }
            f(t + 0.5 * h, &tmp, &mut k3, &mut c);
            for i in 0..3 {
                tmp[i] = y[i] + h * k3[i];
            }
            f(t + h, &tmp, &mut k4, &mut c);
            for i in 0..3 {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            t = step as f64 * h;
            if step % 5000 == 0 {
                let mut dh = [0.0];
                c.estimate(&y[..n], &y[n..], &mut dh);
                checks.push((t, d0 - dh[0]));
            }
        }
        let e0 = d0; // d̂(0) = 0
        for (t, e) in checks {
            let expect = e0 * (-ell * t).exp();
            let measured_rate = -(e / e0).ln() / t;
            eprintln!("ℓ = {ell}: t = {t}, d̃ = {e:.6e}, expected {expect:.6e}, measured rate {measured_rate:.6}");
            assert!(
                (e - expect).abs() < 1e-8 * e0,
                "ℓ = {ell}, t = {t}: {e} vs {expect}"
            );
        }
    }
}

/// Sampled-data update of the observer: with `Γ`, `p⁺ = p + Γ ṗ` must equal the exact solution
/// of `ṗ = −L B p + c` over Ts (c held), here checked against the scalar closed form.
#[test]
fn ndo_sampled_update_is_exact_for_the_linear_part() {
    let model = duffing_model();
    let b = model.b.clone();
    let (ell, ts) = (7.0, 0.01);
    let params = SmcNdoParams {
        surface: DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
        k: 1.0,
        epsilon: 0.5,
        switching: Switching::Saturation { phi: 0.1 },
        observer_gain: SmcNdoParams::scalar_observer_gain(ell, &b).unwrap(),
        d_hat0: vec![0.3],
        sample_period: Some(ts),
    };
    let c = SmcNdo::new(model, params).unwrap();
    let (p0, pdot) = (0.4, -2.5);
    let cst = pdot + ell * p0; // ṗ = −ℓ p + c
    let exact = p0 * (-ell * ts).exp() + cst / ell * (1.0 - (-ell * ts).exp());
    let mut w = [p0];
    c.advance_sampled(ts, &mut w, &[pdot]);
    assert!((w[0] - exact).abs() < 1e-14, "{} vs {exact}", w[0]);
    // Another period falls back to Euler.
    let mut w2 = [p0];
    c.advance_sampled(2.0 * ts, &mut w2, &[pdot]);
    assert!((w2[0] - (p0 + 2.0 * ts * pdot)).abs() < 1e-15);
}

#[test]
fn compute_never_mutates_and_is_repeatable() {
    // Same arguments twice ⇒ same outputs (RK stages are trial points).
    let mut c = TsmcLmi::paper_lorenz(lorenz_model()).unwrap();
    let z = [0.3, -1.0, 2.0];
    let w = [0.1, -0.2];
    let (mut u1, mut s1, mut d1) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    let (mut u2, mut s2, mut d2) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    c.compute(
        0.4,
        &z,
        &w,
        ControlOutput {
            u: &mut u1,
            s: &mut s1,
            dw: &mut d1,
        },
    );
    c.compute(
        0.4,
        &z,
        &w,
        ControlOutput {
            u: &mut u2,
            s: &mut s2,
            dw: &mut d2,
        },
    );
    assert_eq!((u1, s1, d1), (u2, s2, d2));
    // s(0) = 0 by construction of the integral surface.
    let mut w0 = [0.0; 2];
    c.init_memory(0.0, &z, &mut w0);
    c.compute(
        0.0,
        &z,
        &w0,
        ControlOutput {
            u: &mut u1,
            s: &mut s1,
            dw: &mut d1,
        },
    );
    assert!(s1.iter().all(|v| v.abs() < 1e-14), "{s1:?}");
}

#[test]
fn invalid_parameters_are_errors() {
    let model = duffing_model();
    let b = model.b.clone();
    let good = SmcNdoParams {
        surface: DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
        k: 1.0,
        epsilon: 1.0,
        switching: Switching::Sign,
        observer_gain: SmcNdoParams::scalar_observer_gain(3.0, &b).unwrap(),
        d_hat0: Vec::new(),
        sample_period: None,
    };
    assert!(SmcNdo::new(model.clone(), good.clone()).is_ok());
    let mut bad = good.clone();
    bad.observer_gain = -bad.observer_gain; // −LB = +3: not Hurwitz
    assert!(SmcNdo::new(model.clone(), bad).is_err());
    let mut bad = good.clone();
    bad.surface = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]); // QB = 0
    match SmcNdo::new(model.clone(), bad).err().unwrap() {
        smc_compare::CompareError::BadMatrix { which, .. } => {
            assert_eq!(which, smc_compare::MatrixKey::QB);
            assert_eq!(which.as_str(), "q_b");
        }
        e => panic!("{e}"),
    }
    let mut bad = good.clone();
    bad.switching = Switching::Saturation { phi: 0.0 };
    let e = SmcNdo::new(model.clone(), bad).err().unwrap();
    assert_eq!(e.param(), Some("phi"));
    let mut bad = good.clone();
    bad.d_hat0 = vec![f64::NAN];
    assert!(matches!(
        SmcNdo::new(model.clone(), bad).err().unwrap(),
        smc_compare::CompareError::NonFinite { row: 0, col: 0, value, .. } if value.is_nan()
    ));
    let mut bad = good;
    bad.d_hat0 = vec![0.0, 1.0];
    assert!(SmcNdo::new(model, bad).is_err());
}

/// Feature `sdp`: the same TSMC-LMI law with the gain from the Clarabel path also stabilises.
#[cfg(feature = "sdp")]
#[test]
fn tsmc_lmi_with_sdp_design_stabilises_duffing() {
    use smc_lmi::{DecayRateLmi, SdpOptions};
    let base = TsmcLmi::paper_duffing(duffing_model()).unwrap();
    let params = base.params().clone();
    let (_, b) = smc_compare::paper_duffing_pair();
    let lmi = DecayRateLmi::new(params.a_lin.clone(), b, params.decay).unwrap();
    let design = lmi.solve_sdp(&SdpOptions::default()).unwrap();
    let mut c = TsmcLmi::with_design(duffing_model(), params, design).unwrap();
    let r = simulate(
        &mut c,
        &duffing_model(),
        duffing_d,
        SFactor::Own,
        &[1.0, -5.0],
        7.0,
        1e-4,
    );
    report("TSMC-LMI (SDP gain) Duffing", &r);
    assert!(r.tail_norm < 1e-2, "not stabilised: {}", r.tail_norm);
}
