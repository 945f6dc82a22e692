//! The paper's standing assumptions on (A, B), Section II:
//! Assumption 1 (controllability, PBH test), Assumption 2 (rank B = m) and
//! Assumption 3 (matching of ΔA, ΔB, h; eq. 2–3).

use crate::dense::{pinv_of, rank_of, RankReport, Tolerance};
use crate::fmt::{cplx, sci};
use crate::util::{
    check_finite, check_shape, check_square, eigenvalues, singular_values_c, to_dmatrix,
};
use crate::LinalgError;
use core::fmt;
use faer::{c64, Mat};
use nalgebra::{Complex, DMatrix, Dim, Matrix, RawStorage};

/// Default relative PBH tolerance, √ε ≈ 1.49e-8 (see [`controllability`]).
pub const PBH_DEFAULT_RELATIVE_TOL: f64 = 1.490_116_119_384_765_6e-8;

/// Bound on the balancing exponents: every scale factor lies in [2⁻²⁵⁶, 2²⁵⁶].
const MAX_SCALE_EXPONENT: i32 = 256;

/// Inputs whose column norm in B is within a factor 2^4 = 16 of ‖A‖_F are not rescaled.
const INPUT_DEAD_BAND: i32 = 4;

/// Sweep cap of the balancing iteration (it converges in a handful of sweeps).
const MAX_BALANCE_SWEEPS: usize = 64;

/// The diagonal change of units under which the PBH test of [`controllability`] runs.
///
/// With `D = diag(state)` and `S = diag(input)` the tested pair is `(D⁻¹ A D, D⁻¹ B S)`,
/// i.e. the states `x = D x̃` and inputs `u = S ũ` measured in other units. Every factor is a
/// power of two, so the scaled pair is exact (no rounding), and it has the same
/// (un)controllable modes as (A, B).
///
/// The factors come from a radix-2 balancing iteration (at most 64 sweeps): each input
/// column of `D⁻¹ B S` whose norm is more than a factor 16 away from the Frobenius norm of
/// `D⁻¹ A D` is scaled to it, and each state's
/// off-diagonal column norm in `D⁻¹ A D` is balanced (Osborne) against its row norm in
/// `[D⁻¹ A D, D⁻¹ B S]`. Both targets are defined by the scaled pair only, so the balanced
/// pair is (up to factors of 2) the same whatever diagonal units (A, B) came in, and so is
/// the verdict. A state whose column of A has no off-diagonal entry keeps factor 1 (its
/// units then still enter the test). Factors are bounded to [2⁻²⁵⁶, 2²⁵⁶].
#[derive(Debug, Clone, PartialEq)]
pub struct PairScaling {
    /// State scale factors d (length n): the test uses `D⁻¹ A D`, `D = diag(d)`.
    pub state: Vec<f64>,
    /// Input scale factors s (length m): the test uses `D⁻¹ B S`, `S = diag(s)`.
    pub input: Vec<f64>,
}

impl PairScaling {
    /// Whether every factor is 1 (the pair was tested as given).
    pub fn is_identity(&self) -> bool {
        self.state.iter().chain(&self.input).all(|&v| v == 1.0)
    }

    /// The largest ratio between two factors (1 for no scaling); a large value means the
    /// given units were far from balanced.
    pub fn spread(&self) -> f64 {
        let all = || self.state.iter().chain(&self.input).copied();
        let hi = all().fold(1.0f64, f64::max);
        let lo = all().fold(1.0f64, f64::min);
        hi / lo
    }
}

impl fmt::Display for PairScaling {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let list = |v: &[f64]| {
            v.iter()
                .map(|x| format!("2^{}", x.log2() as i32))
                .collect::<Vec<_>>()
                .join(", ")
        };
        write!(
            f,
            "states [{}], inputs [{}]",
            list(&self.state),
            list(&self.input)
        )
    }
}

/// Nearest power-of-two exponent of x > 0.
fn exponent_of(x: f64) -> i32 {
    x.log2().round() as i32
}

