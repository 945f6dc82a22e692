//! Theorem 1: the paper's examples by hand, the designer, and property tests of the Lyapunov
//! decrease (20) and the finite-time bound (24).

use nalgebra::{dmatrix, DMatrix, Dyn};
use proptest::prelude::*;
use smc_core::SlidingSurface;
use smc_surface::theorem1::{analyze, design, DesignTargets, Theorem1Report};
use smc_surface::{theorem1_v, theorem1_v_dot, InitialState, NonlinearSurface, SurfaceError};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

// ---------------------------------------------------------------------------------------------
// The paper's two examples
// ---------------------------------------------------------------------------------------------

struct Example {
    name: &'static str,
    a11: DMatrix<f64>,
    a12: DMatrix<f64>,
    ups: DMatrix<f64>,
    lam: DMatrix<f64>,
    gam: DMatrix<f64>,
    alpha: f64,
    z0: Vec<f64>,
}

fn duffing() -> Example {
    Example {
        name: "Duffing-Holmes",
        a11: dmatrix![0.0],
        a12: dmatrix![1.0],
        ups: dmatrix![0.52],
        lam: dmatrix![5.2],
        gam: dmatrix![8.0],
        alpha: 0.85,
        z0: vec![1.0, -5.0],
    }
}

fn lorenz() -> Example {
    Example {
        name: "Lorenz",
        a11: dmatrix![-8.0],
        a12: dmatrix![8.0, 0.0],
        ups: dmatrix![1.05; -0.25],
        lam: dmatrix![0.1; 1.0],
        gam: dmatrix![0.02; 0.2],
        alpha: 0.75,
        z0: vec![2.0, 4.0, -5.0],
    }
}

fn report(ex: &Example) -> Theorem1Report<f64> {
    analyze(&ex.a11, &ex.a12, &ex.ups, &ex.lam, &ex.gam, ex.alpha, 1e-12).unwrap()
}

#[test]
fn paper_examples_by_hand() {
    // Duffing: E = 0 − 1·0.52 = −0.52 → χ = 1.04, η = 5.2, θ = 8.
    let d = report(&duffing());
    assert!(close(d.chi, 1.04, 1e-14) && close(d.eta, 5.2, 1e-14) && close(d.theta, 8.0, 1e-14));
    assert!(d.satisfied());
    // Lorenz: E = −8 − 8·1.05 = −16.4 → χ = 32.8, η = 8·0.1 = 0.8, θ = 8·0.02 = 0.16.
    let l = report(&lorenz());
    assert!(close(l.e[(0, 0)], -16.4, 1e-14));
    assert!(close(l.chi, 32.8, 1e-14) && close(l.eta, 0.8, 1e-14) && close(l.theta, 0.16, 1e-14));
    assert!(l.satisfied());
    // t_f (24) from t0 = 0 on the manifold: hand-evaluated with the closed form.
    // Duffing: c = 1.04 + 16 = 17.04, 1−γ = 0.075, V^(1−γ) = 1 → ln(27.44/10.4)/(0.075·17.04).
    let tf_d = d.finite_time_bound(0.0, &[1.0], 1.0).unwrap();
    assert!(close(tf_d, (27.44f64 / 10.4).ln() / (0.075 * 17.04), 1e-14));
    assert!(close(tf_d, 0.759_151_797_1, 1e-9));
    // Lorenz: c = 32.8 + 0.64 = 33.44, 1−γ = 0.125, V^(1−γ) = 4^0.125.
    let tf_l = l.finite_time_bound(0.0, &[2.0], 2.0).unwrap();
    let w = 4f64.powf(0.125);
    assert!(close(
        tf_l,
        ((33.44 * w + 1.6) / 1.6).ln() / (0.125 * 33.44),
        1e-14
    ));
    assert!(close(tf_l, 0.778_105_720_0, 1e-9));
    // t0 shifts, V = 0 gives t0.
    assert!(close(
        l.finite_time_bound(2.5, &[2.0], 2.0).unwrap(),
        2.5 + tf_l,
        1e-14
    ));
    assert_eq!(l.finite_time_bound(1.0, &[0.0], 2.0).unwrap(), 1.0);
    let text = l.to_string();
    assert!(text.contains("(12)") && text.contains("32.8") && text.contains("all conditions"));
    println!("{}\n{}", d, l);
    println!("paper gains: t_f(Duffing) = {tf_d:.6} s, t_f(Lorenz) = {tf_l:.6} s");
}

