//! TSMC-LMI — RECONSTRUCTION of Mobayen, Majd, Sojoodi (2012), the paper's ref. \[22\].

use crate::{
    check_scalar, check_shape, input_matrix, inverse, matvec, paper_duffing_pair,
    paper_lorenz_pair, rate_target, validate_switching, CompareError, MatrixKey, Switching,
};
use nalgebra::DMatrix;
use smc_core::{sig, ControlOutput, Controller, NominalModel, StateLabel};
use smc_lmi::{DecayRateLmi, StateFeedbackDesign};

/// Parameters of [`TsmcLmi`] (every one exposed).
#[derive(Clone, Debug, PartialEq)]
pub struct TsmcLmiParams {
    /// `A*`, the linear part of the nominal drift used in the LMI (n×n).
    pub a_lin: DMatrix<f64>,
    /// Decay rate `a ≥ 0` of the LMI `A X + X Aᵀ + B Y + Yᵀ Bᵀ + 2a X ≺ 0`.
    pub decay: f64,
    /// Riccati weights `(Q, R)` of the pure-Rust LMI path (default `I`, `I`).
    pub riccati_weights: Option<(DMatrix<f64>, DMatrix<f64>)>,
    /// CNF amplitude `β ≥ 0` in `ρ(y) = −β e^(−γ_ρ ‖y‖)`.
    pub cnf_beta: f64,
    /// CNF decay `γ_ρ > 0`.
    pub cnf_gamma: f64,
    /// Output matrix `C` (p×n), `y = C x`; the CNF term grows as `y → 0` (the target).
    pub output: DMatrix<f64>,
    /// Surface matrix `G` (m×n), `GB` invertible; `None` = `(BᵀB)⁻¹Bᵀ` (so `GB = I`).
    pub g: Option<DMatrix<f64>>,
    /// Linear reaching gain `k1 ≥ 0`.
    pub k1: f64,
    /// Power-rate reaching gain `k2 ≥ 0`.
    pub k2: f64,
    /// Power `0 < γ_t < 1` of `sig^(γ_t)(s)`.
    pub power: f64,
    /// The disturbance bound `d̄ ≥ ‖d‖` the method requires.
    pub d_bar: f64,
    /// Extra switching gain `η > 0`.
    pub eta: f64,
    /// Switching function.
    pub switching: Switching,
}

/// TSMC-LMI — a **RECONSTRUCTION** of the LMI-based composite-nonlinear-feedback terminal
/// sliding-mode controller of Mobayen, Majd & Sojoodi (Math. Comput. Simul. 85, 2012; the
/// paper's ref. \[22\]). The original's equations were not available here; the structure follows
/// its title and abstract and the CNF/integral-sliding literature by the same authors:
///
/// * nominal cancellation `u_f = −B⁺ (a(t,x) − A x)` (the known matched nonlinearity
///   `B* f` of eq. (5); `B⁺ = (BᵀB)⁻¹Bᵀ`),
/// * linear part `u_L = F x` with `F = Y X⁻¹` from the decay-rate LMI (`P = X⁻¹`),
/// * CNF part `u_N = ρ(y) Bᵀ P x`, `ρ(y) = −β e^(−γ_ρ ‖C x‖) ≤ 0`, which only adds damping:
///   `d/dt xᵀPx = xᵀ((A+BF)ᵀP + P(A+BF))x + 2ρ ‖BᵀPx‖² ≤ −2a xᵀPx`,
/// * integral sliding variable `s = G x − w`, `ẇ = G (A x + B (u_L + u_N))`, `w(0) = G x(0)`
///   so `s(0) = 0` (no reaching phase), hence `ṡ = G B (u_s + d)`,
/// * finite-time reaching law
///   `u_s = −(GB)⁻¹ [k1 s + k2 sig^(γ_t)(s) + (‖GB‖ d̄ + η) sw(s)]` (componentwise `sw`),
///   which keeps `s = 0` whenever `‖d‖ ≤ d̄` (the bound the paper criticises as required).
///
/// `u = u_f + u_L + u_N + u_s`. Memory `w ∈ R^m` (labels `tsmc_w1…`).
#[derive(Clone, Debug)]
pub struct TsmcLmi<M> {
    model: M,
    params: TsmcLmiParams,
    design: StateFeedbackDesign,
    n: usize,
    m: usize,
    a_lin: DMatrix<f64>,
    b: DMatrix<f64>,
    b_pinv: DMatrix<f64>,
    f: DMatrix<f64>,
    btp: DMatrix<f64>,
    g: DMatrix<f64>,
    gb: DMatrix<f64>,
    gb_inv: DMatrix<f64>,
    gb_norm: f64,
    // scratch
    drift: Vec<f64>,
    ax: Vec<f64>,
    v_n: Vec<f64>,
    v_m: Vec<f64>,
    v_m2: Vec<f64>,
    y: Vec<f64>,
    s: Vec<f64>,
}

