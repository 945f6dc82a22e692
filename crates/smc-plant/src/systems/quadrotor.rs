//! Quadrotor attitude dynamics in Z-Y-X Euler angles `η = [φ, θ, ψ]` (roll, pitch, yaw),
//! body torques as inputs (the rigid-body model of S. Bouabdallah, *Design and control of
//! quadrotors with application to autonomous flying*, EPFL thesis 3727, 2007, Ch. 2, without
//! the rotor gyroscopic term):
//!
//! ```text
//! ω = E(η) η̇,   E(η) = [[1, 0, −sθ], [0, cφ, sφ cθ], [0, −sφ, cφ cθ]]   (body rates)
//! J ω̇ = τ − ω × J ω                                                    (Euler's equation)
//! η̈ = W(η) (ω̇ − Ė(η, η̇) η̇),   W(η) = E(η)⁻¹ = [[1, sφ tθ, cφ tθ], [0, cφ, −sφ],
//!                                                  [0, sφ/cθ, cφ/cθ]]
//! ```
//!
//! with `J = diag(Jx, Jy, Jz)`. Regular form (n = 6, m = 3, n − m = 3): `z = [η; η̇]`,
//! `ż1 = z2` (eq. 8a) and
//!
//! ```text
//! ż2 = W(η) (J⁻¹ (−ω × J ω) − Ė η̇) + W(η) J⁻¹ τ,     B2(η) = W(η) J⁻¹
//! ```
//!
//! so the input gain depends on the state. `W(η)` has `1/cos θ` entries: the Euler angles are
//! singular at `θ = ±90°`. The model refuses states with `|cos θ| < min_cos_pitch` (default
//! 0.1, i.e. `|θ| > 84.26°`): [`NominalModel::domain_fault`] reports
//! [`ControllerFault::OutsideModelDomain`] there, and a controller built on the model faults
//! (the simulator stops with the time and the state) instead of applying a meaningless gain.
//!
//! Default inertia: `Jx = Jy = 7.5·10⁻³`, `Jz = 1.3·10⁻² kg·m²` (Bouabdallah's OS4
//! quadrotor).
//!
//! Uncertainty ([`QuadrotorUncertaintyParams`], the truth plant): the true inertia is
//! `J' = diag(J (1 + ε))` with a relative error `ε = [0.2, −0.15, 0.25]` (so the truth
//! `B2(η) = W(η) J'⁻¹` differs from the model's), and a "1 − cosine" gust torque (the discrete
//! gust shape of aircraft load standards) `d(t) = A (1 − cos(2π (t − t0)/T))/2` on
//! `t0 ≤ t ≤ t0 + T`, zero outside, with `A = [0.02, 0.02, 0.01] N·m`, `t0 = 1 s`,
//! `T = 0.5 s`, entering as a body torque with the input: `J' ω̇ = τ + d − ω × J' ω`.

use nalgebra::{U3, U6};
use smc_core::{ControllerFault, Disturbance, ModelDims, NominalModel, PlantInput, Real};

use super::finite;
use crate::{PlantError, UncertainPlant, Uncontrolled};

/// Parameters of the attitude model; `Default`: OS4 inertia, `min_cos_pitch = 0.1`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct QuadrotorParams {
    /// Principal inertias `[Jx, Jy, Jz]` (kg·m², > 0).
    pub inertia: [f64; 3],
    /// The model's domain: `|cos θ| ≥ min_cos_pitch` (in `(0, 1)`).
    pub min_cos_pitch: f64,
    /// Initial state `[φ, θ, ψ, φ̇, θ̇, ψ̇]` (default `[0.5, −0.4, 0.3, 0, 0, 0]`).
    pub z0: [f64; 6],
}

impl Default for QuadrotorParams {
    fn default() -> Self {
        Self {
            inertia: [7.5e-3, 7.5e-3, 1.3e-2],
            min_cos_pitch: 0.1,
            z0: [0.5, -0.4, 0.3, 0.0, 0.0, 0.0],
        }
    }
}

