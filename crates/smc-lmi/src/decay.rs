//! The decay-rate state-feedback LMI of TSMC-LMI.

use crate::builder::{LmiPoint, LmiProblem, Sense, VarId};
use crate::riccati::{care_sign, pbh_uncontrollable_mode};
use crate::{check_shape, sym_max_eig, sym_min_eig, LmiError};
use nalgebra::DMatrix;

/// The LMI `X ≻ 0`, `A X + X Aᵀ + B Y + Yᵀ Bᵀ + 2a X ≺ 0` for a pair `(A, B)` and a decay rate
/// `a ≥ 0`. A solution gives `F = Y X⁻¹`, `P = X⁻¹`, and `u = F x` yields
/// `(A + BF)ᵀ P + P (A + BF) ≺ −2a P`, i.e. `V = xᵀ P x` decays at least like `e^(−2a t)`.
///
/// The LMI is feasible exactly when the shifted pair `(A + aI, B)` is stabilisable.
#[derive(Clone, Debug, PartialEq)]
pub struct DecayRateLmi {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    decay: f64,
}

/// Which Riccati solver [`DecayRateLmi::solve_riccati_with`] uses for the stabilising
/// solution of the shifted pair.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RiccatiBackend {
    /// [`smc_linalg::care`]: Hamiltonian sign function (faer) with Newton–Kleinman refinement,
    /// PBH stabilisability check and closed-loop check. The default, used by
    /// [`DecayRateLmi::solve_riccati`].
    #[default]
    Linalg,
    /// This crate's [`care_sign`]: an independent nalgebra implementation of the
    /// determinant-scaled sign iteration without refinement, kept as a cross-check.
    MatrixSign,
}

/// Eigenvalue margins of a candidate `(X, Y)` for [`DecayRateLmi`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecayMargins {
    /// `λ_max(A X + X Aᵀ + B Y + Yᵀ Bᵀ + 2a X)`; must be negative.
    pub lmi_max_eig: f64,
    /// `λ_min(X)`; must be positive.
    pub x_min_eig: f64,
    /// `λ_max(X)`.
    pub x_max_eig: f64,
    /// Scale-free margin `μ = −λ_max(LMI) / λ_max(X)` (the LMI is homogeneous in `(X, Y)`).
    /// It is the extra decay certified by `P = X⁻¹`: from `LMI ⪯ −μ λ_max(X) I`, multiplying by
    /// `P` on both sides gives `(A+BF)ᵀP + P(A+BF) ⪯ −(2a + μ) P`, so `V̇ ≤ −(2a + μ) V`.
    pub normalized_margin: f64,
    /// `max Re λ(A + B F)`; at most `−a` for a feasible point.
    pub closed_loop_abscissa: f64,
}

impl DecayMargins {
    /// Strict feasibility: `λ_max(LMI) < 0` and `λ_min(X) > 0`.
    pub fn feasible(&self) -> bool {
        self.lmi_max_eig < 0.0 && self.x_min_eig > 0.0
    }
}

/// A solution of the decay-rate LMI with its independently checked margins.
#[derive(Clone, Debug, PartialEq)]
pub struct StateFeedbackDesign {
    /// `X ≻ 0`.
    pub x: DMatrix<f64>,
    /// `Y` (m×n).
    pub y: DMatrix<f64>,
    /// `P = X⁻¹`.
    pub p: DMatrix<f64>,
    /// `F = Y X⁻¹` (m×n); the linear law is `u = F x`.
    pub f: DMatrix<f64>,
    /// Margins from [`DecayRateLmi::verify`].
    pub margins: DecayMargins,
}

impl DecayRateLmi {
    /// Validates `A` (n×n), `B` (n×m, m ≥ 1) and `decay = a ≥ 0`.
    pub fn new(a: DMatrix<f64>, b: DMatrix<f64>, decay: f64) -> Result<Self, LmiError> {
        let n = a.nrows();
        check_shape("A", &a, n, n)?;
        if n == 0 || b.ncols() == 0 {
            return Err(LmiError::DimensionMismatch {
                what: "B (needs n ≥ 1 states and m ≥ 1 inputs)",
                expected_rows: n.max(1),
                expected_cols: 1,
                rows: b.nrows(),
                cols: b.ncols(),
            });
        }
        check_shape("B", &b, n, b.ncols())?;
        if !(decay.is_finite() && decay >= 0.0) {
            return Err(LmiError::InvalidParameter {
                name: "decay rate a",
                param: "a",
                value: decay,
                requirement: "finite and ≥ 0",
            });
        }
        Ok(Self { a, b, decay })
    }

