//! The SDP path (Cargo feature `sdp`): an [`LmiProblem`] handed to Clarabel.
//!
//! Each constraint `F(x) = C + Σ_k x_k F_k` with sense `≺ 0` and margin ε becomes
//! `S = −C − εI − Σ_k x_k F_k ⪰ 0`, with sense `≻ 0` it becomes `S = C − εI + Σ_k x_k F_k ⪰ 0`,
//! in Clarabel's form `A x + s = b`, `s ∈ PSDTriangle`, where `s` is the scaled upper-triangle
//! vectorisation (column by column, off-diagonal entries times √2). The objective is zero: a
//! pure feasibility problem, so Clarabel answers `Solved` or `PrimalInfeasible`.

use crate::builder::{tri_index, LmiCheck, LmiPoint, LmiProblem, Sense, VarId};
use crate::decay::{DecayRateLmi, StateFeedbackDesign};
use crate::LmiError;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::DMatrix;

/// Options of the SDP path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SdpOptions {
    /// Eigenvalue margin ε demanded of every constraint (`≺ 0` becomes `⪯ −εI`).
    pub margin: f64,
    /// For [`DecayRateLmi::solve_sdp`]: the normalisation `X ⪯ x_cap I` (the decay LMI is
    /// homogeneous, so this only fixes the scale).
    pub x_cap: f64,
    /// Interior-point iteration limit.
    pub max_iter: u32,
    /// Print the solver's log.
    pub verbose: bool,
}

impl Default for SdpOptions {
    fn default() -> Self {
        Self {
            margin: 1e-6,
            x_cap: 1e3,
            max_iter: 200,
            verbose: false,
        }
    }
}

/// A solved SDP: the point, the solver status and the independent eigenvalue check.
#[derive(Clone, Debug, PartialEq)]
pub struct SdpOutcome {
    /// The point found.
    pub point: LmiPoint,
    /// Clarabel's status (`Solved` or `AlmostSolved`).
    pub status: String,
    /// [`LmiProblem::check`] at the point.
    pub check: LmiCheck,
    /// Interior-point iterations.
    pub iterations: u32,
}

fn svec_push(
    m: &DMatrix<f64>,
    row0: usize,
    col: usize,
    sign: f64,
    rows: &mut Vec<usize>,
    cols: &mut Vec<usize>,
    vals: &mut Vec<f64>,
) {
    let n = m.nrows();
    let sqrt2 = std::f64::consts::SQRT_2;
    for k in 0..n * (n + 1) / 2 {
        let (i, j) = tri_index(k);
        let v = if i == j { m[(i, j)] } else { sqrt2 * m[(i, j)] };
        if v != 0.0 {
            rows.push(row0 + k);
            cols.push(col);
            vals.push(sign * v);
        }
    }
}

fn svec(m: &DMatrix<f64>, out: &mut Vec<f64>) {
    let n = m.nrows();
    let sqrt2 = std::f64::consts::SQRT_2;
    for k in 0..n * (n + 1) / 2 {
        let (i, j) = tri_index(k);
        out.push(if i == j { m[(i, j)] } else { sqrt2 * m[(i, j)] });
    }
}