/// Balances (A, B) by exact power-of-two scalings (see [`PairScaling`]); returns the
/// scaling and the scaled pair `(D⁻¹ A D, D⁻¹ B S)`.
pub(crate) fn balance_pair(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
) -> (PairScaling, DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut a_s = a.clone();
    let mut b_s = b.clone();
    let mut de = vec![0i32; n];
    let mut se = vec![0i32; m];
    let clamp =
        |total: i32, e: i32| e.clamp(-MAX_SCALE_EXPONENT - total, MAX_SCALE_EXPONENT - total);
    for _ in 0..MAX_BALANCE_SWEEPS {
        let mut changed = false;
        // inputs: each column of B̃ to the size of Ã (so B is neither negligible nor dominant)
        let target = a_s.norm();
        let target = if target > 0.0 && target.is_finite() {
            target
        } else {
            1.0
        };
        for j in 0..m {
            let c = b_s.column(j).norm();
            if c == 0.0 || !c.is_finite() {
                continue;
            }
            let e = exponent_of(target / c);
            if e.abs() <= INPUT_DEAD_BAND {
                continue;
            }
            let e = clamp(se[j], e);
            if e != 0 {
                b_s.column_mut(j).scale_mut(2f64.powi(e));
                se[j] += e;
                changed = true;
            }
        }
        // states: Osborne step, column of Ã against the row of [Ã B̃] (diagonal ignored).
        // A column or row whose off-diagonal part is at the rounding level of Ã (≤ ε‖Ã‖_F) is
        // treated as zero: a computed matrix such as A* = T A T⁻¹ carries ~1e-16 noise where
        // the exact one has zeros, and balancing against that noise would scale its state by
        // up to 2^±MAX_SCALE_EXPONENT and turn a controllable mode into a false failure.
        let floor = f64::EPSILON * a_s.norm();
        for i in 0..n {
            let mut c2 = 0.0;
            let mut r2 = 0.0;
            for k in (0..n).filter(|&k| k != i) {
                c2 += a_s[(k, i)] * a_s[(k, i)];
                r2 += a_s[(i, k)] * a_s[(i, k)];
            }
            for k in 0..m {
                r2 += b_s[(i, k)] * b_s[(i, k)];
            }
            let (c, r) = (c2.sqrt(), r2.sqrt());
            if c <= floor || r <= floor || !c.is_finite() || !r.is_finite() {
                continue;
            }
            // f = 2^e with f² ≈ r / c
            let e = clamp(de[i], (0.5 * (r / c).log2()).round() as i32);
            if e == 0 {
                continue;
            }
            let f = 2f64.powi(e);
            // accept only a clear decrease of c + r
            if c * f + r / f >= 0.95 * (c + r) {
                continue;
            }
            a_s.column_mut(i).scale_mut(f);
            a_s.row_mut(i).scale_mut(1.0 / f);
            b_s.row_mut(i).scale_mut(1.0 / f);
            de[i] += e;
            changed = true;
        }
        if !changed {
            break;
        }
    }
    let d: Vec<f64> = de.iter().map(|&e| 2f64.powi(e)).collect();
    let s: Vec<f64> = se.iter().map(|&e| 2f64.powi(e)).collect();
    // Rebuild from the inputs so every entry is scaled exactly once (exact: powers of two).
    let a_s = DMatrix::from_fn(n, n, |i, j| a[(i, j)] * d[j] / d[i]);
    let b_s = DMatrix::from_fn(n, m, |i, j| b[(i, j)] * s[j] / d[i]);
    (PairScaling { state: d, input: s }, a_s, b_s)
}

/// Validates (A, B): A square n×n (n ≥ 1), B n×m, all finite. Returns (n, m).
pub(crate) fn check_pair(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
) -> Result<(usize, usize), LinalgError> {
    let n = check_square("A", a)?;
    if b.nrows() != n {
        return Err(LinalgError::DimensionMismatch {
            what: "B",
            expected_rows: n,
            expected_cols: b.ncols(),
            rows: b.nrows(),
            cols: b.ncols(),
        });
    }
    check_finite("B", b)?;
    Ok((n, b.ncols()))
}

/// The PBH test of one eigenvalue λ of A: rank `[λI − A, B]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeReport {
    /// The eigenvalue λ of A.
    pub eigenvalue: Complex<f64>,
    /// Numerical rank of `[λI − A, B]` (n × (n+m)).
    pub pbh_rank: usize,
    /// Smallest (n-th) singular value of `[λI − A, B]`: the distance of this mode from
    /// being uncontrollable, in the 2-norm.
    pub sigma_min: f64,
    /// Largest singular value of `[λI − A, B]`.
    pub sigma_max: f64,
    /// The resolved rank threshold.
    pub tol: f64,
}

impl ModeReport {
    /// Whether the mode passes the PBH test (rank = n).
    pub fn is_controllable(&self, n: usize) -> bool {
        self.pbh_rank == n
    }
}

