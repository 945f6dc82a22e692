//! SMC-NDO — RECONSTRUCTION of Chen, Mei, Jiang (2013), the paper's ref. \[28\].

use crate::{
    check_finite, check_scalar, check_shape, input_matrix, inverse, matvec, paper_duffing_pair,
    paper_lorenz_pair, rate_target, validate_switching, CompareError, MatrixKey, Switching,
};
use nalgebra::DMatrix;
use smc_core::{ControlOutput, Controller, NominalModel, StateLabel};

/// Parameters of [`SmcNdo`] (every one exposed).
#[derive(Clone, Debug, PartialEq)]
pub struct SmcNdoParams {
    /// Surface matrix `Q` (m×n) of `s = Q z`; `Q B*` must be invertible.
    pub surface: DMatrix<f64>,
    /// Linear reaching gain `k ≥ 0`.
    pub k: f64,
    /// Switching gain `ε ≥ 0`; it must dominate `‖Q B* d̃‖`, the observer error, not `‖d‖`.
    pub epsilon: f64,
    /// Switching function.
    pub switching: Switching,
    /// Observer gain `L` (m×n) of `d̂ = p + L z`; `−L B*` must be Hurwitz.
    pub observer_gain: DMatrix<f64>,
    /// Initial estimate `d̂(0)` (length m; empty = zeros).
    pub d_hat0: Vec<f64>,
    /// The sample period for which [`Controller::advance_sampled`] is exact (see [`SmcNdo`]).
    pub sample_period: Option<f64>,
}

impl SmcNdoParams {
    /// `L = ℓ (BᵀB)⁻¹ Bᵀ`, giving `L B = ℓ I`: every error component decays like `e^(−ℓ t)`.
    pub fn scalar_observer_gain(ell: f64, b: &DMatrix<f64>) -> Result<DMatrix<f64>, CompareError> {
        check_scalar("observer rate ℓ", "observer_rate", ell, ell > 0.0, "> 0")?;
        let btb_inv = inverse("BᵀB", MatrixKey::Btb, &(b.transpose() * b))?;
        Ok(btb_inv * b.transpose() * ell)
    }
}

/// SMC-NDO — a **RECONSTRUCTION** of the disturbance-observer-based sliding-mode controller of
/// Chen, Mei & Jiang (Math. Probl. Eng. 2013, 180589; the paper's ref. \[28\]), with the
/// nonlinear disturbance observer of W.-H. Chen (2004):
///
/// * observer `d̂ = p + L z`, `ṗ = −L B (p + L z) − L (a(t,z) + B u)` (i.e. `l(z) = ∂L/∂z = L`
///   constant, `L(z) = L z`), so that `d/dt d̂ = L B (d − d̂)` and the error obeys
///   `d̃̇ = ḋ − L B d̃`; for a constant `d`, `d̃(t) = e^(−L B t) d̃(0)`,
/// * linear surface `s = Q z`,
/// * `u = −(Q B)⁻¹ [Q a(t,z) + k s + ε sw(s)] − d̂`, which gives
///   `ṡ = −k s − ε sw(s) + Q B (d − d̂)`.
///
/// Left out of the original: its RBF network for the continuous uncertainty and the
/// backlash-like hysteresis model (the observer estimates the whole lumped `d`).
///
/// Memory `w = p ∈ R^m` (labels `ndo_p1…`). Sampled-data mode: between samples `ṗ` is linear
/// in `p` with everything else held, `ṗ = −L B p + c`; the exact update is
/// `p⁺ = e^(−LB Ts) p + Γ c` with `Γ = ∫₀^Ts e^(−LB τ) dτ`; because `Γ L B = I − e^(−LB Ts)`,
/// this equals `p⁺ = p + Γ ṗ(sample)`. `Γ` is computed at construction for
/// `sample_period = Some(Ts)`; a call with another `ts` falls back to explicit Euler.
#[derive(Clone, Debug)]
pub struct SmcNdo<M> {
    model: M,
    params: SmcNdoParams,
    n: usize,
    m: usize,
    b: DMatrix<f64>,
    q: DMatrix<f64>,
    qb_inv: DMatrix<f64>,
    l: DMatrix<f64>,
    lb: DMatrix<f64>,
    gamma: Option<(f64, DMatrix<f64>)>,
    d_hat0: Vec<f64>,
    // scratch
    drift: Vec<f64>,
    v_n: Vec<f64>,
    v_m: Vec<f64>,
    v_m2: Vec<f64>,
    d_hat: Vec<f64>,
}