impl LmiProblem {
    /// Solves the feasibility problem with Clarabel (feature `sdp`). Every constraint must hold
    /// with eigenvalue margin `opts.margin`. Infeasibility is [`LmiError::SdpInfeasible`].
    pub fn solve_sdp(&self, opts: &SdpOptions) -> Result<SdpOutcome, LmiError> {
        if !(opts.margin.is_finite() && opts.margin >= 0.0) {
            return Err(LmiError::InvalidParameter {
                name: "SDP margin",
                param: "margin",
                value: opts.margin,
                requirement: "finite and ≥ 0",
            });
        }
        let nx = self.scalar_count();
        // Column offsets of each variable's scalars.
        let mut offsets = Vec::with_capacity(self.vars.len());
        let mut acc = 0;
        for v in &self.vars {
            offsets.push(acc);
            acc += v.scalar_count();
        }
        let (mut rows, mut cols, mut vals) = (Vec::new(), Vec::new(), Vec::new());
        let mut b = Vec::new();
        let mut cones = Vec::new();
        let mut row0 = 0;
        for c in &self.constraints {
            let n = c.size;
            let eye = DMatrix::<f64>::identity(n, n) * opts.margin;
            let (bmat, sign) = match c.sense {
                // S = −C − εI − Σ x_k F_k = b − A x  ⇒  b = svec(−C − εI), A_k = svec(F_k)
                Sense::NegativeDefinite => (-&c.constant - eye, 1.0),
                // S = C − εI + Σ x_k F_k  ⇒  b = svec(C − εI), A_k = −svec(F_k)
                Sense::PositiveDefinite => (&c.constant - eye, -1.0),
            };
            svec(&bmat, &mut b);
            for (vi, kind) in self.vars.iter().enumerate() {
                for j in 0..kind.scalar_count() {
                    let fk = c.basis_image(VarId(vi), &kind.basis(j));
                    svec_push(
                        &fk,
                        row0,
                        offsets[vi] + j,
                        sign,
                        &mut rows,
                        &mut cols,
                        &mut vals,
                    );
                }
            }
            cones.push(SupportedConeT::PSDTriangleConeT(n));
            row0 += n * (n + 1) / 2;
        }
        let a = CscMatrix::new_from_triplets(row0, nx, rows, cols, vals);
        let p = CscMatrix::zeros((nx, nx));
        let q = vec![0.0; nx];
        let settings = DefaultSettings {
            max_iter: opts.max_iter,
            verbose: opts.verbose,
            ..DefaultSettings::default()
        };
        let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).map_err(|e| {
            LmiError::SdpFailed {
                status: format!("setup error: {e}"),
            }
        })?;
        solver.solve();
        let status = solver.solution.status;
        let status_str = format!("{status:?}");
        match status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                return Err(LmiError::SdpInfeasible { status: status_str })
            }
            _ => return Err(LmiError::SdpFailed { status: status_str }),
        }
        let x = &solver.solution.x;
        let values = self
            .vars
            .iter()
            .zip(&offsets)
            .map(|(k, &o)| k.assemble(&x[o..o + k.scalar_count()]))
            .collect();
        let point = LmiPoint { values };
        let check = self.check(&point)?;
        Ok(SdpOutcome {
            point,
            status: status_str,
            check,
            iterations: solver.info.iterations,
        })
    }
}

