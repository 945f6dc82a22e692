//! The design analysis of a scenario as a value: Assumptions 1–3, the conditioning of QB*,
//! Theorem 1 (from [`smc_surface::theorem1`], the one owner of that theorem) and the gain
//! conditions of the chosen law. `smc check` renders a [`DesignReport`]; other front ends can
//! read its fields.

use smc_linalg::{controllability, input_rank, Tolerance};
use smc_surface::theorem1::{self, Theorem1Report};

use crate::build::{self, dmat, pair};
use crate::spec::{ControllerSpec, Mat, RegularTransform, Scenario, ScenarioError, SurfaceSpec};

/// Relative asymmetry below which Theorem 1's matrices count as symmetric.
pub const SYMMETRY_TOL: f64 = 1e-9;

/// QB* (or GB* for TSMC-LMI) counts as well conditioned below this 2-norm condition number.
pub const MAX_CONDITION: f64 = 1e8;

/// One line of a report section.
#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    /// Information (numbers, what is not checked and why).
    Info(String),
    /// A condition with its verdict.
    Condition {
        /// Whether it holds.
        pass: bool,
        /// The condition with its numbers.
        text: String,
    },
}

/// A titled group of items (one assumption, one theorem, the law's conditions).
#[derive(Clone, Debug, PartialEq)]
pub struct Section {
    /// The title, e.g. "Assumption 2 (rank B = m)".
    pub title: String,
    /// Its lines in order.
    pub items: Vec<Item>,
}

impl Section {
    fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            items: Vec::new(),
        }
    }
    fn info(&mut self, s: impl Into<String>) {
        self.items.push(Item::Info(s.into()));
    }
    fn cond(&mut self, pass: bool, s: impl Into<String>) {
        self.items.push(Item::Condition {
            pass,
            text: s.into(),
        });
    }
}

/// The whole design analysis of a scenario.
#[derive(Clone, Debug)]
pub struct DesignReport {
    /// Scenario, file, plant and its dimensions in one line.
    pub header: String,
    /// The sections in the order of the paper.
    pub sections: Vec<Section>,
    /// ‖QB*‖₂ (for TSMC-LMI ‖GB*‖₂), eq. (26), (28).
    pub qb_norm: f64,
    /// cond₂(QB*) (for TSMC-LMI cond₂(GB*)).
    pub qb_condition: f64,
    /// Theorem 1's analysis when the surface is the nonlinear one of eq. (9).
    pub theorem1: Option<Theorem1Report<f64>>,
    /// The finite-time bound t_f − t_0 of eq. (24) from z1(0), when it is defined.
    pub finite_time_bound: Option<f64>,
}

impl DesignReport {
    /// The number of failed conditions.
    pub fn failed(&self) -> usize {
        self.sections
            .iter()
            .flat_map(|s| &s.items)
            .filter(|i| matches!(i, Item::Condition { pass: false, .. }))
            .count()
    }
}

/// Analyses a checked scenario. Errors are bad input at a key (e.g. an SMC-NDO observer whose
/// eigenvalues cannot be computed); a condition that fails is a failed [`Item::Condition`].
pub fn design_report(sc: &Scenario) -> Result<DesignReport, ScenarioError> {
    let header = format!(
        "scenario {} ({}), plant {}, n = {}, m = {}",
        sc.name,
        sc.source.file.display(),
        sc.plant.name(),
        sc.n,
        sc.m
    );
    let (a, b) = pair(sc)?;
    let mut sections = match sc.plant.transform() {
        Some(t) => {
            // T A T⁻¹ of the file's matrices (`pair` adds T ∂f/∂x T⁻¹ when there is a plant.f)
            let a_star = match &sc.plant {
                crate::spec::PlantSpec::Linear { a, .. } => a.clone(),
                _ => to_mat(&a),
            };
            let mut s = transform_section(t, &a_star, &b);
            if let Some(u) = sc.surface.upsilon() {
                surface_in_x(&mut s, t, u);
            }
            vec![s]
        }
        None => Vec::new(),
    };
    if let Some(s) = linearization_section(sc, &a, &b)? {
        sections.push(s);
    }
    sections.extend(assumptions(sc, &a, &b)?);

    let what = if matches!(sc.controller, ControllerSpec::TsmcLmi { .. }) {
        "GB*"
    } else {
        "QB*"
    };
    let mut s = Section::new(format!("Regular form and {what} (eq. 7, 26)"));
    let (controller, qb_norm, qb_condition) = build::build_controller(sc)?;
    drop(controller);
    s.info(format!(
        "    ‖{what}‖₂ = {qb_norm:.6}, cond₂({what}) = {qb_condition:.6e}"
    ));
    s.cond(
        qb_condition < MAX_CONDITION,
        format!("{what} invertible and well conditioned (cond₂ < {MAX_CONDITION:e})"),
    );
    sections.push(s);

    let (t1, theorem1, finite_time_bound) = theorem1_section(sc, &a)?;
    sections.push(t1);
    sections.push(law_section(sc, &a, &b)?);
    Ok(DesignReport {
        header,
        sections,
        qb_norm,
        qb_condition,
        theorem1,
        finite_time_bound,
    })
}