impl<M: NominalModel<f64>> SmcNdo<M> {
    /// Validates the parameters (shapes, `Q B` invertible, `−L B` Hurwitz) and precomputes the
    /// sampled-data matrix `Γ`.
    pub fn new(model: M, params: SmcNdoParams) -> Result<Self, CompareError> {
        let b = input_matrix(&model, "SMC-NDO")?;
        let n = b.nrows();
        let m = b.ncols();
        check_shape("surface Q", &params.surface, m, n)?;
        check_shape("observer gain L", &params.observer_gain, m, n)?;
        check_scalar("k", "k", params.k, params.k >= 0.0, "≥ 0")?;
        check_scalar(
            "epsilon",
            "epsilon",
            params.epsilon,
            params.epsilon >= 0.0,
            "≥ 0",
        )?;
        validate_switching(&params.switching)?;
        let qb_inv = inverse("Q B*", MatrixKey::QB, &(&params.surface * &b))?;
        let lb = &params.observer_gain * &b;
        // Bounded Schur iteration (nalgebra's `complex_eigenvalues` can loop forever on a
        // matrix that is the identity plus rounding). Non-convergence gives a NaN abscissa,
        // which the Hurwitz check below rejects.
        let abscissa = smc_linalg::spectral_abscissa(&(-&lb)).unwrap_or(f64::NAN);
        let hurwitz = abscissa < 0.0; // false for NaN
        if !hurwitz {
            return Err(CompareError::BadMatrix {
                what: "−L B* (observer error dynamics)",
                which: MatrixKey::LB,
                detail: "not Hurwitz: the largest real part of its eigenvalues must be < 0",
                value: abscissa,
            });
        }
        let d_hat0 = if params.d_hat0.is_empty() {
            vec![0.0; m]
        } else if params.d_hat0.len() == m {
            check_finite("d_hat0", &params.d_hat0, m)?;
            params.d_hat0.clone()
        } else {
            return Err(CompareError::DimensionMismatch {
                what: "d_hat0",
                expected_rows: m,
                expected_cols: 1,
                rows: params.d_hat0.len(),
                cols: 1,
            });
        };
        let gamma = match params.sample_period {
            None => None,
            Some(ts) => {
                check_scalar("sample_period", "sample_period", ts, ts > 0.0, "> 0")?;
                // Γ = top-right block of exp([−LB, I; 0, 0] Ts).
                let mut aug = DMatrix::zeros(2 * m, 2 * m);
                aug.view_mut((0, 0), (m, m)).copy_from(&(-&lb * ts));
                aug.view_mut((0, m), (m, m))
                    .copy_from(&(DMatrix::<f64>::identity(m, m) * ts));
                let e = aug.exp();
                Some((ts, e.view((0, m), (m, m)).clone_owned()))
            }
        };
        Ok(Self {
            q: params.surface.clone(),
            l: params.observer_gain.clone(),
            qb_inv,
            lb,
            gamma,
            d_hat0,
            drift: vec![0.0; n],
            v_n: vec![0.0; n],
            v_m: vec![0.0; m],
            v_m2: vec![0.0; m],
            d_hat: vec![0.0; m],
            n,
            m,
            b,
            model,
            params,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &SmcNdoParams {
        &self.params
    }

    /// `L B*` (the observer error decays like `e^(−L B t)`).
    pub fn lb(&self) -> &DMatrix<f64> {
        &self.lb
    }

    /// The sampled-data matrix `Γ = ∫₀^Ts e^(−LB τ) dτ` with its `Ts`, if configured.
    pub fn sampled_gamma(&self) -> Option<(f64, &DMatrix<f64>)> {
        self.gamma.as_ref().map(|(ts, g)| (*ts, g))
    }

    /// The disturbance estimate `d̂ = p + L z` for memory `w = p`.
    pub fn estimate(&self, z: &[f64], w: &[f64], d_hat: &mut [f64]) {
        matvec(&self.l, z, d_hat);
        for i in 0..self.m {
            d_hat[i] += w[i];
        }
    }

    /// The nominal model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// Documented gains for the paper's Duffing–Holmes example (Section IV-A).
    pub fn paper_duffing(model: M) -> Result<Self, CompareError> {
        let (_, b) = paper_duffing_pair();
        let rate = rate_target(7.0);
        Self::new(
            model,
            SmcNdoParams {
                surface: DMatrix::from_row_slice(1, 2, &[rate, 1.0]),
                k: rate,
                epsilon: 1.0,
                switching: Switching::Sign,
                observer_gain: SmcNdoParams::scalar_observer_gain(10.0 * rate, &b)?,
                d_hat0: Vec::new(),
                sample_period: None,
            },
        )
    }

    /// Documented gains for the paper's Lorenz example (Section IV-B).
    pub fn paper_lorenz(model: M) -> Result<Self, CompareError> {
        let (_, b) = paper_lorenz_pair();
        let rate = rate_target(3.0);
        Self::new(
            model,
            SmcNdoParams {
                surface: DMatrix::from_row_slice(2, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0]),
                k: rate,
                epsilon: 1.0,
                switching: Switching::Sign,
                observer_gain: SmcNdoParams::scalar_observer_gain(10.0 * rate, &b)?,
                d_hat0: Vec::new(),
                sample_period: None,
            },
        )
    }
}

impl<M: NominalModel<f64>> Controller<f64> for SmcNdo<M> {
    fn name(&self) -> &'static str {
        "smc-ndo"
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
        // p(0) = d̂(0) − L z(0)
        matvec(&self.l, z0, w0);
        for i in 0..self.m {
            w0[i] = self.d_hat0[i] - w0[i];
        }
    }

    fn compute(&mut self, t: f64, z: &[f64], w: &[f64], out: ControlOutput<'_, f64>) {
        let (n, m) = (self.n, self.m);
        self.model.drift(t, z, &mut self.drift);
        // d̂ = p + L z
        matvec(&self.l, z, &mut self.d_hat);
        for i in 0..m {
            self.d_hat[i] += w[i];
        }
        // s = Q z
        matvec(&self.q, z, out.s);
        // u = −(QB)⁻¹ [Q a + k s + ε sw(s)] − d̂
        matvec(&self.q, &self.drift, &mut self.v_m);
        for i in 0..m {
            let si = out.s[i];
            self.v_m[i] +=
                self.params.k * si + self.params.epsilon * self.params.switching.eval(si);
        }
        matvec(&self.qb_inv, &self.v_m, &mut self.v_m2);
        for i in 0..m {
            out.u[i] = -self.v_m2[i] - self.d_hat[i];
        }
        // ṗ = −L (a + B (u + d̂))
        for i in 0..m {
            self.v_m[i] = out.u[i] + self.d_hat[i];
        }
        matvec(&self.b, &self.v_m, &mut self.v_n);
        for i in 0..n {
            self.v_n[i] += self.drift[i];
        }
        matvec(&self.l, &self.v_n, out.dw);
        for d in out.dw.iter_mut() {
            *d = -*d;
        }
    }

    fn advance_sampled(&self, ts: f64, w: &mut [f64], dw: &[f64]) {
        match &self.gamma {
            Some((t0, g)) if (ts - t0).abs() <= 1e-12 * t0.abs() => {
                // p⁺ = p + Γ ṗ  (exact for the linear part, see the type docs)
                let m = self.m;
                let data = g.as_slice();
                for i in 0..m {
                    let mut acc = 0.0;
                    for j in 0..m {
                        acc += data[j * m + i] * dw[j];
                    }
                    w[i] += acc;
                }
            }
            _ => {
                for (wi, di) in w.iter_mut().zip(dw) {
                    *wi += ts * *di;
                }
            }
        }
    }

    fn memory_label(&self, i: usize) -> StateLabel {
        StateLabel {
            name: "ndo_p",
            index: Some(i + 1),
        }
    }
}