/// The attitude model `ż = [η̇; W(J⁻¹(−ω×Jω) − Ė η̇)] + [0; W J⁻¹] τ` (see the module
/// documentation); also the truth model inside [`QuadrotorPlant`] (with the true inertia).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadrotorModel<T> {
    j: [T; 3],
    min_cos: T,
}

/// The quadrotor truth plant: [`QuadrotorModel`] with the true inertia plus [`GustTorque`].
pub type QuadrotorPlant<T> = UncertainPlant<T, QuadrotorModel<T>, GustTorque<T>>;

impl QuadrotorParams {
    /// Checks the parameters: inertias > 0, `0 < min_cos_pitch < 1`, all finite.
    pub fn validate(&self) -> Result<(), PlantError> {
        let mut all = [0.0; 10];
        all[..3].copy_from_slice(&self.inertia);
        all[3] = self.min_cos_pitch;
        all[4..].copy_from_slice(&self.z0);
        finite("QuadrotorParams", &all)?;
        for (i, name) in ["inertia[0]", "inertia[1]", "inertia[2]"]
            .into_iter()
            .enumerate()
        {
            if !(self.inertia[i] > 0.0) {
                return Err(PlantError::InvalidParameter {
                    name,
                    value: self.inertia[i],
                    reason: "> 0",
                });
            }
        }
        if !(self.min_cos_pitch > 0.0 && self.min_cos_pitch < 1.0) {
            return Err(PlantError::InvalidParameter {
                name: "min_cos_pitch",
                value: self.min_cos_pitch,
                reason: "in (0, 1)",
            });
        }
        Ok(())
    }

    /// The nominal model.
    pub fn model<T: Real>(&self) -> Result<QuadrotorModel<T>, PlantError> {
        self.validate()?;
        Ok(QuadrotorModel {
            j: self.inertia.map(T::lit),
            min_cos: T::lit(self.min_cos_pitch),
        })
    }

    /// The initial state.
    pub fn initial_state<T: Real>(&self) -> [T; 6] {
        self.z0.map(T::lit)
    }

    /// The torque-free body (τ = 0).
    pub fn uncontrolled<T: Real>(&self) -> Result<Uncontrolled<QuadrotorModel<T>>, PlantError> {
        Ok(Uncontrolled::new(self.model()?))
    }

    /// The truth plant: inertia `J (1 + unc.inertia_error)` and the gust torque.
    pub fn truth<T: Real>(
        &self,
        unc: &QuadrotorUncertaintyParams,
    ) -> Result<QuadrotorPlant<T>, PlantError> {
        UncertainPlant::new(
            self.with_inertia_error(unc.inertia_error)?.model()?,
            unc.disturbance()?,
        )
    }

    /// The same body with inertia `J (1 + ε)` (the truth plant's); errors on a non-finite ε.
    pub fn with_inertia_error(&self, eps: [f64; 3]) -> Result<Self, PlantError> {
        finite("QuadrotorUncertaintyParams.inertia_error", &eps)?;
        Ok(Self {
            inertia: [0, 1, 2].map(|i| self.inertia[i] * (1.0 + eps[i])),
            ..*self
        })
    }
}

impl<T: Real> QuadrotorModel<T> {
    /// `W(η) = E(η)⁻¹` (Euler-angle rates from body rates), column-major 3×3; only φ, θ
    /// enter. Meaningful for `cos θ ≠ 0`.
    #[inline]
    pub fn euler_rate_matrix(&self, phi: T, theta: T) -> [T; 9] {
        let (sp, cp) = (phi.sin(), phi.cos());
        let (st, ct) = (theta.sin(), theta.cos());
        let tt = st / ct;
        let (o, l) = (T::zero(), T::one());
        // columns: [1, 0, 0], [sφ tθ, cφ, sφ/cθ], [cφ tθ, −sφ, cφ/cθ]
        [l, o, o, sp * tt, cp, sp / ct, cp * tt, -sp, cp / ct]
    }

    /// `E(η)` (body rates from Euler-angle rates, `ω = E η̇`), column-major 3×3.
    #[inline]
    pub fn body_rate_matrix(&self, phi: T, theta: T) -> [T; 9] {
        let (sp, cp) = (phi.sin(), phi.cos());
        let (st, ct) = (theta.sin(), theta.cos());
        let (o, l) = (T::zero(), T::one());
        // columns: [1, 0, 0], [0, cφ, −sφ], [−sθ, sφ cθ, cφ cθ]
        [l, o, o, o, cp, -sp, -st, sp * ct, cp * ct]
    }