/// A matrix as indented lines of rows (shortest round-trip numbers, so they can be copied
/// back into a file).
fn matrix_lines(s: &mut Section, name: &str, m: &Mat) {
    for i in 0..m.rows {
        let row: Vec<String> = (0..m.cols).map(|j| format!("{:?}", m.get(i, j))).collect();
        let lead = if i == 0 {
            format!("{name} = [")
        } else {
            " ".repeat(name.chars().count() + 4)
        };
        let end = if i + 1 == m.rows { "]" } else { "," };
        s.info(format!("    {lead}[{}]{end}", row.join(", ")));
    }
}

fn to_mat(m: &nalgebra::DMatrix<f64>) -> Mat {
    Mat {
        rows: m.nrows(),
        cols: m.ncols(),
        data: (0..m.nrows())
            .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
            .collect(),
    }
}

/// The transform of a `system = "linear"` plant given outside regular form: T, T⁻¹, A*, B*
/// and the accuracy of the computed transform.
fn transform_section(
    t: &RegularTransform,
    a_star: &Mat,
    b_star: &nalgebra::DMatrix<f64>,
) -> Section {
    let mut s = Section::new(
        "Regular-form transform z = T x (eq. 4–8): the file's B is not [0; B2], the run is in z",
    );
    s.info(
        "    T = [T1; T2], T1 B = 0 (orthonormal rows), T2 = (BᵀB)⁻¹Bᵀ; x = T⁻¹ z, T⁻¹ = [T1ᵀ B]",
    );
    matrix_lines(&mut s, "T", &t.t);
    matrix_lines(&mut s, "T⁻¹", &t.t_inv);
    matrix_lines(&mut s, "A* = T A T⁻¹", a_star);
    matrix_lines(&mut s, "B* = T B", &to_mat(b_star));
    s.info(format!(
        "    ‖T B − [0; I]‖_F = {:.3e}, ‖T T⁻¹ − I‖_F = {:.3e}",
        t.structure_residual, t.inverse_residual
    ));
    s.cond(
        t.input_condition <= smc_linalg::REGULAR_FORM_CONDITION_LIMIT,
        format!(
            "cond₂(B) = {:.6e} ≤ {:.3e}: T accurate to about ε·cond(B) = {:.1e}",
            t.input_condition,
            smc_linalg::REGULAR_FORM_CONDITION_LIMIT,
            f64::EPSILON * t.input_condition
        ),
    );
    s.info("    the surface ([surface] upsilon, lambda, gamma) acts on z1 = T1 x, z2 = T2 x (docs/scenarios.md)");
    s
}

/// The linearization that the design checks use, for a plant with a nonlinear known drift:
/// `system = "custom"` (A* = ∂f/∂z, B* = [0; B2] at t = 0, z = 0) and `system = "linear"`
/// with `plant.f` (A* + T ∂f/∂x T⁻¹ at x = 0, and ∂f/∂x itself). The derivatives are exact
/// (forward-mode dual numbers through the compiled expressions, `expr::Program::jacobian`).
fn linearization_section(
    sc: &Scenario,
    a: &nalgebra::DMatrix<f64>,
    b: &nalgebra::DMatrix<f64>,
) -> Result<Option<Section>, ScenarioError> {
    use crate::spec::{Nonlinearity, PlantSpec};
    let mut s = Section::new(
        "Linearization at t = 0, z = 0 (the (A*, B*) of Assumption 1, Theorem 1 and the comparison laws)",
    );
    match &sc.plant {
        PlantSpec::Custom(_) => {
            s.info("    A* = ∂f/∂z of the design model's drift, B* = [0; B2(0, 0)]; exact derivatives (dual numbers through the compiled expressions)");
            s.info("    the controller itself uses f(t, z) and B2(t, z), not this linearization");
            matrix_lines(&mut s, "A*", &to_mat(a));
            matrix_lines(&mut s, "B*", &to_mat(b));
        }
        PlantSpec::Linear {
            nonlinearity: Nonlinearity::Expression(e),
            ..
        } if e.f.is_some() => {
            let Some(model) = build::LinearExprModel::new(sc, &e.params)? else {
                return Ok(None);
            };
            let (_, jx) = model.jacobian(0.0, &vec![0.0; sc.n]);
            let t = if sc.plant.transform().is_some() {
                "T ∂f/∂x T⁻¹"
            } else {
                "∂f/∂x (T = I)"
            };
            s.info(format!("    ż = A* z + T f(t, T⁻¹ z) + B*(u + d): linearized A* + {t} at x = 0, with the design parameters; exact derivatives (dual numbers)"));
            matrix_lines(&mut s, "∂f/∂x", &to_mat(&jx));
            matrix_lines(&mut s, "A*_lin", &to_mat(a));
            matrix_lines(&mut s, "B*", &to_mat(b));
        }
        _ => return Ok(None),
    }
    Ok(Some(s))
}