impl<M: NominalModel<f64>> TsmcLmi<M> {
    /// Validates the parameters and solves the LMI by the pure-Rust Riccati path
    /// ([`DecayRateLmi::solve_riccati`]).
    pub fn new(model: M, params: TsmcLmiParams) -> Result<Self, CompareError> {
        let b = input_matrix(&model, "TSMC-LMI")?;
        let n = b.nrows();
        check_shape("A* (a_lin)", &params.a_lin, n, n)?;
        let lmi = DecayRateLmi::new(params.a_lin.clone(), b.clone(), params.decay)?;
        let design = match &params.riccati_weights {
            Some((q, r)) => lmi.solve_riccati(q, r)?,
            None => lmi.solve_riccati_identity()?,
        };
        Self::with_design(model, params, design)
    }

    /// As [`TsmcLmi::new`] with a design computed elsewhere (e.g. `DecayRateLmi::solve_sdp`).
    /// The design's margins are re-verified against `(A*, B*, a)`.
    pub fn with_design(
        model: M,
        params: TsmcLmiParams,
        design: StateFeedbackDesign,
    ) -> Result<Self, CompareError> {
        let b = input_matrix(&model, "TSMC-LMI")?;
        let n = b.nrows();
        let m = b.ncols();
        check_shape("A* (a_lin)", &params.a_lin, n, n)?;
        let lmi = DecayRateLmi::new(params.a_lin.clone(), b.clone(), params.decay)?;
        let margins = lmi.verify(&design.x, &design.y)?;
        if !margins.feasible() {
            return Err(CompareError::Lmi(smc_lmi::LmiError::PointNotFeasible {
                lmi_max_eig: margins.lmi_max_eig,
                x_min_eig: margins.x_min_eig,
            }));
        }
        check_shape("F", &design.f, m, n)?;
        check_shape("P", &design.p, n, n)?;
        check_scalar(
            "cnf_beta",
            "cnf_beta",
            params.cnf_beta,
            params.cnf_beta >= 0.0,
            "≥ 0",
        )?;
        check_scalar(
            "cnf_gamma",
            "cnf_gamma",
            params.cnf_gamma,
            params.cnf_gamma > 0.0,
            "> 0",
        )?;
        if params.output.ncols() != n {
            return Err(CompareError::DimensionMismatch {
                what: "output matrix C",
                expected_rows: params.output.nrows(),
                expected_cols: n,
                rows: params.output.nrows(),
                cols: params.output.ncols(),
            });
        }
        check_shape("output matrix C", &params.output, params.output.nrows(), n)?;
        check_scalar("k1", "k1", params.k1, params.k1 >= 0.0, "≥ 0")?;
        check_scalar("k2", "k2", params.k2, params.k2 >= 0.0, "≥ 0")?;
        check_scalar(
            "power γ_t",
            "power",
            params.power,
            params.power > 0.0 && params.power < 1.0,
            "0 < γ_t < 1",
        )?;
        check_scalar("d_bar", "d_bar", params.d_bar, params.d_bar >= 0.0, "≥ 0")?;
        check_scalar("eta", "eta", params.eta, params.eta > 0.0, "> 0")?;
        validate_switching(&params.switching)?;
        let btb_inv = inverse("BᵀB", MatrixKey::Btb, &(b.transpose() * &b))?;
        let b_pinv = &btb_inv * b.transpose();
        let g = match &params.g {
            Some(g) => {
                check_shape("G", g, m, n)?;
                g.clone()
            }
            None => b_pinv.clone(),
        };
        let gb = &g * &b;
        let gb_inv = inverse("G B", MatrixKey::GB, &gb)?;
        let gb_norm = gb.singular_values().max();
        let btp = b.transpose() * &design.p;
        let p_out = params.output.nrows();
        Ok(Self {
            a_lin: params.a_lin.clone(),
            f: design.f.clone(),
            n,
            m,
            b,
            b_pinv,
            btp,
            g,
            gb,
            gb_inv,
            gb_norm,
            drift: vec![0.0; n],
            ax: vec![0.0; n],
            v_n: vec![0.0; n],
            v_m: vec![0.0; m],
            v_m2: vec![0.0; m],
            y: vec![0.0; p_out],
            s: vec![0.0; m],
            model,
            params,
            design,
        })
    }

    /// The LMI design (X, Y, P, F and its margins).
    pub fn design(&self) -> &StateFeedbackDesign {
        &self.design
    }

