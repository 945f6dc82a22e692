//! Continuous-time matrix equations for later designs (LMI/TSMC, LQR surfaces):
//! the Lyapunov equation and the algebraic Riccati equation, pure Rust (faer inside).
//!
//! faer 0.24 exposes no real Schur form, so Bartels–Stewart / Schur-vector methods are not
//! available without writing a QR algorithm; both solvers use the **matrix sign function**
//! (Newton iteration `Z ← (cZ + (cZ)⁻¹)/2` with determinant scaling `c = |det Z|^(−1/N)`,
//! Roberts 1971 / Byers 1987), which is backward stable enough for design sizes and converges
//! quadratically once the scaling has gathered the spectrum.

use crate::assumptions::{check_pair, check_stabilizable};
use crate::fmt::{cplx, sci};
use crate::util::{
    check_shape, check_square, check_symmetric, eigenvalues, eigenvalues_faer, from_faer,
    inverse_logdet, norm1, rightmost, to_dmatrix, to_faer,
};
use crate::LinalgError;
use core::fmt;
use faer::linalg::solvers::{Solve, SolveLstsq};
use faer::{Mat, Scale};
use nalgebra::{Complex, DMatrix, Dim, Matrix, RawStorage};

/// Relative asymmetry ‖M − Mᵀ‖_F/‖M‖_F accepted for Q and R (they are then symmetrised).
pub const SYMMETRY_TOL: f64 = 1e-10;

/// Iteration cap of the sign-function iterations.
pub const MAX_SIGN_ITERATIONS: usize = 100;

/// Newton–Kleinman refinement steps applied after the Hamiltonian sign function (at most;
/// a step is kept only if it lowers the residual, and the refinement stops once a step
/// no longer halves it).
pub const CARE_REFINEMENT_STEPS: usize = 8;

/// Iterative-refinement steps of the Lyapunov solvers (at most; each solves the residual
/// equation `A E + E Aᵀ + R(X) = 0` again, is kept only if it lowers the residual, and the
/// refinement stops once a step no longer halves it).
pub const LYAPUNOV_REFINEMENT_STEPS: usize = 4;

/// Solution of a Lyapunov equation.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct LyapunovSolution {
    /// The symmetric solution X.
    pub x: DMatrix<f64>,
    /// Relative residual `‖A X + X Aᵀ + Q‖_F / (2‖A‖_F‖X‖_F + ‖Q‖_F)` (for
    /// [`lyapunov_observability`] the same with A ↔ Aᵀ).
    pub residual: f64,
    /// Sign-function iterations used (of the first solve).
    pub iterations: usize,
    /// Iterative-refinement steps kept (at most [`LYAPUNOV_REFINEMENT_STEPS`]).
    pub refinement_steps: usize,
}

impl fmt::Display for LyapunovSolution {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "Lyapunov solution ({}×{}): relative residual {}, {} sign iterations + {} \
             refinement steps",
            self.x.nrows(),
            self.x.ncols(),
            sci(self.residual),
            self.iterations,
            self.refinement_steps
        )
    }
}

/// Sign iteration on H = [[A, Q], [0, −Aᵀ]] in block form: returns X with A X + X Aᵀ + Q = 0.
/// A must be Hurwitz (checked by the callers).
fn lyap_sign(a: &Mat<f64>, q: &Mat<f64>) -> Result<(Mat<f64>, usize), LinalgError> {
    let n = a.nrows();
    let mut ak = a.clone();
    let mut qk = q.clone();
    let mut scaling = true;
    let mut last = f64::INFINITY;
    let mut finishing = false;
    let stop = (10.0 * n as f64 * f64::EPSILON).sqrt();
    for it in 1..=MAX_SIGN_ITERATIONS {
        let (inv, logdet) = inverse_logdet(&ak).ok_or(LinalgError::Singular {
            what: "Lyapunov sign iterate",
            rcond: 0.0,
        })?;
        let c = if scaling {
            (-logdet / n as f64).exp()
        } else {
            1.0
        };
        let a_next = (&ak * Scale(c) + &inv * Scale(1.0 / c)) * Scale(0.5);
        let q_next = (&qk * Scale(c) + &inv * &qk * inv.transpose() * Scale(1.0 / c)) * Scale(0.5);
        let change = norm1(&(&a_next - &ak)) / norm1(&a_next);
        ak = a_next;
        qk = q_next;
        last = change;
        if finishing {
            let x = sym_f(&qk) * Scale(0.5);
            return Ok((x, it));
        }
        if change < 1e-2 {
            scaling = false;
        }
        if change <= stop {
            finishing = true;
        }
        if !change.is_finite() {
            break;
        }
    }
    Err(LinalgError::NoConvergence {
        method: "Lyapunov sign iteration",
        iterations: MAX_SIGN_ITERATIONS,
        last_change: last,
    })
}