/// The linear part Q z = Υ z1 + z2 of the surface read in x: C = Q T = Υ T1 + T2 (m×n).
fn surface_in_x(s: &mut Section, t: &RegularTransform, upsilon: &Mat) {
    let (n, m) = (t.t.rows, upsilon.rows);
    let k = n - m;
    let mut c = Mat {
        rows: m,
        cols: n,
        data: vec![0.0; m * n],
    };
    for i in 0..m {
        for j in 0..n {
            let mut acc = t.t.get(k + i, j);
            for l in 0..k {
                acc += upsilon.get(i, l) * t.t.get(l, j);
            }
            c.data[i * n + j] = acc;
        }
    }
    s.info("    linear part of the surface in x: Q z = [Υ I] T x = C x with C = Υ T1 + T2:");
    matrix_lines(s, "C", &c);
}

fn assumptions(
    sc: &Scenario,
    a: &nalgebra::DMatrix<f64>,
    b: &nalgebra::DMatrix<f64>,
) -> Result<Vec<Section>, ScenarioError> {
    let lin = |e: smc_linalg::LinalgError| sc.source.rejected("plant", e);
    let mut s1 = Section::new("Assumption 1 (controllability of (A, B), PBH test per eigenvalue)");
    let mut s2 = Section::new("Assumption 2 (rank B = m)");
    if let Some(t) = sc.plant.transform() {
        // The file's coordinates first; the z lines below are the same checks on (A*, B*).
        let (ax, bx) = (dmat(&t.a_x), dmat(&t.b_x));
        let ctrb = controllability(&ax, &bx, Tolerance::Auto).map_err(lin)?;
        s1.info("    in x (the file's A, B):");
        for line in ctrb.summary().lines() {
            s1.info(format!("    {line}"));
        }
        s1.cond(
            ctrb.is_controllable(),
            "(A, B) completely controllable (x coordinates)",
        );
        let rank = input_rank(&bx, Tolerance::Auto).map_err(lin)?;
        s2.info(format!("    in x: {rank}"));
        s2.cond(
            rank.is_full_rank(),
            format!("rank B = {} (x coordinates)", sc.m),
        );
        s1.info("    in z (A*, B*):");
        s2.info("    in z (B* = [0; I]):");
    }
    let ctrb = controllability(a, b, Tolerance::Auto).map_err(lin)?;
    for line in ctrb.summary().lines() {
        s1.info(format!("    {line}"));
    }
    let zc = if sc.plant.transform().is_some() {
        " (z coordinates)"
    } else {
        ""
    };
    s1.cond(
        ctrb.is_controllable(),
        format!("(A, B) completely controllable{zc}"),
    );

    let rank = input_rank(b, Tolerance::Auto).map_err(lin)?;
    s2.info(format!("    {rank}"));
    s2.cond(rank.is_full_rank(), format!("rank B = {}{zc}", sc.m));
    let sv = b.singular_values();
    let (hi, lo) = (sv.max(), sv.min());
    let cond = if lo > 0.0 { hi / lo } else { f64::INFINITY };
    if cond > smc_linalg::REGULAR_FORM_CONDITION_LIMIT {
        s2.info(format!(
            "    warning: cond₂(B) = {cond:.3e} exceeds {:.3e}: the regular form (eq. 4–8) and \
             (QB*)⁻¹ of eq. (26) lose about log10(cond) digits; rescale the inputs",
            smc_linalg::REGULAR_FORM_CONDITION_LIMIT
        ));
    }

    let mut s3 = Section::new("Assumption 3 (matched uncertainty)");
    let x_expr = matches!(
        &sc.plant,
        crate::spec::PlantSpec::Linear {
            nonlinearity: crate::spec::Nonlinearity::Expression(_),
            ..
        }
    );
    if x_expr {
        s3.cond(
            true,
            "d(t, x, u, s) enters as B (u + d) in x, as B*(u + d) in z: matched by construction; f(t, x) is known (the equivalent control uses T f), its part T1 f outside range(B) enters the sliding dynamics and vanishes at x = 0 (checked)",
        );
    } else if sc.plant.transform().is_some() {
        s3.cond(
            true,
            "in x: f, u and d enter as B (f + u + d); in z as T B (f + u + d) = B*(f + u + d), eq. (5): matched in both coordinates",
        );
    } else {
        s3.cond(
            true,
            "d(z, u, t) enters as B*(u + d), eq. (5): matched by construction of the plant model",
        );
    }
    Ok(vec![s1, s2, s3])
}