/// Assumption 1: complete controllability of (A, B), mode by mode.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllabilityReport {
    /// Number of states n.
    pub n: usize,
    /// Number of inputs m.
    pub m: usize,
    /// One entry per computed eigenvalue of A (with multiplicity), sorted by (Re λ, Im λ).
    pub modes: Vec<ModeReport>,
    /// Numerical rank of the Kalman matrix `[B, AB, …, A^(n−1)B]` (each block scaled to unit
    /// Frobenius norm, which leaves the rank unchanged), for reference only: it is
    /// notoriously ill-conditioned for n beyond a handful; the PBH ranks decide.
    pub kalman: RankReport,
    /// The tolerance setting the report was computed with.
    pub tolerance: Tolerance,
    /// The exact power-of-two change of units the PBH and Kalman tests ran under (the
    /// eigenvalues are those of A; σ values are of the scaled PBH matrices).
    pub scaling: PairScaling,
}

impl ControllabilityReport {
    /// True when every mode passes the PBH test.
    pub fn is_controllable(&self) -> bool {
        self.modes.iter().all(|m| m.is_controllable(self.n))
    }

    /// The modes that fail the PBH test.
    pub fn uncontrollable_modes(&self) -> impl Iterator<Item = &ModeReport> {
        self.modes
            .iter()
            .filter(move |m| !m.is_controllable(self.n))
    }

    /// The mode closest to uncontrollable relative to its own scale (smallest σ_min/σ_max).
    pub fn weakest_mode(&self) -> Option<&ModeReport> {
        self.modes.iter().min_by(|x, y| {
            let rx = x.sigma_min / x.sigma_max.max(f64::MIN_POSITIVE);
            let ry = y.sigma_min / y.sigma_max.max(f64::MIN_POSITIVE);
            rx.total_cmp(&ry)
        })
    }

    /// `Ok(())` when controllable, else [`LinalgError::Uncontrollable`] naming the first failing
    /// mode (in the report's order) and how many fail.
    pub fn check(&self) -> Result<(), LinalgError> {
        let bad: Vec<&ModeReport> = self.uncontrollable_modes().collect();
        match bad.first() {
            None => Ok(()),
            Some(md) => Err(LinalgError::Uncontrollable {
                re: md.eigenvalue.re,
                im: md.eigenvalue.im,
                rank: md.pbh_rank,
                n: self.n,
                sigma_min: md.sigma_min,
                tol: md.tol,
                count: bad.len(),
            }),
        }
    }

    /// The report as multi-line text (same as `Display`).
    pub fn summary(&self) -> String {
        self.to_string()
    }
}

impl fmt::Display for ControllabilityReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "Assumption 1 (controllability), n = {}, m = {}: {}",
            self.n,
            self.m,
            if self.is_controllable() {
                "controllable"
            } else {
                "NOT controllable"
            }
        )?;
        for md in &self.modes {
            writeln!(
                f,
                "  mode λ = {:<22} PBH rank {}/{}  σ_min = {:<8} tol = {:<8} {}",
                cplx(md.eigenvalue.re, md.eigenvalue.im),
                md.pbh_rank,
                self.n,
                sci(md.sigma_min),
                sci(md.tol),
                if md.is_controllable(self.n) {
                    "ok"
                } else {
                    "UNCONTROLLABLE"
                }
            )?;
        }
        if !self.scaling.is_identity() {
            writeln!(f, "  balancing scaling (powers of two): {}", self.scaling)?;
        }
        write!(
            f,
            "  Kalman rank {}/{} (σ_min = {}, tol = {}; reference only)",
            self.kalman.rank,
            self.n,
            sci(self.kalman.sigma_min()),
            sci(self.kalman.tol)
        )
    }
}

/// PBH data of one eigenvalue.
pub(crate) fn pbh_mode(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    lambda: (f64, f64),
    tol: Tolerance,
) -> Result<ModeReport, LinalgError> {
    let (n, m) = (a.nrows(), b.ncols());
    let mat = Mat::<c64>::from_fn(n, n + m, |i, j| {
        if j < n {
            let d = if i == j {
                c64::new(lambda.0, lambda.1)
            } else {
                c64::new(0.0, 0.0)
            };
            d - c64::new(a[(i, j)], 0.0)
        } else {
            c64::new(b[(i, j - n)], 0.0)
        }
    });
    let s = singular_values_c(&mat)?;
    let smax = s[0];
    let t = tol.resolve(PBH_DEFAULT_RELATIVE_TOL, smax)?;
    Ok(ModeReport {
        eigenvalue: Complex::new(lambda.0, lambda.1),
        pbh_rank: s.iter().filter(|&&x| x > t).count(),
        sigma_min: s[n - 1],
        sigma_max: smax,
        tol: t,
    })
}