    /// The parameters.
    pub fn params(&self) -> &TsmcLmiParams {
        &self.params
    }

    /// `G B`.
    pub fn gb(&self) -> &DMatrix<f64> {
        &self.gb
    }

    /// The nominal model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// Documented gains for the paper's Duffing–Holmes example (Section IV-A); see
    /// `docs/notes/smc-compare.md` for the design rule behind each number.
    pub fn paper_duffing(model: M) -> Result<Self, CompareError> {
        let (a, _) = paper_duffing_pair();
        let rate = rate_target(7.0);
        Self::new(
            model,
            TsmcLmiParams {
                a_lin: a,
                decay: rate,
                riccati_weights: None,
                cnf_beta: 1.0,
                cnf_gamma: 1.0,
                output: DMatrix::identity(2, 2),
                g: None,
                k1: rate,
                k2: 1.0,
                power: 0.5,
                d_bar: 30.0,
                eta: 0.1,
                switching: Switching::Sign,
            },
        )
    }

    /// Documented gains for the paper's Lorenz example (Section IV-B).
    pub fn paper_lorenz(model: M) -> Result<Self, CompareError> {
        let (a, _) = paper_lorenz_pair();
        let rate = rate_target(3.0);
        Self::new(
            model,
            TsmcLmiParams {
                a_lin: a,
                decay: rate,
                riccati_weights: None,
                cnf_beta: 1.0,
                cnf_gamma: 1.0,
                output: DMatrix::identity(3, 3),
                g: None,
                k1: rate,
                k2: 1.0,
                power: 0.5,
                d_bar: 50.0,
                eta: 0.1,
                switching: Switching::Sign,
            },
        )
    }
}

impl<M: NominalModel<f64>> Controller<f64> for TsmcLmi<M> {
    fn name(&self) -> &'static str {
        "tsmc-lmi"
    }

    fn state_dim(&self) -> usize {
        self.n
    }

    fn input_dim(&self) -> usize {
        self.m
    }

    fn memory_dim(&self) -> usize {
        self.m
    }

    fn init_memory(&self, _t0: f64, z0: &[f64], w0: &mut [f64]) {
        // w(0) = G x(0) ⇒ s(0) = 0.
        matvec(&self.g, z0, w0);
    }

    fn compute(&mut self, t: f64, z: &[f64], w: &[f64], out: ControlOutput<'_, f64>) {
        let (n, m) = (self.n, self.m);
        // u_f = −B⁺ (a(t,x) − A x)
        self.model.drift(t, z, &mut self.drift);
        matvec(&self.a_lin, z, &mut self.ax);
        for i in 0..n {
            self.v_n[i] = self.drift[i] - self.ax[i];
        }
        matvec(&self.b_pinv, &self.v_n, &mut self.v_m);
        for i in 0..m {
            out.u[i] = -self.v_m[i];
        }
        // u_L + u_N = F x + ρ(y) Bᵀ P x, accumulated in v_m2
        matvec(&self.params.output, z, &mut self.y);
        let rho = -self.params.cnf_beta * (-self.params.cnf_gamma * smc_core::norm(&self.y)).exp();
        matvec(&self.f, z, &mut self.v_m2);
        matvec(&self.btp, z, &mut self.v_m);
        for i in 0..m {
            self.v_m2[i] += rho * self.v_m[i];
            out.u[i] += self.v_m2[i];
        }
        // ẇ = G (A x + B (u_L + u_N))
        matvec(&self.b, &self.v_m2, &mut self.v_n);
        for i in 0..n {
            self.v_n[i] += self.ax[i];
        }
        matvec(&self.g, &self.v_n, out.dw);
        // s = G x − w
        matvec(&self.g, z, &mut self.s);
        for i in 0..m {
            self.s[i] -= w[i];
            out.s[i] = self.s[i];
        }
        // u_s = −(GB)⁻¹ [k1 s + k2 sig^γ(s) + (‖GB‖ d̄ + η) sw(s)]
        let sw_gain = self.gb_norm * self.params.d_bar + self.params.eta;
        for i in 0..m {
            let si = self.s[i];
            self.v_m[i] = self.params.k1 * si
                + self.params.k2 * sig(si, self.params.power)
                + sw_gain * self.params.switching.eval(si);
        }
        matvec(&self.gb_inv, &self.v_m, &mut self.v_m2);
        for i in 0..m {
            out.u[i] -= self.v_m2[i];
        }
    }

    fn memory_label(&self, i: usize) -> StateLabel {
        StateLabel {
            name: "tsmc_w",
            index: Some(i + 1),
        }
    }
}