    /// `A`.
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }
    /// `B`.
    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }
    /// The decay rate `a`.
    pub fn decay(&self) -> f64 {
        self.decay
    }

    /// The LMI as an [`LmiProblem`] (constraint 0: the decay LMI, constraint 1: `X ≻ 0`) with the
    /// ids of `X` and `Y`.
    pub fn problem(&self) -> (LmiProblem, VarId, VarId) {
        let n = self.a.nrows();
        let m = self.b.ncols();
        let mut p = LmiProblem::new();
        let x = p.symmetric(n);
        let y = p.full(m, n);
        let c = p
            .constraint(n, Sense::NegativeDefinite)
            .a_x_plus_x_at(&self.a, x)
            .b_y(&self.b, y, n)
            .yt_bt(y, &self.b)
            .scaled(2.0 * self.decay, x)
            .label("AX + XA' + BY + Y'B' + 2aX < 0");
        // Shapes were validated in `new`; the map is symmetric by construction.
        p.add(c).expect("decay LMI is well formed");
        p.positive_definite(x).expect("X > 0 is well formed");
        (p, x, y)
    }

    /// The LMI matrix `A X + X Aᵀ + B Y + Yᵀ Bᵀ + 2a X`.
    pub fn lmi_matrix(&self, x: &DMatrix<f64>, y: &DMatrix<f64>) -> DMatrix<f64> {
        let by = &self.b * y;
        &self.a * x + x * self.a.transpose() + &by + by.transpose() + x * (2.0 * self.decay)
    }

    /// Independent eigenvalue check of a candidate `(X, Y)`.
    pub fn verify(&self, x: &DMatrix<f64>, y: &DMatrix<f64>) -> Result<DecayMargins, LmiError> {
        let n = self.a.nrows();
        let m = self.b.ncols();
        check_shape("X", x, n, n)?;
        check_shape("Y", y, m, n)?;
        let l = self.lmi_matrix(x, y);
        let lmi_max_eig = sym_max_eig(&l);
        let x_min_eig = sym_min_eig(x);
        let x_max_eig = sym_max_eig(x);
        let closed_loop_abscissa = match x.clone().try_inverse() {
            Some(xi) => {
                let f = y * xi;
                crate::spectral_abscissa(&(&self.a + &self.b * f))
            }
            None => f64::NAN,
        };
        Ok(DecayMargins {
            lmi_max_eig,
            x_min_eig,
            x_max_eig,
            normalized_margin: -lmi_max_eig / x_max_eig,
            closed_loop_abscissa,
        })
    }

    /// Packs `(X, Y)` with `P`, `F` and the verified margins; errors if not strictly feasible.
    pub fn design_from(
        &self,
        x: DMatrix<f64>,
        y: DMatrix<f64>,
    ) -> Result<StateFeedbackDesign, LmiError> {
        let margins = self.verify(&x, &y)?;
        if !margins.feasible() {
            return Err(LmiError::PointNotFeasible {
                lmi_max_eig: margins.lmi_max_eig,
                x_min_eig: margins.x_min_eig,
            });
        }
        let p = x.clone().try_inverse().ok_or(LmiError::PointNotFeasible {
            lmi_max_eig: margins.lmi_max_eig,
            x_min_eig: margins.x_min_eig,
        })?;
        let p = (&p + p.transpose()) * 0.5;
        let f = &y * &p;
        Ok(StateFeedbackDesign {
            x,
            y,
            p,
            f,
            margins,
        })
    }

    /// The point as an [`LmiPoint`] of [`DecayRateLmi::problem`].
    pub fn point(&self, design: &StateFeedbackDesign) -> LmiPoint {
        LmiPoint {
            values: vec![design.x.clone(), design.y.clone()],
        }
    }

    /// Pure-Rust path: a feasible point from the stabilising Riccati solution of the shifted
    /// pair `(Ā, B) = (A + aI, B)` with weights `Q ≻ 0`, `R ≻ 0`.
    ///
    /// Derivation. Let `P` solve `Āᵀ P + P Ā − P B R⁻¹ Bᵀ P + Q = 0` with `Ā − B R⁻¹ Bᵀ P`
    /// Hurwitz (so `P ≻ 0` when `Q ≻ 0`). Multiply the equation left and right by `X = P⁻¹`:
    /// `X Āᵀ + Ā X − B R⁻¹ Bᵀ + X Q X = 0`. With `Y = −R⁻¹ Bᵀ` (i.e. `F = Y X⁻¹ = −R⁻¹ Bᵀ P`,
    /// the LQR gain of the shifted pair):
    ///
    /// `A X + X Aᵀ + B Y + Yᵀ Bᵀ + 2a X = Ā X + X Āᵀ − 2 B R⁻¹ Bᵀ = −X Q X − B R⁻¹ Bᵀ ≺ 0`.
    ///
    /// Infeasibility is certified before solving by the PBH test of `(Ā, B)` on `Re λ ≥ 0`
    /// ([`LmiError::NotStabilizable`]), which is the exact feasibility condition.
    ///
    /// The Riccati equation is solved by [`smc_linalg::care`] ([`RiccatiBackend::Linalg`]);
    /// [`DecayRateLmi::solve_riccati_with`] picks the solver.
    pub fn solve_riccati(
        &self,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
    ) -> Result<StateFeedbackDesign, LmiError> {
        self.solve_riccati_with(q, r, RiccatiBackend::Linalg)
    }

    /// [`DecayRateLmi::solve_riccati`] with an explicit Riccati solver. Whatever the backend,
    /// the returned point is verified by the same eigenvalue check ([`DecayRateLmi::verify`]).
    pub fn solve_riccati_with(
        &self,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        backend: RiccatiBackend,
    ) -> Result<StateFeedbackDesign, LmiError> {
        let n = self.a.nrows();
        let m = self.b.ncols();
        check_shape("Q", q, n, n)?;
        check_shape("R", r, m, m)?;
        if q.clone().cholesky().is_none() {
            return Err(LmiError::InvalidParameter {
                name: "Q (smallest eigenvalue)",
                param: "q",
                value: sym_min_eig(q),
                requirement: "Q must be symmetric positive definite",
            });
        }
        let abar = &self.a + DMatrix::<f64>::identity(n, n) * self.decay;
        if let Some(mode) = pbh_uncontrollable_mode(&abar, &self.b, 0.0, 1e-9) {
            return Err(LmiError::NotStabilizable {
                re: mode.lambda.re,
                im: mode.lambda.im,
                sigma_min: mode.sigma_min,
            });
        }
        let (p, residual, abscissa) = match backend {
            RiccatiBackend::Linalg => {
                let sol = smc_linalg::care(&abar, &self.b, q, r)?;
                let abscissa = sol
                    .closed_loop_eigenvalues
                    .iter()
                    .map(|z| z.re)
                    .fold(f64::NEG_INFINITY, f64::max);
                (sol.x, sol.residual, abscissa)
            }
            RiccatiBackend::MatrixSign => {
                let sol = care_sign(&abar, &self.b, q, r)?;
                (sol.p, sol.relative_residual, sol.closed_loop_abscissa)
            }
        };
        let x = p.try_inverse().ok_or(LmiError::RiccatiFailed {
            reason: "Riccati solution P is singular",
            residual,
            abscissa,
        })?;
        let x = (&x + x.transpose()) * 0.5;
        let r_inv = r.clone().try_inverse().ok_or(LmiError::InvalidParameter {
            name: "R (smallest eigenvalue)",
            param: "r",
            value: sym_min_eig(r),
            requirement: "R must be invertible",
        })?;
        let y = -(r_inv * self.b.transpose());
        self.design_from(x, y)
    }

    /// [`DecayRateLmi::solve_riccati`] with `Q = I`, `R = I`.
    pub fn solve_riccati_identity(&self) -> Result<StateFeedbackDesign, LmiError> {
        let n = self.a.nrows();
        let m = self.b.ncols();
        self.solve_riccati(&DMatrix::identity(n, n), &DMatrix::identity(m, m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;
    use proptest::prelude::*;

    fn duffing() -> (DMatrix<f64>, DMatrix<f64>) {
        (dmatrix![0.0, 1.0; 1.0, -0.073], dmatrix![0.0; 1.0])
    }

    fn lorenz() -> (DMatrix<f64>, DMatrix<f64>) {
        (
            dmatrix![-8.0, 8.0, 0.0; 60.0, -1.0, 0.0; 0.0, 0.0, -10.0 / 3.0],
            dmatrix![0.0, 0.0; 1.0, 0.0; 0.0, 1.0],
        )
    }

    #[test]
    fn riccati_point_matches_closed_form_lmi_value() {
        // The LMI value must equal −X Q X − B R⁻¹ Bᵀ exactly (derivation in solve_riccati).
        for (a, b) in [duffing(), lorenz()] {
            for decay in [0.0, 1.0, 4.0] {
                let lmi = DecayRateLmi::new(a.clone(), b.clone(), decay).unwrap();
                let n = a.nrows();
                let q = DMatrix::identity(n, n) * 2.0;
                let r = DMatrix::identity(b.ncols(), b.ncols()) * 0.5;
                let d = lmi.solve_riccati(&q, &r).unwrap();
                let expect = -(&d.x * &q * &d.x) - &b * b.transpose() * 2.0;
                let got = lmi.lmi_matrix(&d.x, &d.y);
                assert!(
                    (&got - &expect).norm() < 1e-9 * (1.0 + expect.norm()),
                    "decay {decay}: {got} vs {expect}"
                );
                assert!(d.margins.feasible());
                assert!(d.margins.closed_loop_abscissa < -decay);
                // The builder's independent check agrees.
                let (prob, _, _) = lmi.problem();
                let chk = prob.check(&lmi.point(&d)).unwrap();
                assert!(chk.worst() < 0.0);
                assert!((chk.constraints[0].worst_eigenvalue - d.margins.lmi_max_eig).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn uncontrollable_unstable_mode_is_infeasible() {
        let a = dmatrix![1.0, 0.0; 0.0, -2.0];
        let b = dmatrix![0.0; 1.0];
        let e = DecayRateLmi::new(a.clone(), b.clone(), 0.0)
            .unwrap()
            .solve_riccati_identity()
            .unwrap_err();
        assert!(e.is_infeasible(), "{e}");
        // A stable uncontrollable mode becomes an obstacle once the decay a exceeds its rate 2.
        let a2 = dmatrix![-2.0, 0.0; 0.0, 1.0];
        let ok = DecayRateLmi::new(a2.clone(), b.clone(), 1.5).unwrap();
        assert!(ok.solve_riccati_identity().is_ok());
        let bad = DecayRateLmi::new(a2, b, 2.5).unwrap();
        assert!(bad.solve_riccati_identity().unwrap_err().is_infeasible());
    }

    #[test]
    fn bad_arguments_are_errors() {
        let (a, b) = duffing();
        assert!(DecayRateLmi::new(a.clone(), b.clone(), -1.0).is_err());
        assert!(DecayRateLmi::new(a.clone(), b.clone(), f64::NAN).is_err());
        assert!(DecayRateLmi::new(a.clone(), dmatrix![1.0, 2.0, 3.0], 0.0).is_err());
        let lmi = DecayRateLmi::new(a, b, 1.0).unwrap();
        assert!(lmi
            .solve_riccati(&dmatrix![1.0, 0.0; 0.0, -1.0], &dmatrix![1.0])
            .is_err());
    }

    fn random_pair(n: usize, m: usize, vals: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
        let a = DMatrix::from_iterator(n, n, vals.iter().cloned().take(n * n));
        let b = DMatrix::from_iterator(n, m, vals.iter().cloned().skip(n * n).take(n * m));
        (a, b)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn random_stabilizable_pairs_get_feasible_points(
            n in 1usize..5, m in 1usize..3,
            vals in proptest::collection::vec(-3.0f64..3.0, 40),
            decay in 0.0f64..2.0,
        ) {
            let m = m.min(n);
            let (a, b) = random_pair(n, m, &vals);
            let abar = &a + DMatrix::<f64>::identity(n, n) * decay;
            // Keep clearly stabilisable pairs (random pairs almost surely are).
            prop_assume!(pbh_uncontrollable_mode(&abar, &b, -0.5, 1e-3).is_none());
            let lmi = DecayRateLmi::new(a.clone(), b.clone(), decay).unwrap();
            let d = match lmi.solve_riccati_identity() {
                Ok(d) => d,
                // Known limit of every Riccati point (not of the solver; see
                // tests/riccati_paths.rs): with Q = R = I the LMI margin is
                // λmax(−XX − BBᵀ) ≈ −1/λmax(P)², below the rounding of forming the LMI when
                // P = X⁻¹ is very ill conditioned. The verified rejection is the right answer
                // there, and only there.
                Err(LmiError::PointNotFeasible { .. }) => {
                    let p = smc_linalg::care(
                        &abar,
                        &b,
                        &DMatrix::identity(n, n),
                        &DMatrix::identity(m, m),
                    )
                    .unwrap()
                    .x;
                    let ev = p.symmetric_eigenvalues();
                    let margin = 1.0 / (ev.amax() * ev.amax());
                    let level = f64::EPSILON
                        * (2.0 * abar.norm() / ev.min() + 2.0 * (&b * b.transpose()).norm());
                    prop_assert!(
                        margin < 1e4 * level,
                        "rejected although the predicted margin {margin:e} ≫ rounding {level:e}"
                    );
                    return Ok(());
                }
                Err(e) => panic!("{e}"),
            };
            prop_assert!(d.margins.lmi_max_eig < 0.0);
            prop_assert!(d.margins.x_min_eig > 0.0);
            prop_assert!(d.margins.closed_loop_abscissa < -decay);
        }
    }
}