/// Assumption 1: the PBH test `rank [λI − A, B] = n` for every eigenvalue λ of A
/// (complex SVD of each n×(n+m) PBH matrix), plus the Kalman rank for reference.
///
/// **Units.** The tests run on the balanced pair `(D⁻¹ A D, D⁻¹ B S)` with the exact
/// power-of-two factors of [`PairScaling`] (stored in [`ControllabilityReport::scaling`]), so
/// the verdict does not change when the states or inputs are measured in other units; exactly
/// uncontrollable modes stay uncontrollable (a diagonal similarity preserves them).
///
/// **Tolerance.** [`Tolerance::Auto`] is, per mode, `√ε · σ_max([λI − A, B])` ≈ 1.5e-8·σ_max
/// (deliberately looser than the plain-rank convention: the computed λ carries an error of
/// order ε·cond(λ) for a simple and √ε for a defective eigenvalue, and that error alone lifts
/// σ_min of a truly uncontrollable mode above `n·ε·σ_max`). A mode within relative distance
/// √ε of uncontrollability would need gains of order 1/√ε ≈ 7e7 and is reported as
/// uncontrollable. The Kalman rank always uses `max(rows, cols) · ε · σ_max` unless an explicit
/// tolerance is given. Every resolved threshold is in the report.
///
/// A repeated eigenvalue is tested once per computed copy; for a defective uncontrollable
/// eigenvalue the computed copies can be √ε apart from the true value, which is the reason for
/// the default above.
pub fn controllability<R1, C1, S1, R2, C2, S2>(
    a: &Matrix<f64, R1, C1, S1>,
    b: &Matrix<f64, R2, C2, S2>,
    tol: Tolerance,
) -> Result<ControllabilityReport, LinalgError>
where
    R1: Dim,
    C1: Dim,
    S1: RawStorage<f64, R1, C1>,
    R2: Dim,
    C2: Dim,
    S2: RawStorage<f64, R2, C2>,
{
    let (a, b) = (to_dmatrix(a), to_dmatrix(b));
    controllability_dm(&a, &b, tol)
}

pub(crate) fn controllability_dm(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    tol: Tolerance,
) -> Result<ControllabilityReport, LinalgError> {
    let (n, m) = check_pair(a, b)?;
    let (scaling, a_s, b_s) = balance_pair(a, b);
    let (a, b) = (&a_s, &b_s);
    let ev = eigenvalues(a)?;
    let modes = ev
        .iter()
        .map(|&l| pbh_mode(a, b, l, tol))
        .collect::<Result<Vec<_>, _>>()?;
    // Kalman matrix, block k = A^k B scaled to unit Frobenius norm (rank-neutral).
    let mut kal = DMatrix::zeros(n, n * m);
    let mut blk = b.clone();
    for k in 0..n {
        let nb = blk.norm();
        if nb > 0.0 {
            blk /= nb;
        }
        kal.columns_mut(k * m, m).copy_from(&blk);
        blk = a * &blk;
    }
    let kalman = rank_of(&kal, tol, Tolerance::plain_rank_factor(n, n * m))?;
    Ok(ControllabilityReport {
        n,
        m,
        modes,
        kalman,
        tolerance: tol,
        scaling,
    })
}

/// Assumption 1 as a yes/no: `Ok(report)` when controllable, else the error of
/// [`ControllabilityReport::check`], e.g.
/// `pair (A, B) is not controllable: mode λ = -3 has PBH rank 2 < 3 (σ_min = 1.2e-17, tol = 1.5e-8)`.
pub fn check_controllable<R1, C1, S1, R2, C2, S2>(
    a: &Matrix<f64, R1, C1, S1>,
    b: &Matrix<f64, R2, C2, S2>,
    tol: Tolerance,
) -> Result<ControllabilityReport, LinalgError>
where
    R1: Dim,
    C1: Dim,
    S1: RawStorage<f64, R1, C1>,
    R2: Dim,
    C2: Dim,
    S2: RawStorage<f64, R2, C2>,
{
    let r = controllability(a, b, tol)?;
    r.check()?;
    Ok(r)
}