fn sym_f(m: &Mat<f64>) -> Mat<f64> {
    (m + m.transpose()) * Scale(0.5)
}

fn hurwitz_margin(a: &DMatrix<f64>) -> f64 {
    a.nrows() as f64 * f64::EPSILON * a.norm()
}

/// Rejects a non-Hurwitz matrix (rightmost eigenvalue with Re λ ≥ −n·ε·‖A‖_F).
fn check_hurwitz(what: &'static str, a: &DMatrix<f64>) -> Result<Vec<(f64, f64)>, LinalgError> {
    let ev = eigenvalues(a)?;
    let (re, im) = rightmost(&ev);
    let margin = hurwitz_margin(a);
    if re >= -margin {
        return Err(LinalgError::NotHurwitz {
            what,
            re,
            im,
            margin,
        });
    }
    Ok(ev)
}

/// The continuous Lyapunov equation `A X + X Aᵀ + Q = 0` for **Hurwitz** A and symmetric Q
/// (then X is unique and symmetric; X ⪰ 0 when Q ⪰ 0, and X is the controllability-type
/// Gramian `∫ e^(At) Q e^(Aᵀt) dt`).
///
/// Method: matrix-sign-function iteration on `[[A, Q], [0, −Aᵀ]]` in its 2-block form
/// (A_{k+1} = (cA_k + A_k⁻¹/c)/2, Q_{k+1} = (cQ_k + A_k⁻¹Q_kA_k⁻ᵀ/c)/2 → 2X), determinant
/// scaling until the relative change drops below 1e-2, stopped one step after the change is
/// below √(10 n ε). Cost O(n³) per iteration, typically 6–12 iterations. Then up to
/// [`LYAPUNOV_REFINEMENT_STEPS`] steps of iterative refinement: the residual
/// `R = A X + X Aᵀ + Q` is formed, `A E + E Aᵀ + R = 0` solved by the same iteration and
/// X ← X + E kept while it lowers the residual. This matters near the imaginary axis: for
/// A = [[−1e-6, 1], [−1, −1e-6]] the sign iteration alone leaves a relative residual of
/// 2e-11, one refinement step brings it to the rounding level.
///
/// Errors: shapes / non-finite, [`LinalgError::NotSymmetric`] (Q, relative 1e-10),
/// [`LinalgError::NotHurwitz`] (with the rightmost eigenvalue; margin n·ε·‖A‖_F),
/// [`LinalgError::NoConvergence`].
pub fn lyapunov<R1, C1, S1, R2, C2, S2>(
    a: &Matrix<f64, R1, C1, S1>,
    q: &Matrix<f64, R2, C2, S2>,
) -> Result<LyapunovSolution, LinalgError>
where
    R1: Dim,
    C1: Dim,
    S1: RawStorage<f64, R1, C1>,
    R2: Dim,
    C2: Dim,
    S2: RawStorage<f64, R2, C2>,
{
    let (a, q) = (to_dmatrix(a), to_dmatrix(q));
    lyapunov_dm(&a, &q, "A")
}

/// The observability-form Lyapunov equation `Aᵀ X + X A + Q = 0` (Hurwitz A, symmetric Q),
/// e.g. `AᵀP + PA = −Q` of a quadratic Lyapunov function V = xᵀPx. Same method and errors as
/// [`lyapunov`] applied to Aᵀ.
pub fn lyapunov_observability<R1, C1, S1, R2, C2, S2>(
    a: &Matrix<f64, R1, C1, S1>,
    q: &Matrix<f64, R2, C2, S2>,
) -> Result<LyapunovSolution, LinalgError>
where
    R1: Dim,
    C1: Dim,
    S1: RawStorage<f64, R1, C1>,
    R2: Dim,
    C2: Dim,
    S2: RawStorage<f64, R2, C2>,
{
    let (a, q) = (to_dmatrix(a), to_dmatrix(q));
    check_square("A", &a)?;
    lyapunov_dm(&a.transpose(), &q, "A")
}