    /// The principal inertias `[Jx, Jy, Jz]`.
    pub fn inertia(&self) -> [T; 3] {
        self.j
    }

    /// Rotational kinetic energy `½ ωᵀ J ω` at `z` (conserved by the torque-free body).
    pub fn kinetic_energy(&self, z: &[T]) -> T {
        let w = self.body_rates(z);
        T::lit(0.5) * (self.j[0] * w[0] * w[0] + self.j[1] * w[1] * w[1] + self.j[2] * w[2] * w[2])
    }

    /// `ω = E(η) η̇`.
    #[inline]
    pub fn body_rates(&self, z: &[T]) -> [T; 3] {
        let e = self.body_rate_matrix(z[0], z[1]);
        let (a, b, c) = (z[3], z[4], z[5]);
        [
            e[0] * a + e[3] * b + e[6] * c,
            e[1] * a + e[4] * b + e[7] * c,
            e[2] * a + e[5] * b + e[8] * c,
        ]
    }
}

impl<T: Real> NominalModel<T> for QuadrotorModel<T> {
    fn state_dim(&self) -> usize {
        6
    }
    fn input_dim(&self) -> usize {
        3
    }
    /// `a(z) = [η̇; W(η) (J⁻¹(−ω × Jω) − Ė(η, η̇) η̇)]`.
    fn drift(&self, _t: T, z: &[T], out: &mut [T]) {
        let (phi, theta) = (z[0], z[1]);
        let (dphi, dtheta, dpsi) = (z[3], z[4], z[5]);
        let (sp, cp) = (phi.sin(), phi.cos());
        let (st, ct) = (theta.sin(), theta.cos());
        let w = self.body_rates(z);
        let j = self.j;
        let jw = [j[0] * w[0], j[1] * w[1], j[2] * w[2]];
        // ω̇ without torque: J⁻¹ (−ω × Jω)
        let wd = [
            -(w[1] * jw[2] - w[2] * jw[1]) / j[0],
            -(w[2] * jw[0] - w[0] * jw[2]) / j[1],
            -(w[0] * jw[1] - w[1] * jw[0]) / j[2],
        ];
        // Ė η̇ = (∂E/∂φ) φ̇ η̇ + (∂E/∂θ) θ̇ η̇
        let edot = [
            -ct * dtheta * dpsi,
            (-sp * dtheta + cp * ct * dpsi) * dphi - sp * st * dtheta * dpsi,
            (-cp * dtheta - sp * ct * dpsi) * dphi - cp * st * dtheta * dpsi,
        ];
        let v = [wd[0] - edot[0], wd[1] - edot[1], wd[2] - edot[2]];
        let wm = self.euler_rate_matrix(phi, theta);
        out[0] = dphi;
        out[1] = dtheta;
        out[2] = dpsi;
        for i in 0..3 {
            out[3 + i] = wm[i] * v[0] + wm[3 + i] * v[1] + wm[6 + i] * v[2];
        }
    }
    /// `B*` at the reference point `η = 0` (`B2 = J⁻¹`).
    fn input_matrix(&self, out: &mut [T]) {
        self.input_matrix_at(T::zero(), &[T::zero(); 6], out)
    }
    /// `B*(η) = [0; W(η) J⁻¹]` (eq. 7 with `B2(η) = W(η) J⁻¹`), column-major 6×3.
    fn input_matrix_at(&self, _t: T, z: &[T], out: &mut [T]) {
        let wm = self.euler_rate_matrix(z[0], z[1]);
        for c in 0..3 {
            for r in 0..3 {
                out[c * 6 + r] = T::zero();
                out[c * 6 + 3 + r] = wm[c * 3 + r] / self.j[c];
            }
        }
    }
    fn constant_input(&self) -> bool {
        false
    }
    /// [`ControllerFault::OutsideModelDomain`] when `|cos θ| < min_cos_pitch` (near the
    /// Euler-angle singularity at `θ = ±90°`, where `W(η)` blows up) or θ is not finite.
    fn domain_fault(&self, _t: T, z: &[T]) -> Option<ControllerFault> {
        let c = z[1].cos().abs();
        if c >= self.min_cos {
            return None;
        }
        Some(ControllerFault::OutsideModelDomain {
            what: "|cos θ| (Euler-angle singularity at θ = ±90°)",
            value: c.to_f64(),
            limit: self.min_cos.to_f64(),
        })
    }
}