/// Stabilizability: the PBH test for the eigenvalues with Re λ ≥ 0 only (same tolerance rule
/// and balancing as [`controllability`]); the first failing mode is returned as
/// [`LinalgError::NotStabilizable`].
pub(crate) fn check_stabilizable(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    ev: &[(f64, f64)],
) -> Result<(), LinalgError> {
    let n = a.nrows();
    let (_, a_s, b_s) = balance_pair(a, b);
    let (a, b) = (&a_s, &b_s);
    for &l in ev.iter().filter(|l| l.0 >= 0.0) {
        let md = pbh_mode(a, b, l, Tolerance::Auto)?;
        if md.pbh_rank < n {
            return Err(LinalgError::NotStabilizable {
                re: l.0,
                im: l.1,
                rank: md.pbh_rank,
                n,
                sigma_min: md.sigma_min,
                tol: md.tol,
            });
        }
    }
    Ok(())
}

/// Assumption 2: the numerical rank of B.
#[derive(Debug, Clone, PartialEq)]
pub struct InputRankReport {
    /// Number of inputs m (columns of B).
    pub m: usize,
    /// Rank data of B.
    pub rank: RankReport,
}

impl InputRankReport {
    /// Whether rank B = m.
    pub fn is_full_rank(&self) -> bool {
        self.rank.rank == self.m
    }

    /// `Ok(())` when rank B = m, else [`LinalgError::RankDeficientInput`].
    pub fn check(&self) -> Result<(), LinalgError> {
        if self.is_full_rank() {
            Ok(())
        } else {
            Err(LinalgError::RankDeficientInput {
                rank: self.rank.rank,
                m: self.m,
                sigma_min: self.rank.sigma_min(),
                tol: self.rank.tol,
            })
        }
    }
}

impl fmt::Display for InputRankReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "Assumption 2 (rank B = m): rank {}/{} (σ_max = {}, σ_min = {}, tol = {}): {}",
            self.rank.rank,
            self.m,
            sci(self.rank.sigma_max()),
            sci(self.rank.sigma_min()),
            sci(self.rank.tol),
            if self.is_full_rank() { "ok" } else { "FAILS" }
        )
    }
}

/// Assumption 2: rank B = m, from the SVD of B (n×m, m ≥ 1).
/// [`Tolerance::Auto`] = `max(n, m) · ε · σ_max(B)`.
pub fn input_rank<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    b: &Matrix<f64, R, C, S>,
    tol: Tolerance,
) -> Result<InputRankReport, LinalgError> {
    input_rank_dm(&to_dmatrix(b), tol)
}

pub(crate) fn input_rank_dm(
    b: &DMatrix<f64>,
    tol: Tolerance,
) -> Result<InputRankReport, LinalgError> {
    if b.nrows() == 0 || b.ncols() == 0 {
        return Err(LinalgError::Empty {
            what: "B",
            rows: b.nrows(),
            cols: b.ncols(),
        });
    }
    check_finite("B", b)?;
    let rank = rank_of(b, tol, Tolerance::plain_rank_factor(b.nrows(), b.ncols()))?;
    Ok(InputRankReport { m: b.ncols(), rank })
}

/// Default relative matching tolerance, √ε ≈ 1.49e-8 (see [`matching`]).
pub const MATCHING_DEFAULT_RELATIVE_TOL: f64 = PBH_DEFAULT_RELATIVE_TOL;

/// Matching of one uncertainty direction X (ΔA, ΔB or h): X = B P_X (Assumption 3).
#[derive(Debug, Clone, PartialEq)]
pub struct DirectionReport {
    /// `"ΔA"`, `"ΔB"` or `"h"` (or a caller's label).
    pub name: &'static str,
    /// Whether X lies in range(B): `residual ≤ tol`.
    pub matched: bool,
    /// ‖(I − B B⁺) X‖_F / ‖X‖_F (0 for X = 0).
    pub residual: f64,
    /// Relative threshold used.
    pub tol: f64,
    /// P_X = B⁺ X (m × cols of X); exact solution of X = B P_X when matched.
    pub p: DMatrix<f64>,
}

/// Assumption 3 for the given directions.
#[derive(Debug, Clone, PartialEq)]
pub struct MatchingReport {
    /// One entry per direction that was given, in the order ΔA, ΔB, h.
    pub directions: Vec<DirectionReport>,
}

impl MatchingReport {
    /// True when every given direction is matched.
    pub fn is_matched(&self) -> bool {
        self.directions.iter().all(|d| d.matched)
    }