#[test]
fn designer_recovers_paper_gains_up_to_null_space() {
    for ex in [duffing(), lorenz()] {
        let paper = report(&ex);
        let targets = DesignTargets {
            chi: paper.chi,
            eta: paper.eta,
            theta: paper.theta,
            alpha: ex.alpha,
        };
        let des = design(&ex.a11, &ex.a12, targets).unwrap();
        let r = des.analyze(&ex.a11, &ex.a12, 1e-12).unwrap();
        assert!(r.satisfied());
        assert!(close(r.chi, paper.chi, 1e-13));
        assert!(close(r.eta, paper.eta, 1e-13));
        assert!(close(r.theta, paper.theta, 1e-13));
        // Differences lie in the null space of A12.
        for (a, b) in [
            (&des.upsilon, &ex.ups),
            (&des.lambda, &ex.lam),
            (&des.gamma, &ex.gam),
        ] {
            assert!((&ex.a12 * (a - b)).norm() < 1e-13);
        }
        let k = ex.a11.nrows();
        let c0 = ex.z0[..k].iter().map(|x| x * x).sum::<f64>().sqrt();
        let tf_p = paper.finite_time_bound(0.0, &ex.z0[..k], c0).unwrap();
        let tf_d = r.finite_time_bound(0.0, &ex.z0[..k], c0).unwrap();
        assert!(close(tf_p, tf_d, 1e-13));
        println!(
            "{}: designed Upsilon = {:?}, Lambda = {:?}, Gamma = {:?}; paper Upsilon = {:?}, \
             Lambda = {:?}, Gamma = {:?}; chi = {:.4}, eta = {:.4}, theta = {:.4}, t_f = {:.4} s",
            ex.name,
            des.upsilon.as_slice(),
            des.lambda.as_slice(),
            des.gamma.as_slice(),
            ex.ups.as_slice(),
            ex.lam.as_slice(),
            ex.gam.as_slice(),
            r.chi,
            r.eta,
            r.theta,
            tf_d
        );
    }
    // Duffing: A12 = 1 has no null space: the design *is* the paper's gains.
    let ex = duffing();
    let des = design(
        &ex.a11,
        &ex.a12,
        DesignTargets {
            chi: 1.04,
            eta: 5.2,
            theta: 8.0,
            alpha: 0.85,
        },
    )
    .unwrap();
    assert!(close(des.upsilon[(0, 0)], 0.52, 1e-14));
    assert!(close(des.lambda[(0, 0)], 5.2, 1e-14) && close(des.gamma[(0, 0)], 8.0, 1e-14));
    // Lorenz: the paper's second rows (−0.25, 1, 0.2) are pure null-space terms.
    let ex = lorenz();
    let des = design(
        &ex.a11,
        &ex.a12,
        DesignTargets {
            chi: 32.8,
            eta: 0.8,
            theta: 0.16,
            alpha: 0.75,
        },
    )
    .unwrap();
    assert!(close(des.upsilon[(0, 0)], 1.05, 1e-14) && des.upsilon[(1, 0)].abs() < 1e-15);
    let _: NonlinearSurface<f64, nalgebra::Const<3>, nalgebra::Const<2>> =
        des.surface(InitialState::Z(&ex.z0)).unwrap();
}

#[test]
fn designer_faster_targets_for_the_examples() {
    // A more aggressive design than the paper's, to report t_f side by side.
    for (ex, t) in [
        (
            duffing(),
            DesignTargets {
                chi: 4.0,
                eta: 5.2,
                theta: 8.0,
                alpha: 0.85,
            },
        ),
        (
            lorenz(),
            DesignTargets {
                chi: 32.8,
                eta: 4.0,
                theta: 0.5,
                alpha: 0.75,
            },
        ),
    ] {
        let des = design(&ex.a11, &ex.a12, t).unwrap();
        let r = des.analyze(&ex.a11, &ex.a12, 1e-12).unwrap();
        let k = ex.a11.nrows();
        let c0 = ex.z0[..k].iter().map(|x| x * x).sum::<f64>().sqrt();
        let tf = r.finite_time_bound(0.0, &ex.z0[..k], c0).unwrap();
        let tf_paper = report(&ex).finite_time_bound(0.0, &ex.z0[..k], c0).unwrap();
        assert!(tf < tf_paper, "{}: {tf} !< {tf_paper}", ex.name);
        println!(
            "{}: targets {:?} -> Upsilon {:?}, Lambda {:?}, Gamma {:?}, t_f = {:.4} s (paper {:.4} s)",
            ex.name,
            t,
            des.upsilon.as_slice(),
            des.lambda.as_slice(),
            des.gamma.as_slice(),
            tf,
            tf_paper
        );
    }
}