impl<T> ModelDims for QuadrotorModel<T> {
    type N = U6;
    type M = U3;
    fn dims(&self) -> (U6, U3) {
        (U6, U3)
    }
}

/// Coefficients of the quadrotor's uncertainty; `Default`: inertia error
/// `[0.2, −0.15, 0.25]`, gust `A = [0.02, 0.02, 0.01] N·m`, `t0 = 1 s`, `T = 0.5 s`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct QuadrotorUncertaintyParams {
    /// Relative inertia error ε: the truth inertia is `J (1 + ε)` (each > −1).
    pub inertia_error: [f64; 3],
    /// Gust torque amplitudes A (N·m).
    pub gust_amplitude: [f64; 3],
    /// Gust onset t0 (s).
    pub gust_start: f64,
    /// Gust duration T (s, > 0).
    pub gust_duration: f64,
}

impl Default for QuadrotorUncertaintyParams {
    fn default() -> Self {
        Self {
            inertia_error: [0.2, -0.15, 0.25],
            gust_amplitude: [0.02, 0.02, 0.01],
            gust_start: 1.0,
            gust_duration: 0.5,
        }
    }
}

impl QuadrotorUncertaintyParams {
    /// Inertia error and gust amplitude times `k` (the gust's timing unchanged).
    pub fn scaled(&self, k: f64) -> Self {
        Self {
            inertia_error: self.inertia_error.map(|x| k * x),
            gust_amplitude: self.gust_amplitude.map(|x| k * x),
            ..*self
        }
    }

    /// The gust torque; errors on non-finite values or `gust_duration ≤ 0`.
    pub fn disturbance<T: Real>(&self) -> Result<GustTorque<T>, PlantError> {
        let mut all = [0.0; 5];
        all[..3].copy_from_slice(&self.gust_amplitude);
        all[3] = self.gust_start;
        all[4] = self.gust_duration;
        finite("QuadrotorUncertaintyParams", &all)?;
        if !(self.gust_duration > 0.0) {
            return Err(PlantError::InvalidParameter {
                name: "gust_duration",
                value: self.gust_duration,
                reason: "> 0",
            });
        }
        Ok(GustTorque {
            amplitude: self.gust_amplitude.map(T::lit),
            start: T::lit(self.gust_start),
            duration: T::lit(self.gust_duration),
        })
    }
}

/// The "1 − cosine" gust torque `d(t) = A (1 − cos(2π (t − t0)/T))/2` on `[t0, t0 + T]`, zero
/// elsewhere (continuous, with a continuous first derivative).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GustTorque<T> {
    /// A (N·m).
    pub amplitude: [T; 3],
    /// t0 (s).
    pub start: T,
    /// T (s).
    pub duration: T,
}

impl<T: Real> Disturbance<T> for GustTorque<T> {
    fn dim(&self) -> usize {
        3
    }
    fn eval(&self, t: T, _z: &[T], _input: PlantInput<'_, T>, d: &mut [T]) {
        let x = (t - self.start) / self.duration;
        let shape = if x >= T::zero() && x <= T::one() {
            T::lit(0.5) * (T::one() - (T::two_pi() * x).cos())
        } else {
            T::zero()
        };
        for i in 0..3 {
            d[i] = self.amplitude[i] * shape;
        }
    }
}

/// The default truth plant (OS4 inertia, default uncertainty).
pub fn default_plant<T: Real>() -> QuadrotorPlant<T> {
    QuadrotorParams::default()
        .truth(&QuadrotorUncertaintyParams::default())
        .expect("default quadrotor parameters are valid")
}