    /// The report for a named direction (`"ΔA"`, `"ΔB"`, `"h"`).
    pub fn get(&self, name: &str) -> Option<&DirectionReport> {
        self.directions.iter().find(|d| d.name == name)
    }
}

impl fmt::Display for MatchingReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Assumption 3 (matching):")?;
        if self.directions.is_empty() {
            write!(f, " no directions given")?;
        }
        for d in &self.directions {
            write!(
                f,
                "\n  {:<2} residual ‖(I − BB⁺)X‖/‖X‖ = {:<8} tol = {:<8} {}",
                d.name,
                sci(d.residual),
                sci(d.tol),
                if d.matched {
                    "in range(B)"
                } else {
                    "NOT in range(B)"
                }
            )?;
        }
        Ok(())
    }
}

/// The uncertainty directions of eq. (1); `None` skips a direction.
#[derive(Debug, Clone, Copy, Default)]
pub struct Uncertainty<'a> {
    /// ΔA, n×n.
    pub delta_a: Option<&'a DMatrix<f64>>,
    /// ΔB, n×m.
    pub delta_b: Option<&'a DMatrix<f64>>,
    /// h: n×k (k columns, e.g. k = 1 for a disturbance vector direction).
    pub h: Option<&'a DMatrix<f64>>,
}

/// Assumption 3 (matching, eq. 2–3): for each given direction X, whether X ∈ range(B), its
/// relative residual ‖(I − B B⁺)X‖_F / ‖X‖_F, and P_X = B⁺X (so P_A = B⁺ΔA, P_B = B⁺ΔB,
/// P_h = B⁺h). `rel_tol = None` means [`MATCHING_DEFAULT_RELATIVE_TOL`] (√ε).
/// B must have rank m (Assumption 2), otherwise [`LinalgError::RankDeficientInput`].
pub fn matching<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    b: &Matrix<f64, R, C, S>,
    dirs: &Uncertainty<'_>,
    rel_tol: Option<f64>,
) -> Result<MatchingReport, LinalgError> {
    let b = to_dmatrix(b);
    let ir = input_rank_dm(&b, Tolerance::Auto)?;
    ir.check()?;
    let tol = rel_tol.unwrap_or(MATCHING_DEFAULT_RELATIVE_TOL);
    if !(tol.is_finite() && tol >= 0.0) {
        return Err(LinalgError::InvalidTolerance { value: tol });
    }
    let (n, m) = (b.nrows(), b.ncols());
    let bp = pinv_of(&b, Tolerance::Auto, Tolerance::plain_rank_factor(n, m))?.pinv;
    let mut out = Vec::new();
    type Item<'b> = (&'static str, Option<&'b DMatrix<f64>>, Option<usize>);
    let items: [Item<'_>; 3] = [
        ("ΔA", dirs.delta_a, Some(n)),
        ("ΔB", dirs.delta_b, Some(m)),
        ("h", dirs.h, None),
    ];
    for (name, x, cols) in items {
        let Some(x) = x else { continue };
        let k = cols.unwrap_or(x.ncols());
        check_shape(name, x, n, k)?;
        out.push(direction(&b, &bp, x, name, tol));
    }
    Ok(MatchingReport { directions: out })
}

/// Matching of a single direction X (n × k) with a caller-chosen label.
pub fn matching_direction<R1, C1, S1, R2, C2, S2>(
    b: &Matrix<f64, R1, C1, S1>,
    x: &Matrix<f64, R2, C2, S2>,
    name: &'static str,
    rel_tol: Option<f64>,
) -> Result<DirectionReport, LinalgError>
where
    R1: Dim,
    C1: Dim,
    S1: RawStorage<f64, R1, C1>,
    R2: Dim,
    C2: Dim,
    S2: RawStorage<f64, R2, C2>,
{
    let x = to_dmatrix(x);
    let h = Uncertainty {
        h: Some(&x),
        ..Default::default()
    };
    let mut r = matching(b, &h, rel_tol)?;
    let mut d = r.directions.remove(0);
    d.name = name;
    Ok(d)
}

fn direction(
    b: &DMatrix<f64>,
    bp: &DMatrix<f64>,
    x: &DMatrix<f64>,
    name: &'static str,
    tol: f64,
) -> DirectionReport {
    let p = bp * x;
    let nx = x.norm();
    let res = if nx == 0.0 {
        0.0
    } else {
        (x - b * &p).norm() / nx
    };
    DirectionReport {
        name,
        matched: res <= tol,
        residual: res,
        tol,
        p,
    }
}