fn lyapunov_dm(
    a: &DMatrix<f64>,
    q: &DMatrix<f64>,
    what: &'static str,
) -> Result<LyapunovSolution, LinalgError> {
    let n = check_square(what, a)?;
    check_shape("Q", q, n, n)?;
    let q = check_symmetric("Q", q, SYMMETRY_TOL)?;
    check_hurwitz(what, a)?;
    let (x, residual, iterations, refinement_steps) = lyap_refined(a, &q)?;
    Ok(LyapunovSolution {
        x,
        residual,
        iterations,
        refinement_steps,
    })
}

/// Sign-function solve of `A X + X Aᵀ + Q = 0` plus iterative refinement (see [`lyapunov`]).
/// Returns (X, relative residual, sign iterations, refinement steps kept).
fn lyap_refined(
    a: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, f64, usize, usize), LinalgError> {
    let af = to_faer(a);
    let (x, iterations) = lyap_sign(&af, &to_faer(q))?;
    let mut x = from_faer(x.as_ref());
    let (mut r, mut res) = lyap_residual(a, &x, q);
    let mut steps = 0;
    for _ in 0..LYAPUNOV_REFINEMENT_STEPS {
        if res == 0.0 {
            break;
        }
        let Ok((e, _)) = lyap_sign(&af, &to_faer(&r)) else {
            break;
        };
        let x_new = &x + from_faer(e.as_ref());
        let x_new = (&x_new + x_new.transpose()) * 0.5;
        let (r_new, res_new) = lyap_residual(a, &x_new, q);
        if res_new >= res {
            break;
        }
        let stalled = res_new > 0.5 * res;
        x = x_new;
        r = r_new;
        res = res_new;
        steps += 1;
        if stalled {
            break;
        }
    }
    Ok((x, res, iterations, steps))
}

/// Residual matrix `A X + X Aᵀ + Q` (symmetrised) and the relative residual
/// `‖·‖_F / (2‖A‖_F‖X‖_F + ‖Q‖_F)`.
fn lyap_residual(a: &DMatrix<f64>, x: &DMatrix<f64>, q: &DMatrix<f64>) -> (DMatrix<f64>, f64) {
    let r = a * x + x * a.transpose() + q;
    let r = (&r + r.transpose()) * 0.5;
    let d = 2.0 * a.norm() * x.norm() + q.norm();
    let rel = if d == 0.0 { 0.0 } else { r.norm() / d };
    (r, rel)
}

/// Solution of a continuous algebraic Riccati equation.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct CareSolution {
    /// The stabilizing symmetric solution X.
    pub x: DMatrix<f64>,
    /// Relative residual, relative to the sum of the norms of the terms:
    /// `‖AᵀX + XA − XGX + Q‖_F / (‖Q‖_F + ‖AᵀX‖_F + ‖XA‖_F + ‖XGX‖_F)`, G = B R⁻¹ Bᵀ.
    /// Unlike a product bound (‖G‖‖X‖² in the denominator, which can exceed every term by
    /// orders of magnitude when X is large in a direction G hardly reaches) this tracks the
    /// error of X.
    pub residual: f64,
    /// The absolute residual `‖AᵀX + XA − XGX + Q‖_F` of the returned X.
    pub residual_norm: f64,
    /// Hamiltonian sign-function iterations used.
    pub iterations: usize,
    /// Newton–Kleinman refinement steps kept (at most [`CARE_REFINEMENT_STEPS`]).
    pub refinement_steps: usize,
    /// Eigenvalues of the closed loop `A − G X = A − B K`, sorted by (Re, Im); all Re < 0.
    pub closed_loop_eigenvalues: Vec<Complex<f64>>,
}

impl fmt::Display for CareSolution {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (re, im) =
            self.closed_loop_eigenvalues
                .iter()
                .fold((f64::NEG_INFINITY, 0.0), |acc, z| {
                    if z.re > acc.0 {
                        (z.re, z.im)
                    } else {
                        acc
                    }
                });
        write!(
            f,
            "CARE solution ({}×{}): relative residual {}, {} sign iterations + {} Newton steps, \
             rightmost closed-loop eigenvalue {}",
            self.x.nrows(),
            self.x.ncols(),
            sci(self.residual),
            self.iterations,
            self.refinement_steps,
            cplx(re, im)
        )
    }
}

