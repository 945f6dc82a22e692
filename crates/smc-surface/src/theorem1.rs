//! Theorem 1 of the paper, executable: the conditions (12)–(13) on (Υ, Λ, Γ), the finite-time
//! bound (24), and a designer that meets the conditions by construction.
//!
//! On the manifold `s = 0` (eq. 11) the unactuated state obeys the reduced dynamics (eq. 14)
//!
//! `ż1 = E z1 − A12Λ ‖z1‖^(α−1) z1 − A12Γ ‖z1(0)‖ z1`, `E = A11 − A12Υ`,
//!
//! and `V = z1ᵀz1` (eq. 15) satisfies (20): `V̇ ≤ −χ‖z1‖² − 2η‖z1‖^(α+1) − 2θ‖z1‖²‖z1(0)‖`.
//!
//! **On symmetry.** The paper demands that E, A12Λ and A12Γ be symmetric. The proof only uses
//! the quadratic forms `z1ᵀXz1 = z1ᵀ sym(X) z1` with `sym(X) = (X + Xᵀ)/2`, so (20) holds for
//! any matrices with η = λmin(sym(A12Λ)), θ = λmin(sym(A12Γ)). [`analyze`] therefore reports
//! the asymmetry of each matrix as the paper's condition, but computes η and θ from the
//! symmetric parts (identical to the eigenvalues when the matrix is symmetric); the finite-time
//! bound needs only η > 0 and χ + 2θ‖z1(0)‖ > 0.
//!
//! This module needs the `std` feature (it uses `DMatrix` and nalgebra's dense
//! decompositions); the surfaces themselves do not.

use core::fmt;

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DefaultAllocator, Dim, SymmetricEigen};
use smc_core::Real;

use crate::util::{check_matrix, check_scalar, check_slice};
use crate::{InitialState, NonlinearSurface, SurfaceError};

/// Serializes a matrix as a list of rows (serde, without needing nalgebra's own serde support).
#[cfg(feature = "serde")]
fn ser_matrix<T: Real + serde::Serialize, S: serde::Serializer>(
    m: &DMatrix<T>,
    s: S,
) -> Result<S::Ok, S::Error> {
    struct Row<'a, T: Real>(&'a DMatrix<T>, usize);
    impl<T: Real + serde::Serialize> serde::Serialize for Row<'_, T> {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            s.collect_seq(self.0.row(self.1).iter())
        }
    }
    s.collect_seq((0..m.nrows()).map(|i| Row(m, i)))
}

/// Serializes a vector as a list (serde without its `alloc` feature).
#[cfg(feature = "serde")]
fn ser_slice<T: serde::Serialize, S: serde::Serializer>(v: &[T], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(v.iter())
}

/// Asymmetry of one of the matrices Theorem 1 wants symmetric.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Clone, Debug, PartialEq)]
pub struct SymmetryCheck<T> {
    /// `"E = A11 - A12*Upsilon"`, `"A12*Lambda"` or `"A12*Gamma"`.
    pub name: &'static str,
    /// `‖X − Xᵀ‖_F / ‖X‖_F` (0 for X = 0).
    pub asymmetry: T,
    /// `asymmetry ≤ tol`.
    pub symmetric: bool,
}

/// One numbered condition of Theorem 1 with its value and verdict.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Clone, Debug, PartialEq)]
pub struct Condition {
    /// The paper's equation number, e.g. `"(12)"`.
    pub equation: &'static str,
    /// The condition in words, e.g. `"chi = -lambda_max(E + E^T) > 0"`.
    pub statement: &'static str,
    /// The value tested (χ, η, θ or α).
    pub value: f64,
    /// Whether it holds.
    pub pass: bool,
}