#[test]
fn designer_errors() {
    let t = DesignTargets {
        chi: 1.0,
        eta: 1.0,
        theta: 1.0,
        alpha: 0.5,
    };
    // n − m = 2 > m = 1: no full row rank possible.
    let e = design(&DMatrix::<f64>::zeros(2, 2), &dmatrix![1.0; 2.0], t).unwrap_err();
    assert!(
        matches!(
            e,
            SurfaceError::RankDeficient {
                rows: 2,
                cols: 1,
                rank: 1,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("2x1") && e.to_string().contains("rank 1"));
    // rank-deficient square A12.
    let e = design(
        &DMatrix::<f64>::zeros(2, 2),
        &dmatrix![1.0, 2.0; 2.0, 4.0],
        t,
    )
    .unwrap_err();
    assert!(
        matches!(e, SurfaceError::RankDeficient { rank: 1, .. }),
        "{e}"
    );
    let e = design(&dmatrix![0.0], &dmatrix![0.0, 0.0], t).unwrap_err();
    assert!(
        matches!(e, SurfaceError::RankDeficient { rank: 0, .. }),
        "{e}"
    );
    // bad targets and shapes
    let e = design(
        &dmatrix![0.0],
        &dmatrix![1.0],
        DesignTargets { chi: -1.0, ..t },
    )
    .unwrap_err();
    assert_eq!(
        e,
        SurfaceError::NotPositive {
            param: "chi",
            value: -1.0
        }
    );
    let e = design(
        &dmatrix![0.0],
        &dmatrix![1.0],
        DesignTargets { alpha: 1.0, ..t },
    )
    .unwrap_err();
    assert_eq!(e, SurfaceError::AlphaOutOfRange { value: 1.0 });
    let e = design(&dmatrix![0.0, 1.0], &dmatrix![1.0], t).unwrap_err();
    assert!(matches!(e, SurfaceError::Shape { param: "a11", .. }));
    // analysis: bound undefined
    let r = analyze(
        &dmatrix![1.0],
        &dmatrix![1.0],
        &dmatrix![0.0],
        &dmatrix![-1.0],
        &dmatrix![1.0],
        0.5,
        1e-9,
    )
    .unwrap();
    assert!(!r.eigen_conditions_hold());
    let e = r.finite_time_bound(0.0, &[1.0], 1.0).unwrap_err();
    assert!(matches!(e, SurfaceError::BoundUndefined { .. }), "{e}");
    assert!(matches!(
        r.finite_time_bound(0.0, &[1.0, 2.0], 1.0).unwrap_err(),
        SurfaceError::Length {
            got: 2,
            expected: 1,
            ..
        }
    ));
}

#[test]
fn asymmetric_matrices_are_reported_and_symmetric_parts_used() {
    // n − m = 2, m = 2, A12 = I: E = A11 − Υ, A12Λ = Λ.
    let a11 = DMatrix::<f64>::zeros(2, 2);
    let a12 = DMatrix::<f64>::identity(2, 2);
    let ups = dmatrix![2.0, 1.0; 0.0, 2.0]; // E = −Υ, sym(E) = [[−2, −0.5], [−0.5, −2]]
    let lam = dmatrix![1.0, 3.0; -3.0, 1.0]; // sym = I (skew part ignored by zᵀΛz)
    let gam = dmatrix![0.5, 0.0; 0.0, 0.25];
    let r = analyze(&a11, &a12, &ups, &lam, &gam, 0.5, 1e-9).unwrap();
    assert!(!r.symmetry[0].symmetric && !r.symmetry[1].symmetric && r.symmetry[2].symmetric);
    // ‖E − Eᵀ‖/‖E‖ = √2 / √9
    assert!(close(r.symmetry[0].asymmetry, 2f64.sqrt() / 3.0, 1e-14));
    // λmax(E + Eᵀ) = 2·(−2 + 0.5) = −3 → χ = 3; η = 1; θ = 0.25.
    assert!(close(r.chi, 3.0, 1e-13) && close(r.eta, 1.0, 1e-13) && close(r.theta, 0.25, 1e-13));
    assert!(r.eigen_conditions_hold() && !r.satisfied());
    assert!(r.to_string().contains("NOT symmetric"));
}

// ---------------------------------------------------------------------------------------------
// Property tests
// ---------------------------------------------------------------------------------------------

/// `ż1 = A11 z1 + A12 z2` with z2 taken from the surface itself: z2 = z2_trial − s(z1, z2_trial).
fn reduced_rhs(
    sf: &NonlinearSurface<f64, Dyn, Dyn>,
    a11: &DMatrix<f64>,
    a12: &DMatrix<f64>,
    z1: &[f64],
    z2_trial: &[f64],
    buf: &mut Vec<f64>,
    s: &mut [f64],
    dz1: &mut [f64],
) {
    let k = z1.len();
    let m = z2_trial.len();
    buf.clear();
    buf.extend_from_slice(z1);
    buf.extend_from_slice(z2_trial);
    sf.value(buf, s);
    for i in 0..m {
        buf[k + i] -= s[i];
    }
    for i in 0..k {
        let mut acc = 0.0;
        for j in 0..k {
            acc += a11[(i, j)] * z1[j];
        }
        for j in 0..m {
            acc += a12[(i, j)] * buf[k + j];
        }
        dz1[i] = acc;
    }
}

#[derive(Debug, Clone)]
struct Sys {
    k: usize,
    m: usize,
    a11: DMatrix<f64>,
    a12: DMatrix<f64>,
}

fn sys() -> impl Strategy<Value = Sys> {
    (1usize..=3, 0usize..=1).prop_flat_map(|(k, extra)| {
        let m = k + extra;
        (
            proptest::collection::vec(-5.0f64..5.0, k * k),
            proptest::collection::vec(-3.0f64..3.0, k * m),
        )
            .prop_map(move |(a, b)| Sys {
                k,
                m,
                a11: DMatrix::from_column_slice(k, k, &a),
                a12: DMatrix::from_column_slice(k, m, &b),
            })
    })
}

fn well_conditioned(a12: &DMatrix<f64>) -> bool {
    a12.singular_values().min() >= 0.2
}

/// A point of R^k with norm 10^log_r in direction `dir`.
fn point(dir: &[f64], log_r: f64) -> Option<Vec<f64>> {
    let n = dir.iter().map(|x| x * x).sum::<f64>().sqrt();
    if n < 1e-3 {
        return None;
    }
    let r = 10f64.powf(log_r);
    Some(dir.iter().map(|x| x / n * r).collect())
}

fn vnorm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Round-off scale of V̇ = 2 z1ᵀ(A11 z1 + A12 z2): the sizes of the terms that cancel.
fn rounding_scale(
    s: &Sys,
    ups: &DMatrix<f64>,
    lam: &DMatrix<f64>,
    gam: &DMatrix<f64>,
    alpha: f64,
    c0: f64,
    r: f64,
    z2t: &[f64],
) -> f64 {
    2.0 * r
        * (s.a11.norm() * r
            + s.a12.norm()
                * (ups.norm() * r
                    + lam.norm() * r.powf(alpha)
                    + gam.norm() * c0 * r
                    + 2.0 * vnorm(z2t)))
}

/// Relative tolerance of the Lyapunov checks, w.r.t. [`rounding_scale`]: a few dozen f64
/// roundings.
const LYAP_TOL: f64 = 1e-13;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// (1) Designed gains: on s = 0, V̇ = 2 z1ᵀ ż1 satisfies (20) — with equality, since the
    /// design makes E = −χ/2 I, A12Λ = ηI, A12Γ = θI.
    #[test]
    fn lyapunov_decrease_designed(
        s in sys(),
        chi in 0.1f64..10.0, eta in 0.1f64..5.0, theta in 0.01f64..5.0, alpha in 0.05f64..0.95,
        c0 in 0.0f64..5.0,
        dir in proptest::collection::vec(-1.0f64..1.0, 3), log_r in -4.0f64..2.0,
        z2t in proptest::collection::vec(-10.0f64..10.0, 4),
    ) {
        prop_assume!(well_conditioned(&s.a12));
        let z1 = match point(&dir[..s.k], log_r) { Some(p) => p, None => return Ok(()) };
        let d = design(&s.a11, &s.a12, DesignTargets { chi, eta, theta, alpha }).unwrap();
        let rep = d.analyze(&s.a11, &s.a12, 1e-9).unwrap();
        prop_assert!(rep.satisfied(), "{}", rep);
        prop_assert!(close(rep.chi, chi, 1e-9) && close(rep.eta, eta, 1e-9) && close(rep.theta, theta, 1e-9));
        let sf: NonlinearSurface<f64, Dyn, Dyn> = d.surface(InitialState::Z1Norm(c0)).unwrap();
        let z2t = &z2t[..s.m];
        let (mut buf, mut sv, mut dz1) = (Vec::new(), vec![0.0; s.m], vec![0.0; s.k]);
        reduced_rhs(&sf, &s.a11, &s.a12, &z1, z2t, &mut buf, &mut sv, &mut dz1);
        // the projected point is on the manifold
        let mut s2 = vec![0.0; s.m];
        sf.value(&buf, &mut s2);
        prop_assert!(vnorm(&s2) <= 1e-13 * (1.0 + vnorm(z2t) + d.upsilon.norm() * vnorm(&z1) * 10.0));
        let dec = rep.lyapunov_decrease(&z1, &dz1, c0);
        let (vdot, bound) = (dec.v_dot, dec.bound);
        let r = vnorm(&z1);
        prop_assert_eq!(dec.v, theorem1_v(&z1));
        prop_assert!(close(dec.v, r * r, 1e-14));
        prop_assert_eq!(bound, rep.lyapunov_rate_bound(smc_core::norm(&z1), c0));
        let tol = LYAP_TOL * rounding_scale(&s, &d.upsilon, &d.lambda, &d.gamma, alpha, c0, r, z2t);
        prop_assert!(dec.holds(tol), "vdot {vdot} > bound {bound} (+{tol})");
        prop_assert!(vdot <= bound + tol, "vdot {vdot} > bound {bound} (+{tol})");
        // Tightness: vdot − bound = 2z1ᵀ(sym E + χ/2 I)z1 − 2‖z1‖^(α−1)z1ᵀ(sym A12Λ − ηI)z1
        // − 2‖z1(0)‖z1ᵀ(sym A12Γ − θI)z1 exactly, so |vdot − bound| is bounded by how far the
        // *realised* matrices are from scalar (the designer hits its targets only to ~1e-12
        // relative; that accuracy is checked separately above at 1e-9) plus rounding.
        let dev = |m: &DMatrix<f64>, target: f64| {
            let sym = (m + m.transpose()) * 0.5 - DMatrix::identity(s.k, s.k) * target;
            sym.symmetric_eigenvalues().iter().fold(0.0f64, |a, &x| a.max(x.abs()))
        };
        let e = &s.a11 - &s.a12 * &d.upsilon;
        let slack = 2.0 * r * r * dev(&e, -rep.chi / 2.0)
            + 2.0 * r.powf(alpha + 1.0) * dev(&(&s.a12 * &d.lambda), rep.eta)
            + 2.0 * c0 * r * r * dev(&(&s.a12 * &d.gamma), rep.theta);
        prop_assert!(
            (vdot - bound).abs() <= tol + slack,
            "designed case should be tight: {vdot} vs {bound} (tol {tol}, realised-matrix slack {slack})"
        );
        prop_assert!(vdot < 0.0);
    }

    /// (1) Arbitrary gains (any shapes, not symmetric): (20) holds with χ, η, θ from
    /// [`analyze`] (symmetric parts), whatever their signs.
    #[test]
    fn lyapunov_bound_arbitrary_gains(
        s in sys(),
        g in proptest::collection::vec(-3.0f64..3.0, 36),
        alpha in 0.05f64..0.95, c0 in 0.0f64..5.0,
        dir in proptest::collection::vec(-1.0f64..1.0, 3), log_r in -4.0f64..2.0,
        z2t in proptest::collection::vec(-10.0f64..10.0, 4),
    ) {
        let (k, m) = (s.k, s.m);
        let z1 = match point(&dir[..k], log_r) { Some(p) => p, None => return Ok(()) };
        let ups = DMatrix::from_column_slice(m, k, &g[..m * k]);
        let lam = DMatrix::from_column_slice(m, k, &g[12..12 + m * k]);
        let gam = DMatrix::from_column_slice(m, k, &g[24..24 + m * k]);
        let rep = analyze(&s.a11, &s.a12, &ups, &lam, &gam, alpha, 1e-9).unwrap();
        let sf: NonlinearSurface<f64, Dyn, Dyn> =
            NonlinearSurface::new(&ups, &lam, &gam, alpha, InitialState::Z1Norm(c0)).unwrap();
        let z2t = &z2t[..m];
        let (mut buf, mut sv, mut dz1) = (Vec::new(), vec![0.0; m], vec![0.0; k]);
        reduced_rhs(&sf, &s.a11, &s.a12, &z1, z2t, &mut buf, &mut sv, &mut dz1);
        // on a full state: z = [z1; z2 on the manifold], ż1 from (14) in the first k entries
        let mut zdot = dz1.clone();
        zdot.extend(std::iter::repeat_n(f64::NAN, m)); // ż2 is not used by (20)
        let dec = rep.lyapunov_decrease_at_state(&buf, &zdot, c0);
        let (vdot, bound) = (dec.v_dot, dec.bound);
        let r = vnorm(&z1);
        prop_assert_eq!(vdot, theorem1_v_dot(&z1, &dz1));
        prop_assert_eq!(bound, rep.lyapunov_rate_bound_at(&z1, c0));
        let tol = LYAP_TOL * rounding_scale(&s, &ups, &lam, &gam, alpha, c0, r, z2t);
        prop_assert!(vdot <= bound + tol, "vdot {vdot} > bound {bound} (+{tol})\n{rep}");
        prop_assert!(dec.margin() >= -tol);
    }
}

/// Classical RK4 on the reduced dynamics (14) until ‖z1‖ < eps or t > t_end; returns the hit
/// time (None if not reached).
fn hit_time(
    sf: &NonlinearSurface<f64, Dyn, Dyn>,
    s: &Sys,
    z1_0: &[f64],
    h: f64,
    eps: f64,
    t_end: f64,
) -> Option<f64> {
    let k = s.k;
    let z2t = vec![0.0; s.m];
    let mut z = z1_0.to_vec();
    let (mut buf, mut sv) = (Vec::with_capacity(k + s.m), vec![0.0; s.m]);
    let mut k1 = vec![0.0; k];
    let mut k2 = vec![0.0; k];
    let mut k3 = vec![0.0; k];
    let mut k4 = vec![0.0; k];
    let mut tmp = vec![0.0; k];
    let mut t = 0.0;
    while t <= t_end {
        if vnorm(&z) < eps {
            return Some(t);
        }
        reduced_rhs(sf, &s.a11, &s.a12, &z, &z2t, &mut buf, &mut sv, &mut k1);
        for i in 0..k {
            tmp[i] = z[i] + 0.5 * h * k1[i];
        }
        reduced_rhs(sf, &s.a11, &s.a12, &tmp, &z2t, &mut buf, &mut sv, &mut k2);
        for i in 0..k {
            tmp[i] = z[i] + 0.5 * h * k2[i];
        }
        reduced_rhs(sf, &s.a11, &s.a12, &tmp, &z2t, &mut buf, &mut sv, &mut k3);
        for i in 0..k {
            tmp[i] = z[i] + h * k3[i];
        }
        reduced_rhs(sf, &s.a11, &s.a12, &tmp, &z2t, &mut buf, &mut sv, &mut k4);
        for i in 0..k {
            z[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        t += h;
    }
    None
}

const HIT_EPS: f64 = 1e-4;
const STEP: f64 = 1e-4;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// (2) Finite time: integrating (14) from z1(0), ‖z1‖ falls below ε = 1e-4 no later than
    /// t_f of (24) (+ one step). The gains are a design perturbed in the full space (so E is
    /// generally not symmetric and the flow not radial); χ, η, θ come from `analyze`.
    #[test]
    fn finite_time_bound_holds(
        s in sys(),
        chi in 0.5f64..10.0, eta in 0.5f64..5.0, theta in 0.05f64..2.0, alpha in 0.3f64..0.9,
        pert in proptest::collection::vec(-0.3f64..0.3, 36),
        dir in proptest::collection::vec(-1.0f64..1.0, 3), log_r in -1.0f64..0.5,
    ) {
        prop_assume!(well_conditioned(&s.a12));
        let (k, m) = (s.k, s.m);
        let z1_0 = match point(&dir[..k], log_r) { Some(p) => p, None => return Ok(()) };
        let c0 = vnorm(&z1_0);
        let d = design(&s.a11, &s.a12, DesignTargets { chi, eta, theta, alpha }).unwrap();
        let p = |off: usize| DMatrix::from_column_slice(m, k, &pert[off..off + m * k]);
        let ups = &d.upsilon + p(0);
        let lam = &d.lambda + p(12);
        let gam = &d.gamma + p(24);
        let rep = analyze(&s.a11, &s.a12, &ups, &lam, &gam, alpha, 1e-9).unwrap();
        prop_assume!(rep.eta > 0.05 && rep.chi + 2.0 * rep.theta * c0 > 0.05);
        let tf = rep.finite_time_bound(0.0, &z1_0, c0).unwrap();
        prop_assume!(tf <= 15.0);
        let sf: NonlinearSurface<f64, Dyn, Dyn> =
            NonlinearSurface::new(&ups, &lam, &gam, alpha, InitialState::Z1Norm(c0)).unwrap();
        let hit = hit_time(&sf, &s, &z1_0, STEP, HIT_EPS, tf + 2.0 * STEP);
        prop_assert!(hit.is_some(), "||z1|| not below {HIT_EPS} by t_f = {tf}\n{rep}");
    }

    /// (2) For designed gains (24) is tight: the flow is radial with
    /// V̇ = −(χ+2θ‖z1(0)‖)V − 2ηV^γ, so the time to reach ε is t_f(z1(0)) − t_f(ε) exactly;
    /// RK4 with h = 1e-4 reproduces it to a few steps.
    #[test]
    fn finite_time_bound_is_tight_for_designs(
        s in sys(),
        chi in 0.5f64..10.0, eta in 0.5f64..5.0, theta in 0.05f64..2.0, alpha in 0.3f64..0.9,
        dir in proptest::collection::vec(-1.0f64..1.0, 3), log_r in -1.0f64..0.5,
    ) {
        prop_assume!(well_conditioned(&s.a12));
        let k = s.k;
        let z1_0 = match point(&dir[..k], log_r) { Some(p) => p, None => return Ok(()) };
        let c0 = vnorm(&z1_0);
        let d = design(&s.a11, &s.a12, DesignTargets { chi, eta, theta, alpha }).unwrap();
        let rep = d.analyze(&s.a11, &s.a12, 1e-9).unwrap();
        let tf = rep.finite_time_bound(0.0, &z1_0, c0).unwrap();
        prop_assume!(tf <= 15.0);
        let mut e1 = vec![0.0; k];
        e1[0] = HIT_EPS;
        let t_rest = rep.finite_time_bound(0.0, &e1, c0).unwrap();
        let sf: NonlinearSurface<f64, Dyn, Dyn> = d.surface(InitialState::Z1Norm(c0)).unwrap();
        let hit = hit_time(&sf, &s, &z1_0, STEP, HIT_EPS, tf + 2.0 * STEP).unwrap();
        prop_assert!(hit <= tf + STEP);
        prop_assert!((hit - (tf - t_rest)).abs() <= 3.0 * STEP,
            "hit {hit} vs t_f − t_f(eps) = {}", tf - t_rest);
    }
}

#[test]
fn errors_name_their_parameter() {
    let a11 = nalgebra::DMatrix::from_row_slice(1, 1, &[-8.0]);
    let a12 = nalgebra::DMatrix::from_row_slice(1, 2, &[8.0, 0.0]);
    let t = smc_surface::theorem1::DesignTargets {
        chi: 2.0,
        eta: -1.0,
        theta: 0.05,
        alpha: 0.75,
    };
    let e = smc_surface::theorem1::design(&a11, &a12, t).unwrap_err();
    assert_eq!(e.param(), Some("eta"), "{e}");
    let t = smc_surface::theorem1::DesignTargets {
        eta: 1.0,
        alpha: 1.5,
        ..t
    };
    let e = smc_surface::theorem1::design(&a11, &a12, t).unwrap_err();
    assert_eq!(e.param(), Some("alpha"), "{e}");
}