/// An LQR design on top of [`care`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct LqrSolution {
    /// The gain K = R⁻¹ Bᵀ X (m×n) of `u = −K x`.
    pub k: DMatrix<f64>,
    /// The Riccati solution it is built from.
    pub care: CareSolution,
}

impl fmt::Display for LqrSolution {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "LQR gain K ={}  {}", self.k, self.care)
    }
}

/// Validated CARE data.
struct CareData {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    q: DMatrix<f64>,
    g: DMatrix<f64>,
    r_chol: faer::linalg::solvers::Llt<f64>,
}

fn care_data(
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<CareData, LinalgError> {
    let (n, m) = check_pair(&a, &b)?;
    if m == 0 {
        return Err(LinalgError::Empty {
            what: "B",
            rows: n,
            cols: 0,
        });
    }
    check_shape("Q", q, n, n)?;
    check_shape("R", r, m, m)?;
    let q = check_symmetric("Q", q, SYMMETRY_TOL)?;
    let r = check_symmetric("R", r, SYMMETRY_TOL)?;
    let rf = to_faer(&r);
    let r_chol = match rf.llt(faer::Side::Lower) {
        Ok(c) => c,
        Err(_) => {
            let ev = rf
                .self_adjoint_eigenvalues(faer::Side::Lower)
                .map_err(|_| LinalgError::Decomposition {
                    what: "symmetric eigenvalue",
                })?;
            return Err(LinalgError::NotPositiveDefinite {
                what: "R",
                min_eigenvalue: ev[0],
            });
        }
    };
    let rinv_bt = from_faer(r_chol.solve(to_faer(&b.transpose())).as_ref());
    let g = &b * rinv_bt;
    let g = (&g + g.transpose()) * 0.5;
    Ok(CareData { a, b, q, g, r_chol })
}

/// Residual matrix of the CARE (symmetrised) and its norm relative to the sum of the norms
/// of the terms (see [`CareSolution::residual`]).
fn care_residual(d: &CareData, x: &DMatrix<f64>) -> (DMatrix<f64>, f64) {
    let xa = x * &d.a;
    let xgx = x * &d.g * x;
    let r = xa.transpose() + &xa - &xgx + &d.q;
    let r = (&r + r.transpose()) * 0.5;
    let den = d.q.norm() + 2.0 * xa.norm() + xgx.norm();
    let rel = if den == 0.0 { 0.0 } else { r.norm() / den };
    (r, rel)
}

fn hamiltonian(d: &CareData) -> Mat<f64> {
    let n = d.a.nrows();
    Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => d.a[(i, j)],
        (true, false) => -d.g[(i, j - n)],
        (false, true) => -d.q[(i - n, j)],
        (false, false) => -d.a[(j - n, i - n)],
    })
}

/// Hamiltonian eigenvalue closest to the imaginary axis.
fn closest_to_axis(h: &Mat<f64>) -> Result<(f64, f64), LinalgError> {
    let ev = eigenvalues_faer(h)?;
    Ok(ev.into_iter().fold((f64::INFINITY, 0.0), |acc, z| {
        if z.0.abs() < acc.0.abs() {
            z
        } else {
            acc
        }
    }))
}

fn frob(m: &Mat<f64>) -> f64 {
    m.norm_l2()
}