/// The outcome of [`analyze`]: the matrices, their eigenvalue margins and each condition.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Clone, Debug)]
pub struct Theorem1Report<T: Real> {
    /// n − m (size of z1).
    pub n_minus_m: usize,
    /// m (size of z2 and s).
    pub m: usize,
    /// α of eq. (9).
    pub alpha: T,
    /// The symmetry tolerance used.
    pub tol: T,
    /// `E = A11 − A12Υ` ((n−m)×(n−m)).
    #[cfg_attr(feature = "serde", serde(serialize_with = "ser_matrix"))]
    pub e: DMatrix<T>,
    /// `A12Λ`.
    #[cfg_attr(feature = "serde", serde(serialize_with = "ser_matrix"))]
    pub a12_lambda: DMatrix<T>,
    /// `A12Γ`.
    #[cfg_attr(feature = "serde", serde(serialize_with = "ser_matrix"))]
    pub a12_gamma: DMatrix<T>,
    /// Symmetry of E, A12Λ, A12Γ (in this order).
    pub symmetry: [SymmetryCheck<T>; 3],
    /// χ = −λmax(E + Eᵀ), eq. (12).
    pub chi: T,
    /// η = λmin(sym(A12Λ)), eq. (13).
    pub eta: T,
    /// θ = λmin(sym(A12Γ)), eq. (13).
    pub theta: T,
    /// `0 < α < 1` (eq. 9), χ > 0 (eq. 12), η > 0 and θ > 0 (eq. 13), in this order.
    pub conditions: [Condition; 4],
}

impl<T: Real> Theorem1Report<T> {
    /// All of Theorem 1 as stated in the paper: every condition and every symmetry.
    pub fn satisfied(&self) -> bool {
        self.eigen_conditions_hold() && self.symmetry.iter().all(|s| s.symmetric)
    }

    /// The conditions the proof actually uses: α ∈ (0,1), χ > 0, η > 0, θ > 0 (symmetric
    /// parts; see the module docs).
    pub fn eigen_conditions_hold(&self) -> bool {
        self.conditions.iter().all(|c| c.pass)
    }

    /// The right-hand side of (20) at `‖z1‖ = r`: `−χr² − 2ηr^(α+1) − 2θr²‖z1(0)‖`.
    pub fn lyapunov_rate_bound(&self, r: T, z1_0_norm: T) -> T {
        let two = T::lit(2.0);
        -self.chi * r * r
            - two * self.eta * r.powf(self.alpha + T::one())
            - two * self.theta * r * r * z1_0_norm
    }

    /// The finite-time bound t_f of eq. (24):
    /// `t_f = t0 + ln(((χ+2θ‖z1(0)‖)V^(1−γ)(t0) + 2η)/(2η)) / ((1−γ)(χ+2θ‖z1(0)‖))`,
    /// `γ = (α+1)/2`, `V(t0) = z1(t0)ᵀz1(t0)`. It bounds the time at which z1 (and by eq. 11
    /// z2) reaches 0 once the state is on `s = 0` from `t0` on.
    ///
    /// # Errors
    /// [`SurfaceError::AlphaOutOfRange`], [`SurfaceError::BoundUndefined`] unless η > 0 and
    /// χ + 2θ‖z1(0)‖ > 0, [`SurfaceError::Length`] / [`SurfaceError::NonFinite`] for a bad
    /// `z1_t0`, [`SurfaceError::Negative`] for a negative norm.
    pub fn finite_time_bound(&self, t0: T, z1_t0: &[T], z1_0_norm: T) -> Result<T, SurfaceError> {
        crate::util::check_alpha(self.alpha)?;
        check_scalar("t0", t0)?;
        if z1_t0.len() != self.n_minus_m {
            return Err(SurfaceError::Length {
                param: "z1(t0)",
                got: z1_t0.len(),
                expected: self.n_minus_m,
            });
        }
        check_slice("z1(t0)", z1_t0)?;
        check_scalar("z1_initial_norm", z1_0_norm)?;
        if z1_0_norm < T::zero() {
            return Err(SurfaceError::Negative {
                param: "z1_initial_norm",
                value: z1_0_norm.to_f64(),
            });
        }
        let two = T::lit(2.0);
        let c = self.chi + two * self.theta * z1_0_norm;
        if !(self.eta > T::zero() && c > T::zero()) {
            return Err(SurfaceError::BoundUndefined {
                eta: self.eta.to_f64(),
                rate: c.to_f64(),
            });
        }
        let r = smc_core::norm(z1_t0);
        let one_m_gamma = (T::one() - self.alpha) / two;
        // V^(1−γ) = r^(2(1−γ)) = r^(1−α)
        let w0 = if r == T::zero() {
            T::zero()
        } else {
            r.powf(T::one() - self.alpha)
        };
        Ok(t0 + (c * w0 / (two * self.eta)).ln_1p() / (one_m_gamma * c))
    }
}