type Theorem1Part = (Section, Option<Theorem1Report<f64>>, Option<f64>);

/// Theorem 1 by `smc_surface::theorem1::analyze`: every condition it reports (α, χ, η, θ and
/// the symmetry the paper asks of E, A12Λ, A12Γ) and the bound (24).
fn theorem1_section(
    sc: &Scenario,
    a_star: &nalgebra::DMatrix<f64>,
) -> Result<Theorem1Part, ScenarioError> {
    let mut s = Section::new("Theorem 1 (finite-time convergence on s = 0, eq. 12–13, 24)");
    let p = sc.n - sc.m;
    let a11 = a_star.view((0, 0), (p, p)).into_owned();
    let a12 = a_star.view((0, p), (p, sc.m)).into_owned();
    let surf_err = |e: smc_surface::SurfaceError| sc.source.rejected("surface", e);
    let SurfaceSpec::Nonlinear {
        upsilon,
        lambda,
        gamma,
        alpha,
        ..
    } = &sc.surface
    else {
        let Some(upsilon) = sc.surface.upsilon() else {
            s.info("    integral sliding variable s = Gz − w of tsmc-lmi: Theorem 1 does not apply; on s = 0 the LMI gain gives ‖z‖ decay at the LMI rate");
            return Ok((s, None, None));
        };
        // A linear surface: Theorem 1's χ alone (Λ = Γ = 0) decides asymptotic sliding motion.
        let zero = nalgebra::DMatrix::zeros(sc.m, p);
        let r = theorem1::analyze(&a11, &a12, &dmat(upsilon), &zero, &zero, 0.5, SYMMETRY_TOL)
            .map_err(surf_err)?;
        s.info("    linear surface s = Qz: Theorem 1 does not apply (no finite-time term); on s = 0, ż1 = E z1");
        s.cond(
            r.chi > 0.0,
            format!(
                "asymptotic: λ_max(E + Eᵀ) = {:.6} < 0 (E = A11 − A12Υ)",
                -r.chi
            ),
        );
        return Ok((s, None, None));
    };
    let r = theorem1::analyze(
        &a11,
        &a12,
        &dmat(upsilon),
        &dmat(lambda),
        &dmat(gamma),
        *alpha,
        SYMMETRY_TOL,
    )
    .map_err(surf_err)?;
    // The verdict is the library's: the conditions its proof uses (α, χ, η, θ). The symmetry
    // the paper also asks of E, A12Λ, A12Γ is reported, not required: (20) only uses the
    // quadratic forms, i.e. the symmetric parts (smc_surface::theorem1).
    for c in &r.conditions {
        let text = match c.equation {
            "(9)" => format!("(9) 0 < α < 1: α = {}", c.value),
            "(12)" => format!("(12) λ_max(E + Eᵀ) = −χ < 0: χ = {:.6}", c.value),
            _ if c.statement.starts_with("eta") => {
                format!("(13) λ_min(A12 Λ) = η > 0: η = {:.6}", c.value)
            }
            _ => format!("(13) λ_min(A12 Γ) = θ > 0: θ = {:.6}", c.value),
        };
        s.cond(c.pass, text);
    }
    if r.eta <= 0.0 && p > sc.m {
        s.info(format!(
            "    (13) cannot hold for any Λ: A12 Λ is ({p}×{p}) of rank ≤ m = {} < n − m = {p}, so \
             λ_min(A12 Λ) ≤ 0 — a structural limit of this plant (n − m > m), not a tuning problem",
            sc.m
        ));
    }
    for c in &r.symmetry {
        s.info(format!(
            "    {} {} (‖X − Xᵀ‖_F/‖X‖_F = {:.3e}; the paper asks for symmetry, the proof uses only the symmetric part)",
            c.name,
            if c.symmetric { "symmetric" } else { "not symmetric" },
            c.asymmetry
        ));
    }
    let z1_0 = &sc.simulation.initial_state[..p];
    let z1_0_norm = smc_core::norm(z1_0);
    s.info(format!(
        "    γ = (α + 1)/2 = {:.4}, ‖z1(0)‖ = {:.6}",
        0.5 * (alpha + 1.0),
        z1_0_norm
    ));
    let bound = r.finite_time_bound(0.0, z1_0, z1_0_norm).ok();
    match bound {
        Some(t) => s.info(format!(
            "    finite-time bound (24): t_f − t_0 ≤ {t:.6} s after s = 0 is reached"
        )),
        None => {
            s.info("    finite-time bound (24): undefined (it needs η > 0 and χ + 2θ‖z1(0)‖ > 0)")
        }
    }
    Ok((s, Some(r), bound))
}