fn care_impl(d: &CareData) -> Result<CareSolution, LinalgError> {
    let n = d.a.nrows();
    // Friendly failure first: an uncontrollable mode with Re λ ≥ 0 (not stabilizable).
    let ev_a = eigenvalues(&d.a)?;
    check_stabilizable(&d.a, &d.b, &ev_a)?;
    let h = hamiltonian(d);
    let hn = frob(&h);
    let axis_tight = 100.0 * (2 * n) as f64 * f64::EPSILON * hn;
    let axis_loose = f64::EPSILON.sqrt() * hn;
    let near = closest_to_axis(&h)?;
    if near.0.abs() <= axis_tight {
        return Err(LinalgError::HamiltonianImaginaryAxis {
            re: near.0,
            im: near.1,
            tol: axis_tight,
        });
    }
    let axis_error = |e: LinalgError| {
        if near.0.abs() <= axis_loose {
            LinalgError::HamiltonianImaginaryAxis {
                re: near.0,
                im: near.1,
                tol: axis_loose,
            }
        } else {
            e
        }
    };
    // Sign function of H.
    let nn = 2 * n;
    let mut z = h.clone();
    let mut scaling = true;
    let mut finishing = false;
    let mut last = f64::INFINITY;
    let stop = (10.0 * nn as f64 * f64::EPSILON).sqrt();
    let mut iterations = 0;
    let mut done = false;
    for it in 1..=MAX_SIGN_ITERATIONS {
        let Some((inv, logdet)) = inverse_logdet(&z) else {
            return Err(axis_error(LinalgError::Singular {
                what: "Hamiltonian sign iterate",
                rcond: 0.0,
            }));
        };
        let c = if scaling {
            (-logdet / nn as f64).exp()
        } else {
            1.0
        };
        let z_next = (&z * Scale(c) + &inv * Scale(1.0 / c)) * Scale(0.5);
        let change = norm1(&(&z_next - &z)) / norm1(&z_next);
        z = z_next;
        last = change;
        iterations = it;
        if finishing {
            done = true;
            break;
        }
        if !change.is_finite() {
            break;
        }
        if change < 1e-2 {
            scaling = false;
        }
        if change <= stop {
            finishing = true;
        }
    }
    if !done {
        return Err(axis_error(LinalgError::NoConvergence {
            method: "Hamiltonian sign iteration",
            iterations,
            last_change: last,
        }));
    }
    // Stable invariant subspace: (W + I)[I; X] = 0  ⇒  [W12; W22 + I] X = −[W11 + I; W21].
    let lhs = Mat::<f64>::from_fn(nn, n, |i, j| {
        z[(i, n + j)] + if i == n + j { 1.0 } else { 0.0 }
    });
    let rhs = Mat::<f64>::from_fn(nn, n, |i, j| -(z[(i, j)] + if i == j { 1.0 } else { 0.0 }));
    let sol = lhs.qr().solve_lstsq(&rhs);
    let mut x = from_faer(sol.as_ref());
    x = (&x + x.transpose()) * 0.5;
    if x.iter().any(|v| !v.is_finite()) {
        return Err(axis_error(LinalgError::Singular {
            what: "stable-subspace basis of the Hamiltonian",
            rcond: 0.0,
        }));
    }
    // Newton–Kleinman refinement, correction form: (A − GX)ᵀ E + E (A − GX) + Res(X) = 0.
    let (mut res_mat, mut res) = care_residual(d, &x);
    let mut refinement_steps = 0;
    for _ in 0..CARE_REFINEMENT_STEPS {
        if res == 0.0 {
            break;
        }
        let ak = &d.a - &d.g * &x;
        let ev = eigenvalues(&ak)?;
        let (re, im) = rightmost(&ev);
        if re >= 0.0 {
            return Err(axis_error(LinalgError::NotStabilizing { re, im }));
        }
        let Ok((e, _, _, _)) = lyap_refined(&ak.transpose(), &res_mat) else {
            break;
        };
        let x_new = &x + e;
        let x_new = (&x_new + x_new.transpose()) * 0.5;
        let (rm, r) = care_residual(d, &x_new);
        if r >= res {
            break;
        }
        let stalled = r > 0.5 * res;
        x = x_new;
        res_mat = rm;
        res = r;
        refinement_steps += 1;
        if stalled {
            break;
        }
    }
    let ev = eigenvalues(&(&d.a - &d.g * &x))?;
    let (re, im) = rightmost(&ev);
    if re >= 0.0 {
        return Err(axis_error(LinalgError::NotStabilizing { re, im }));
    }
    Ok(CareSolution {
        x,
        residual: res,
        residual_norm: res_mat.norm(),
        iterations,
        refinement_steps,
        closed_loop_eigenvalues: ev.into_iter().map(|(r, i)| Complex::new(r, i)).collect(),
    })
}