impl<T: Real> fmt::Display for Theorem1Report<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "Theorem 1 (n - m = {}, m = {}, alpha = {}):",
            self.n_minus_m,
            self.m,
            self.alpha.to_f64()
        )?;
        for s in &self.symmetry {
            writeln!(
                f,
                "  {:<22} asymmetry |X - X^T|/|X| = {:.3e} (tol {:.1e}): {}",
                s.name,
                s.asymmetry.to_f64(),
                self.tol.to_f64(),
                if s.symmetric {
                    "symmetric"
                } else {
                    "NOT symmetric (eigenvalues of the symmetric part used)"
                }
            )?;
        }
        for c in &self.conditions {
            writeln!(
                f,
                "  eq. {:<5} {:<38} = {:>12.6}  {}",
                c.equation,
                c.statement,
                c.value,
                if c.pass { "pass" } else { "FAIL" }
            )?;
        }
        write!(
            f,
            "  verdict: {}",
            if self.satisfied() {
                "all conditions of Theorem 1 hold"
            } else if self.eigen_conditions_hold() {
                "eigenvalue conditions hold (bound (20) valid), but a matrix is not symmetric"
            } else {
                "Theorem 1 is NOT satisfied"
            }
        )
    }
}

fn asymmetry<T: Real>(x: &DMatrix<T>) -> T {
    let nx = x.norm();
    if nx == T::zero() {
        T::zero()
    } else {
        (x - x.transpose()).norm() / nx
    }
}

fn sym_eigs<T: Real>(x: &DMatrix<T>) -> Result<(T, T), SurfaceError> {
    let s = (x + x.transpose()) * T::lit(0.5);
    let eig = SymmetricEigen::try_new(s, T::default_epsilon(), 10_000).ok_or(
        SurfaceError::Numerical {
            routine: "SymmetricEigen",
            reason: "did not converge",
        },
    )?;
    Ok((eig.eigenvalues.min(), eig.eigenvalues.max()))
}

fn check_dims<T: Real>(a11: &DMatrix<T>, a12: &DMatrix<T>) -> Result<(usize, usize), SurfaceError> {
    let k = a11.nrows();
    if k == 0 {
        return Err(SurfaceError::NoUnactuatedState {
            n: a12.ncols(),
            m: a12.ncols(),
        });
    }
    check_matrix("a11", a11, k, k)?;
    let m = a12.ncols();
    check_matrix("a12", a12, k, m)?;
    Ok((k, m))
}