impl DecayRateLmi {
    /// SDP path (feature `sdp`): solves `X ⪰ εI`, `A X + X Aᵀ + B Y + Yᵀ Bᵀ + 2a X ⪯ −εI`,
    /// `X ⪯ x_cap I` with Clarabel, then verifies the point independently
    /// ([`DecayRateLmi::verify`]).
    pub fn solve_sdp(&self, opts: &SdpOptions) -> Result<StateFeedbackDesign, LmiError> {
        if !(opts.x_cap.is_finite() && opts.x_cap > opts.margin) {
            return Err(LmiError::InvalidParameter {
                name: "SDP x_cap",
                param: "x_cap",
                value: opts.x_cap,
                requirement: "finite and larger than the margin",
            });
        }
        let (mut prob, x, _y) = self.problem();
        let n = self.a().nrows();
        let cap = prob
            .constraint(n, Sense::NegativeDefinite)
            .scaled(1.0, x)
            .constant(&(DMatrix::identity(n, n) * -opts.x_cap))
            .label("X < x_cap I");
        prob.add(cap)?;
        let out = prob.solve_sdp(opts)?;
        let mut it = out.point.values.into_iter();
        let (xv, yv) = (it.next().unwrap_or_default(), it.next().unwrap_or_default());
        self.design_from(xv, yv)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;

    #[test]
    fn lyapunov_lmi_by_sdp() {
        let a = dmatrix![-1.0, 2.0; 0.0, -3.0];
        let mut p = LmiProblem::new();
        let x = p.symmetric(2);
        let c = p
            .constraint(2, Sense::NegativeDefinite)
            .a_x_plus_x_at(&a, x);
        p.add(c).unwrap();
        p.positive_definite(x).unwrap();
        let c = p
            .constraint(2, Sense::NegativeDefinite)
            .scaled(1.0, x)
            .constant(&(DMatrix::identity(2, 2) * -10.0));
        p.add(c).unwrap();
        let out = p.solve_sdp(&SdpOptions::default()).unwrap();
        assert!(out.check.satisfied_with(0.5e-6), "{:?}", out.check);
    }

    #[test]
    fn unstable_lyapunov_lmi_is_infeasible() {
        let a = dmatrix![1.0, 0.0; 0.0, -3.0];
        let mut p = LmiProblem::new();
        let x = p.symmetric(2);
        let c = p
            .constraint(2, Sense::NegativeDefinite)
            .a_x_plus_x_at(&a, x);
        p.add(c).unwrap();
        p.positive_definite(x).unwrap();
        let e = p.solve_sdp(&SdpOptions::default()).unwrap_err();
        assert!(e.is_infeasible(), "{e}");
    }

    fn paper_pairs() -> Vec<(&'static str, DMatrix<f64>, DMatrix<f64>, f64)> {
        vec![
            (
                "duffing",
                dmatrix![0.0, 1.0; 1.0, -0.073],
                dmatrix![0.0; 1.0],
                100f64.ln() / 3.5,
            ),
            (
                "lorenz",
                dmatrix![-8.0, 8.0, 0.0; 60.0, -1.0, 0.0; 0.0, 0.0, -10.0 / 3.0],
                dmatrix![0.0, 0.0; 1.0, 0.0; 0.0, 1.0],
                100f64.ln() / 1.5,
            ),
        ]
    }

    #[test]
    fn sdp_and_riccati_agree_on_the_paper_pairs() {
        for (name, a, b, decay) in paper_pairs() {
            for d in [0.0, decay] {
                let lmi = DecayRateLmi::new(a.clone(), b.clone(), d).unwrap();
                let ric = lmi.solve_riccati_identity().unwrap();
                let sdp = lmi.solve_sdp(&SdpOptions::default()).unwrap();
                eprintln!(
                    "{name} a = {d:.4}: Riccati λmax = {:.4e} (normalized {:.4e}, abscissa {:.4}); SDP λmax = {:.4e} (normalized {:.4e}, abscissa {:.4})",
                    ric.margins.lmi_max_eig,
                    ric.margins.normalized_margin,
                    ric.margins.closed_loop_abscissa,
                    sdp.margins.lmi_max_eig,
                    sdp.margins.normalized_margin,
                    sdp.margins.closed_loop_abscissa
                );
                assert!(ric.margins.feasible() && sdp.margins.feasible());
                assert!(sdp.margins.closed_loop_abscissa < -d);
            }
        }
    }

    #[test]
    fn both_paths_report_infeasible_for_uncontrollable_unstable_mode() {
        for (a, b, d) in [
            (dmatrix![1.0, 0.0; 0.0, -2.0], dmatrix![0.0; 1.0], 0.0),
            // stable mode −2 left uncontrolled, decay 2.5 demanded
            (dmatrix![-2.0, 0.0; 0.0, 1.0], dmatrix![0.0; 1.0], 2.5),
            (
                dmatrix![0.5, 1.0, 0.0; 0.0, 0.5, 0.0; 0.0, 0.0, -1.0],
                dmatrix![0.0; 0.0; 1.0],
                0.0,
            ),
        ] {
            let lmi = DecayRateLmi::new(a, b, d).unwrap();
            let e1 = lmi.solve_riccati_identity().unwrap_err();
            let e2 = lmi.solve_sdp(&SdpOptions::default()).unwrap_err();
            assert!(e1.is_infeasible(), "{e1}");
            assert!(e2.is_infeasible(), "{e2}");
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
        #[test]
        fn sdp_and_riccati_agree_on_random_pairs(
            n in 1usize..4, m in 1usize..3,
            vals in proptest::collection::vec(-3.0f64..3.0, 20),
            decay in 0.0f64..1.5,
        ) {
            let m = m.min(n);
            let a = DMatrix::from_iterator(n, n, vals.iter().cloned().take(n * n));
            let b = DMatrix::from_iterator(n, m, vals.iter().cloned().skip(n * n).take(n * m));
            let abar = &a + DMatrix::<f64>::identity(n, n) * decay;
            let clear = crate::pbh_uncontrollable_mode(&abar, &b, -0.5, 1e-3).is_none();
            proptest::prop_assume!(clear);
            let lmi = DecayRateLmi::new(a, b, decay).unwrap();
            let ric = lmi.solve_riccati_identity().unwrap();
            let sdp = lmi.solve_sdp(&SdpOptions::default()).unwrap();
            proptest::prop_assert!(ric.margins.feasible());
            proptest::prop_assert!(sdp.margins.feasible());
        }
    }
}