/// The continuous algebraic Riccati equation `Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q = 0`, its
/// **stabilizing** solution (A − B R⁻¹BᵀX Hurwitz). A n×n, B n×m (m ≥ 1), Q n×n symmetric,
/// R m×m symmetric positive definite. Q need not be ⪰ 0; with Q ⪰ 0, (A, B) stabilizable and
/// (Q, A) detectable the solution exists, is unique and X ⪰ 0.
///
/// Method: (1) PBH stabilizability check of the eigenvalues of A with Re λ ≥ 0;
/// (2) Hamiltonian `H = [[A, −G], [−Q, −Aᵀ]]`, G = B R⁻¹ Bᵀ, rejected when an eigenvalue has
/// |Re λ| ≤ 200 n ε ‖H‖_F; (3) sign function W = sign(H) by the scaled Newton iteration;
/// (4) X from the least-squares system `[W12; W22 + I] X = −[W11 + I; W21]` (QR), symmetrised;
/// (5) up to [`CARE_REFINEMENT_STEPS`] Newton–Kleinman steps in correction form
/// `(A − GX)ᵀ E + E (A − GX) + Res(X) = 0` (solved by the refined Lyapunov solver), each kept
/// only if it lowers the residual of [`CareSolution::residual`], stopping once a step no
/// longer halves it; (6) the closed loop is checked to be Hurwitz.
///
/// The refinement is what makes weakly actuated unstable modes accurate: for A = diag(2, −1),
/// B = [1e-5; 1], Q = I, R = 1 the sign function alone leaves a relative error of 2.6e-7 in
/// X (residual 3e-7), the Newton steps bring it to the 1e-13 level.
///
/// Errors, all with numbers: shapes / non-finite, [`LinalgError::NotSymmetric`],
/// [`LinalgError::NotPositiveDefinite`] (R), [`LinalgError::NotStabilizable`] (naming the
/// mode), [`LinalgError::HamiltonianImaginaryAxis`], [`LinalgError::NoConvergence`],
/// [`LinalgError::NotStabilizing`]. When the iteration fails and the Hamiltonian has an
/// eigenvalue within √ε‖H‖_F of the axis, the error is reported as
/// [`LinalgError::HamiltonianImaginaryAxis`] with that looser threshold.
pub fn care<R1, C1, S1, R2, C2, S2, R3, C3, S3, R4, C4, S4>(
    a: &Matrix<f64, R1, C1, S1>,
    b: &Matrix<f64, R2, C2, S2>,
    q: &Matrix<f64, R3, C3, S3>,
    r: &Matrix<f64, R4, C4, S4>,
) -> Result<CareSolution, LinalgError>
where
    R1: Dim,
    C1: Dim,
    S1: RawStorage<f64, R1, C1>,
    R2: Dim,
    C2: Dim,
    S2: RawStorage<f64, R2, C2>,
    R3: Dim,
    C3: Dim,
    S3: RawStorage<f64, R3, C3>,
    R4: Dim,
    C4: Dim,
    S4: RawStorage<f64, R4, C4>,
{
    let d = care_data(to_dmatrix(a), to_dmatrix(b), &to_dmatrix(q), &to_dmatrix(r))?;
    care_impl(&d)
}

/// Infinite-horizon LQR: minimises ∫ (xᵀQx + uᵀRu) dt for ẋ = Ax + Bu with `u = −Kx`,
/// `K = R⁻¹ Bᵀ X` and X the stabilizing solution of [`care`] (same requirements and errors).
pub fn lqr<R1, C1, S1, R2, C2, S2, R3, C3, S3, R4, C4, S4>(
    a: &Matrix<f64, R1, C1, S1>,
    b: &Matrix<f64, R2, C2, S2>,
    q: &Matrix<f64, R3, C3, S3>,
    r: &Matrix<f64, R4, C4, S4>,
) -> Result<LqrSolution, LinalgError>
where
    R1: Dim,
    C1: Dim,
    S1: RawStorage<f64, R1, C1>,
    R2: Dim,
    C2: Dim,
    S2: RawStorage<f64, R2, C2>,
    R3: Dim,
    C3: Dim,
    S3: RawStorage<f64, R3, C3>,
    R4: Dim,
    C4: Dim,
    S4: RawStorage<f64, R4, C4>,
{
    let d = care_data(to_dmatrix(a), to_dmatrix(b), &to_dmatrix(q), &to_dmatrix(r))?;
    let care = care_impl(&d)?;
    let btx = to_faer(&(d.b.transpose() * &care.x));
    let k = from_faer(d.r_chol.solve(&btx).as_ref());
    Ok(LqrSolution { k, care })
}