/// Checks Theorem 1 for the regular-form blocks `A11` ((n−m)×(n−m)), `A12` ((n−m)×m) and the
/// surface gains `Υ, Λ, Γ` (m×(n−m)) with exponent α; `tol` is the relative asymmetry accepted
/// as symmetric (e.g. `1e-9`).
///
/// # Errors
/// Wrong shapes or non-finite entries ([`SurfaceError::Shape`], [`SurfaceError::NonFinite`]),
/// a negative or non-finite `tol`, or a non-converging eigen-decomposition.
pub fn analyze<T: Real>(
    a11: &DMatrix<T>,
    a12: &DMatrix<T>,
    upsilon: &DMatrix<T>,
    lambda: &DMatrix<T>,
    gamma: &DMatrix<T>,
    alpha: T,
    tol: T,
) -> Result<Theorem1Report<T>, SurfaceError> {
    let (k, m) = check_dims(a11, a12)?;
    check_matrix("upsilon", upsilon, m, k)?;
    check_matrix("lambda", lambda, m, k)?;
    check_matrix("gamma", gamma, m, k)?;
    check_scalar("alpha", alpha)?;
    if !(tol.is_finite() && tol >= T::zero()) {
        return Err(SurfaceError::Negative {
            param: "tol",
            value: tol.to_f64(),
        });
    }
    let e = a11 - a12 * upsilon;
    let pl = a12 * lambda;
    let pg = a12 * gamma;
    let chk = |name, x: &DMatrix<T>| {
        let a = asymmetry(x);
        SymmetryCheck {
            name,
            asymmetry: a,
            symmetric: a <= tol,
        }
    };
    let symmetry = [
        chk("E = A11 - A12*Upsilon", &e),
        chk("A12*Lambda", &pl),
        chk("A12*Gamma", &pg),
    ];
    // E + Eᵀ = 2 sym(E): λmax(E + Eᵀ) = 2 λmax(sym E).
    let chi = -T::lit(2.0) * sym_eigs(&e)?.1;
    let eta = sym_eigs(&pl)?.0;
    let theta = sym_eigs(&pg)?.0;
    let conditions = [
        Condition {
            equation: "(9)",
            statement: "0 < alpha < 1",
            value: alpha.to_f64(),
            pass: alpha > T::zero() && alpha < T::one(),
        },
        Condition {
            equation: "(12)",
            statement: "chi = -lambda_max(E + E^T) > 0",
            value: chi.to_f64(),
            pass: chi > T::zero(),
        },
        Condition {
            equation: "(13)",
            statement: "eta = lambda_min(A12*Lambda) > 0",
            value: eta.to_f64(),
            pass: eta > T::zero(),
        },
        Condition {
            equation: "(13)",
            statement: "theta = lambda_min(A12*Gamma) > 0",
            value: theta.to_f64(),
            pass: theta > T::zero(),
        },
    ];
    Ok(Theorem1Report {
        n_minus_m: k,
        m,
        alpha,
        tol,
        e,
        a12_lambda: pl,
        a12_gamma: pg,
        symmetry,
        chi,
        eta,
        theta,
        conditions,
    })
}

/// Targets for [`design`]: the margins χ (eq. 12), η, θ (eq. 13) and the exponent α (eq. 9).
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DesignTargets<T> {
    /// χ > 0: `λmax(E + Eᵀ) = −χ`.
    pub chi: T,
    /// η > 0: `λmin(A12Λ) = η`.
    pub eta: T,
    /// θ > 0: `λmin(A12Γ) = θ`.
    pub theta: T,
    /// 0 < α < 1.
    pub alpha: T,
}

/// Gains produced by [`design`].
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Clone, Debug)]
pub struct Theorem1Design<T: Real> {
    /// Υ = A12⁺(A11 + (χ/2) I), m×(n−m).
    #[cfg_attr(feature = "serde", serde(serialize_with = "ser_matrix"))]
    pub upsilon: DMatrix<T>,
    /// Λ = η A12⁺.
    #[cfg_attr(feature = "serde", serde(serialize_with = "ser_matrix"))]
    pub lambda: DMatrix<T>,
    /// Γ = θ A12⁺.
    #[cfg_attr(feature = "serde", serde(serialize_with = "ser_matrix"))]
    pub gamma: DMatrix<T>,
    /// α.
    pub alpha: T,
    /// The Moore–Penrose pseudo-inverse A12⁺ = A12ᵀ(A12A12ᵀ)⁻¹ (m×(n−m)).
    #[cfg_attr(feature = "serde", serde(serialize_with = "ser_matrix"))]
    pub a12_pinv: DMatrix<T>,
    /// The singular values of A12 (descending).
    #[cfg_attr(feature = "serde", serde(serialize_with = "ser_slice"))]
    pub a12_singular_values: Vec<T>,
}

impl<T: Real> Theorem1Design<T> {
    /// The surface of eq. (9) with these gains.
    ///
    /// # Errors
    /// As [`NonlinearSurface::new`] (e.g. fixed `N`, `M` that do not match).
    pub fn surface<N: Dim, M: Dim>(
        &self,
        initial: InitialState<'_, T>,
    ) -> Result<NonlinearSurface<T, N, M>, SurfaceError>
    where
        DefaultAllocator: Allocator<M, N>,
    {
        NonlinearSurface::new(
            &self.upsilon,
            &self.lambda,
            &self.gamma,
            self.alpha,
            initial,
        )
    }