/// The gain conditions of the chosen law.
fn law_section(
    sc: &Scenario,
    a: &nalgebra::DMatrix<f64>,
    b: &nalgebra::DMatrix<f64>,
) -> Result<Section, ScenarioError> {
    let mut r = Section::new(format!(
        "Gain conditions of the law `{}`",
        sc.controller.law()
    ));
    match &sc.controller {
        ControllerSpec::PaperAsta { gains, .. } => {
            let (k1, k2, k3, delta) = (gains.k1, gains.k2, gains.k3, gains.delta);
            r.cond(
                k1 > 0.0 && k2 > 0.0 && k3 > 0.0 && delta > 0.0,
                format!("Theorem 2: k1 = {k1}, k2 = {k2}, k3 = {k3}, δ = {delta} all > 0 ⇒ V̇2 ≤ −½(k1‖ξ1‖ + k3‖ξ1‖²), eq. (38)"),
            );
            r.info("    (requires Assumption 4, ‖d‖ ≤ κ‖s‖^(1/2), eq. (25), with κ unknown)");
        }
        ControllerSpec::Sta { gains, lipschitz } => match lipschitz {
            Some(l) => {
                let k2 = gains.k2;
                let rep = gains
                    .check(*l)
                    .map_err(|e| sc.source.rejected("controller.lipschitz", e))?;
                r.cond(
                    rep.pass,
                    format!(
                        "Moreno–Osorio: k2 = {k2} > L + 2L²/k1² = {:.6} (L = {l}); k1_min = {:.6}, γ = {:.6}",
                        rep.k2_min, rep.k1_min, rep.gamma
                    ),
                );
            }
            None => r.info("    no `lipschitz` bound given: the Moreno–Osorio condition k2 > L + 2L²/k1² is not checked"),
        },
        ControllerSpec::FirstOrder(p) => {
            let k = p.k;
            r.info(format!("    reaching condition K = {k} ≥ ‖QB* d‖∞ + η needs a bound on d (not known here): not checked"));
        }
        ControllerSpec::Msta { .. } => {
            r.info("    Nagesh–Edwards: V decreases when ‖QB* d‖ ≤ c‖s‖^(1/2) with c < k1 (bound on d not known here): not checked");
        }
        ControllerSpec::ShtesselAsta { .. } => {
            r.info("    Shtessel–Taleb–Plestan: adaptive gains, no a-priori bound needed; not checked");
        }
        ControllerSpec::TsmcLmi { d_bar, decay, .. } => {
            if let Some(p) = build::tsmc_params(sc, a) {
                let model = build::build_model(sc)?;
                match smc_compare::TsmcLmi::new(model, p) {
                    Ok(c) => {
                        let mg = &c.design().margins;
                        r.cond(
                            mg.feasible(),
                            format!(
                                "decay-rate LMI (a = {decay:.6}): λ_max(AX + XAᵀ + BY + YᵀBᵀ + 2aX) = {:.3e} < 0, λ_min(X) = {:.3e} > 0, abscissa(A + BF) = {:.6}",
                                mg.lmi_max_eig, mg.x_min_eig, mg.closed_loop_abscissa
                            ),
                        );
                    }
                    Err(e) => r.cond(false, format!("decay-rate LMI: {e}")),
                }
            }
            r.info(format!("    s stays 0 only while ‖d‖ ≤ d̄ = {d_bar} (an a-priori bound the paper's law does not need): not checked"));
        }
        ControllerSpec::SmcNdo { epsilon, .. } => {
            let p = build::ndo_params(sc, b)?;
            let abscissa = build::ndo_observer_abscissa(sc, &p, b)?;
            r.cond(
                abscissa < 0.0,
                format!("observer error d̃' = −LB d̃ + ḋ: max Re λ(−LB) = {abscissa:.6} < 0"),
            );
            r.info(format!("    switching gain ε = {epsilon} must dominate ‖QB* d̃‖ (observer error): not checked"));
        }
    }
    Ok(r)
}