    /// [`analyze`] of these gains.
    ///
    /// # Errors
    /// As [`analyze`].
    pub fn analyze(
        &self,
        a11: &DMatrix<T>,
        a12: &DMatrix<T>,
        tol: T,
    ) -> Result<Theorem1Report<T>, SurfaceError> {
        analyze(
            a11,
            a12,
            &self.upsilon,
            &self.lambda,
            &self.gamma,
            self.alpha,
            tol,
        )
    }
}

/// Designs `(Υ, Λ, Γ)` meeting Theorem 1 with the given margins, whenever `A12`
/// ((n−m)×m) has full row rank n − m (which needs n − m ≤ m):
///
/// `Υ = A12⁺(A11 − E_target)`, `E_target = −(χ/2) I`, `Λ = η A12⁺`, `Γ = θ A12⁺`.
///
/// Because `A12 A12⁺ = I`, this gives `E = −(χ/2) I` (symmetric, `λmax(E + Eᵀ) = −χ`),
/// `A12Λ = ηI`, `A12Γ = θI` exactly, so the reduced dynamics (14) become radial and (20), (24)
/// hold with equality. **Null-space freedom:** adding any `N` with `A12 N = 0` to Υ, Λ or Γ
/// changes nothing in E, A12Λ, A12Γ, hence nothing in the reduced z1-dynamics (14); it only
/// changes which z2 the manifold assigns to each z1 (eq. 11). The paper's Lorenz gains differ
/// from this design by exactly such terms (see the crate notes).
///
/// # Errors
/// [`SurfaceError::NotPositive`] for χ, η, θ ≤ 0, [`SurfaceError::AlphaOutOfRange`],
/// shape/finiteness errors, and [`SurfaceError::RankDeficient`] (with the rank found and the
/// singular-value threshold) when A12 lacks full row rank.
pub fn design<T: Real>(
    a11: &DMatrix<T>,
    a12: &DMatrix<T>,
    targets: DesignTargets<T>,
) -> Result<Theorem1Design<T>, SurfaceError> {
    let (k, m) = check_dims(a11, a12)?;
    for (param, v) in [
        ("chi", targets.chi),
        ("eta", targets.eta),
        ("theta", targets.theta),
    ] {
        if !(v.is_finite() && v > T::zero()) {
            return Err(SurfaceError::NotPositive {
                param,
                value: v.to_f64(),
            });
        }
    }
    crate::util::check_alpha(targets.alpha)?;
    let svd = a12
        .clone()
        .try_svd(true, true, T::default_epsilon(), 10_000)
        .ok_or(SurfaceError::Numerical {
            routine: "SVD",
            reason: "did not converge",
        })?;
    let sv: Vec<T> = svd.singular_values.iter().copied().collect();
    let smax = sv.iter().copied().fold(T::zero(), |a, b| a.max(b));
    let thr = T::lit(k.max(m) as f64) * T::default_epsilon() * smax;
    let rank = sv.iter().filter(|&&s| s > thr).count();
    if rank < k {
        return Err(SurfaceError::RankDeficient {
            rows: k,
            cols: m,
            rank,
            tol: thr.to_f64(),
        });
    }
    let pinv = svd
        .pseudo_inverse(thr)
        .map_err(|reason| SurfaceError::Numerical {
            routine: "SVD::pseudo_inverse",
            reason,
        })?;
    let e_target = DMatrix::<T>::identity(k, k) * (-targets.chi / T::lit(2.0));
    let upsilon = &pinv * (a11 - e_target);
    Ok(Theorem1Design {
        upsilon,
        lambda: &pinv * targets.eta,
        gamma: &pinv * targets.theta,
        alpha: targets.alpha,
        a12_pinv: pinv,
        a12_singular_values: sv,
    })
}
