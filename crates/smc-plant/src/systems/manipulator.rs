//! A planar two-link manipulator in a vertical plane (the textbook model of M. W. Spong,
//! S. Hutchinson and M. Vidyasagar, *Robot Modeling and Control*, Wiley 2006, Section 7.4.2,
//! "planar elbow manipulator"), joint torques as inputs:
//!
//! ```text
//! M(q) q̈ + C(q, q̇) q̇ + g(q) = τ        q = [q1, q2] (rad), τ = [τ1, τ2] (N·m)
//!
//! M(q) = [[p1 + p2 + 2 p3 cos q2,  p2 + p3 cos q2],
//!         [p2 + p3 cos q2,         p2           ]]
//! C(q, q̇) q̇ = [−p3 sin q2 (2 q̇1 q̇2 + q̇2²),  p3 sin q2 q̇1²]
//! g(q) = [g1 cos q1 + g2 cos(q1 + q2),  g2 cos(q1 + q2)]
//!
//! p1 = m1 lc1² + m2 l1² + I1,   p2 = m2 lc2² + I2,   p3 = m2 l1 lc2,
//! g1 = (m1 lc1 + m2 l1) g0,     g2 = m2 lc2 g0
//! ```
//!
//! with link masses `m1, m2`, lengths `l1, l2`, centre-of-mass distances `lc1, lc2` and
//! centroidal inertias `I1, I2`; angles are measured from the horizontal (q1) and from link 1
//! (q2), so `z = 0` is the arm stretched out horizontally, held against gravity.
//!
//! A payload of mass `mp` (a point mass at the tip of link 2) changes link 2's mass, centre of
//! mass and inertia: `m2' = m2 + mp`, `lc2' = (m2 lc2 + mp l2)/m2'`,
//! `I2' = I2 + m2 (lc2 − lc2')² + mp (l2 − lc2')²`.
//!
//! Regular form (n = 4, m = 2, n − m = 2): `z = [q1, q2, q̇1, q̇2]`, `ż1 = z2` (eq. 8a with
//! `A11 = 0`, `A12 = I`) and `ż2 = −M(q)⁻¹ (C q̇ + g) + M(q)⁻¹ τ`, so the input gain
//! `B2(z) = M(q)⁻¹` depends on the state ([`NominalModel::constant_input`] is `false`).
//!
//! Default parameters: two uniform slender rods, `m1 = m2 = 1 kg`, `l1 = l2 = 1 m`,
//! `lc1 = lc2 = 0.5 m`, `I1 = I2 = m l²/12 = 1/12 kg·m²`, `g0 = 9.81 m/s²`, no payload in the
//! design model.
//!
//! Uncertainty ([`ManipulatorUncertaintyParams`], the truth plant): the arm carries an
//! *extra* payload the model does not know (default 0.5 kg, so the truth `B2(z) = M'(q)⁻¹`
//! differs from the model's: an input-gain mismatch) and joint friction
//! `τ_f = b q̇ + f_c tanh(q̇/ε)` (viscous `b = [0.3, 0.2] N·m·s`, Coulomb `f_c = [0.5, 0.3]
//! N·m`, smoothed over `ε = 0.01 rad/s`), entering as the matched torque `d = −τ_f`:
//! `q̈ = M'(q)⁻¹ (τ + d − C'(q, q̇) q̇ − g'(q))`.

use nalgebra::{U2, U4};
use smc_core::{ControllerFault, Disturbance, ModelDims, NominalModel, PlantInput, Real};

use super::finite;
use crate::{PlantError, UncertainPlant, Uncontrolled};

/// Physical parameters of the two-link arm; `Default`: uniform rods of 1 kg and 1 m, no
/// payload (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ManipulatorParams {
    /// Link masses `[m1, m2]` (kg, > 0).
    pub mass: [f64; 2],
    /// Link lengths `[l1, l2]` (m, > 0).
    pub length: [f64; 2],
    /// Centre-of-mass distances `[lc1, lc2]` from the joints (m, in `[0, l]`).
    pub com: [f64; 2],
    /// Centroidal inertias `[I1, I2]` (kg·m², ≥ 0).
    pub inertia: [f64; 2],
    /// Gravitational acceleration g0 (m/s², finite).
    pub gravity: f64,
    /// Payload mass at the tip of link 2 that the model assumes (kg, ≥ 0; default 0).
    pub payload: f64,
    /// Initial state `[q1, q2, q̇1, q̇2]` (default `[1.0, −0.8, 0, 0]`).
    pub z0: [f64; 4],
}

impl Default for ManipulatorParams {
    fn default() -> Self {
        Self {
            mass: [1.0, 1.0],
            length: [1.0, 1.0],
            com: [0.5, 0.5],
            inertia: [1.0 / 12.0, 1.0 / 12.0],
            gravity: 9.81,
            payload: 0.0,
            z0: [1.0, -0.8, 0.0, 0.0],
        }
    }
}

/// The nominal manipulator model `ż = [q̇; −M⁻¹(C q̇ + g)] + [0; M⁻¹] τ` (see the module
/// documentation); also the truth model inside [`ManipulatorPlant`] (with the true payload).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ManipulatorModel<T> {
    p: [T; 3],
    g: [T; 2],
}

/// The manipulator truth plant: [`ManipulatorModel`] with the true payload plus
/// [`JointFriction`].
pub type ManipulatorPlant<T> = UncertainPlant<T, ManipulatorModel<T>, JointFriction<T>>;

impl ManipulatorParams {
    /// Checks the parameters: masses and lengths > 0, `0 ≤ lc ≤ l`, inertias and payload ≥ 0,
    /// every value finite, and `M(q)` positive definite for every q (`p1 p2 > p3²`).
    pub fn validate(&self) -> Result<(), PlantError> {
        let all = [
            self.mass[0],
            self.mass[1],
            self.length[0],
            self.length[1],
            self.com[0],
            self.com[1],
            self.inertia[0],
            self.inertia[1],
            self.gravity,
            self.payload,
            self.z0[0],
            self.z0[1],
            self.z0[2],
            self.z0[3],
        ];
        finite("ManipulatorParams", &all)?;
        let bad = |name: &'static str, value: f64, rule: &'static str| {
            Err(PlantError::InvalidParameter {
                name,
                value,
                reason: rule,
            })
        };
        for (i, name) in [(0, "mass[0]"), (1, "mass[1]")] {
            if !(self.mass[i] > 0.0) {
                return bad(name, self.mass[i], "> 0");
            }
        }
        for (i, name) in [(0, "length[0]"), (1, "length[1]")] {
            if !(self.length[i] > 0.0) {
                return bad(name, self.length[i], "> 0");
            }
        }
        for (i, name) in [(0, "com[0]"), (1, "com[1]")] {
            if !(self.com[i] >= 0.0 && self.com[i] <= self.length[i]) {
                return bad(name, self.com[i], "in [0, length]");
            }
        }
        for (i, name) in [(0, "inertia[0]"), (1, "inertia[1]")] {
            if !(self.inertia[i] >= 0.0) {
                return bad(name, self.inertia[i], ">= 0");
            }
        }
        if !(self.payload >= 0.0) {
            return bad("payload", self.payload, ">= 0");
        }
        let [p1, p2, p3] = self.lumped();
        if !(p1 * p2 - p3 * p3 > 0.0) {
            return bad(
                "inertia",
                p1 * p2 - p3 * p3,
                "p1 p2 − p3² > 0 (M(q) positive definite)",
            );
        }
        Ok(())
    }

    /// Link 2 with the payload: `(m2', lc2', I2')`.
    fn link2(&self) -> (f64, f64, f64) {
        let (m2, lc2, i2, l2, mp) = (
            self.mass[1],
            self.com[1],
            self.inertia[1],
            self.length[1],
            self.payload,
        );
        let me = m2 + mp;
        let lce = (m2 * lc2 + mp * l2) / me;
        let ie = i2 + m2 * (lc2 - lce).powi(2) + mp * (l2 - lce).powi(2);
        (me, lce, ie)
    }

    /// The lumped inertia parameters `[p1, p2, p3]` (payload included).
    pub fn lumped(&self) -> [f64; 3] {
        let (m2, lc2, i2) = self.link2();
        let (m1, l1, lc1, i1) = (self.mass[0], self.length[0], self.com[0], self.inertia[0]);
        [
            m1 * lc1 * lc1 + m2 * l1 * l1 + i1,
            m2 * lc2 * lc2 + i2,
            m2 * l1 * lc2,
        ]
    }

    /// The gravity coefficients `[g1, g2]` (payload included).
    pub fn gravity_coefficients(&self) -> [f64; 2] {
        let (m2, lc2, _) = self.link2();
        [
            (self.mass[0] * self.com[0] + m2 * self.length[0]) * self.gravity,
            m2 * lc2 * self.gravity,
        ]
    }

    /// The same arm carrying `extra` kg more payload.
    pub fn with_extra_payload(&self, extra: f64) -> Self {
        Self {
            payload: self.payload + extra,
            ..*self
        }
    }

    /// The nominal model.
    pub fn model<T: Real>(&self) -> Result<ManipulatorModel<T>, PlantError> {
        self.validate()?;
        Ok(ManipulatorModel {
            p: self.lumped().map(T::lit),
            g: self.gravity_coefficients().map(T::lit),
        })
    }

    /// The initial state.
    pub fn initial_state<T: Real>(&self) -> [T; 4] {
        self.z0.map(T::lit)
    }

    /// The unforced arm (τ = 0, no friction).
    pub fn uncontrolled<T: Real>(&self) -> Result<Uncontrolled<ManipulatorModel<T>>, PlantError> {
        Ok(Uncontrolled::new(self.model()?))
    }

    /// The truth plant: the arm with `unc.extra_payload` more payload (its own `M'(q)`, so its
    /// `B2(z)` differs from the model's) and joint friction.
    pub fn truth<T: Real>(
        &self,
        unc: &ManipulatorUncertaintyParams,
    ) -> Result<ManipulatorPlant<T>, PlantError> {
        let truth = self.with_extra_payload(unc.extra_payload).model()?;
        UncertainPlant::new(truth, unc.disturbance()?)
    }
}

impl<T: Real> ManipulatorModel<T> {
    /// `M(q)` as `[m11, m12, m22]` (symmetric) at `q2`.
    #[inline]
    pub fn mass_matrix(&self, q2: T) -> [T; 3] {
        let [p1, p2, p3] = self.p;
        let c = q2.cos();
        let two = T::lit(2.0);
        [p1 + p2 + two * p3 * c, p2 + p3 * c, p2]
    }

    /// `C(q, q̇) q̇ + g(q)` at `z = [q1, q2, q̇1, q̇2]`.
    #[inline]
    pub fn bias_torque(&self, z: &[T]) -> [T; 2] {
        let (q1, q2, v1, v2) = (z[0], z[1], z[2], z[3]);
        let h = self.p[2] * q2.sin();
        let c12 = (q1 + q2).cos();
        let two = T::lit(2.0);
        [
            -h * (two * v1 * v2 + v2 * v2) + self.g[0] * q1.cos() + self.g[1] * c12,
            h * v1 * v1 + self.g[1] * c12,
        ]
    }

    /// `M(q)⁻¹` as `[i11, i12, i22]` (symmetric; `det M = p1 p2 − p3² cos² q2 > 0`).
    #[inline]
    pub fn inverse_mass_matrix(&self, q2: T) -> [T; 3] {
        let [m11, m12, m22] = self.mass_matrix(q2);
        let det = m11 * m22 - m12 * m12;
        [m22 / det, -m12 / det, m11 / det]
    }

    /// Total mechanical energy `½ q̇ᵀ M(q) q̇ + P(q)`, with the potential
    /// `P = g1 sin q1 + g2 sin(q1 + q2)` (conserved by the unforced frictionless arm).
    pub fn energy(&self, z: &[T]) -> T {
        let [m11, m12, m22] = self.mass_matrix(z[1]);
        let (v1, v2) = (z[2], z[3]);
        let half = T::lit(0.5);
        half * (m11 * v1 * v1 + T::lit(2.0) * m12 * v1 * v2 + m22 * v2 * v2)
            + self.g[0] * z[0].sin()
            + self.g[1] * (z[0] + z[1]).sin()
    }
}

impl<T: Real> NominalModel<T> for ManipulatorModel<T> {
    fn state_dim(&self) -> usize {
        4
    }
    fn input_dim(&self) -> usize {
        2
    }
    /// `a(z) = [q̇1, q̇2, −M(q)⁻¹ (C(q, q̇) q̇ + g(q))]`.
    fn drift(&self, _t: T, z: &[T], out: &mut [T]) {
        let [i11, i12, i22] = self.inverse_mass_matrix(z[1]);
        let [b1, b2] = self.bias_torque(z);
        out[0] = z[2];
        out[1] = z[3];
        out[2] = -(i11 * b1 + i12 * b2);
        out[3] = -(i12 * b1 + i22 * b2);
    }
    /// `B*` at the reference point `z = 0` (`q2 = 0`).
    fn input_matrix(&self, out: &mut [T]) {
        self.input_matrix_at(T::zero(), &[T::zero(); 4], out)
    }
    /// `B*(z) = [0; M(q)⁻¹]` (eq. 7 with `B2(z) = M(q)⁻¹`), column-major 4×2.
    fn input_matrix_at(&self, _t: T, z: &[T], out: &mut [T]) {
        let [i11, i12, i22] = self.inverse_mass_matrix(z[1]);
        let o = T::zero();
        out[..8].copy_from_slice(&[o, o, i11, i12, o, o, i12, i22]);
    }
    fn constant_input(&self) -> bool {
        false
    }
    /// Defined everywhere (`M(q)` is positive definite for every q).
    fn domain_fault(&self, _t: T, _z: &[T]) -> Option<ControllerFault> {
        None
    }
}

impl<T> ModelDims for ManipulatorModel<T> {
    type N = U4;
    type M = U2;
    fn dims(&self) -> (U4, U2) {
        (U4, U2)
    }
}

/// Coefficients of the manipulator's uncertainty; `Default`: 0.5 kg extra payload, viscous
/// friction `[0.3, 0.2]` N·m·s, Coulomb friction `[0.5, 0.3]` N·m smoothed over 0.01 rad/s.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ManipulatorUncertaintyParams {
    /// Payload the truth arm carries beyond the model's (kg, ≥ 0).
    pub extra_payload: f64,
    /// Viscous friction coefficients b (N·m·s, ≥ 0).
    pub viscous: [f64; 2],
    /// Coulomb friction levels f_c (N·m, ≥ 0).
    pub coulomb: [f64; 2],
    /// Velocity ε (rad/s, > 0) over which `tanh(q̇/ε)` smooths the Coulomb term.
    pub smoothing: f64,
}

impl Default for ManipulatorUncertaintyParams {
    fn default() -> Self {
        Self {
            extra_payload: 0.5,
            viscous: [0.3, 0.2],
            coulomb: [0.5, 0.3],
            smoothing: 0.01,
        }
    }
}

impl ManipulatorUncertaintyParams {
    /// Every term (payload and friction) times `k ≥ 0`.
    pub fn scaled(&self, k: f64) -> Self {
        Self {
            extra_payload: k * self.extra_payload,
            viscous: self.viscous.map(|x| k * x),
            coulomb: self.coulomb.map(|x| k * x),
            smoothing: self.smoothing,
        }
    }

    /// The friction torque as a disturbance; errors on non-finite or negative coefficients or
    /// `smoothing ≤ 0`.
    pub fn disturbance<T: Real>(&self) -> Result<JointFriction<T>, PlantError> {
        let all = [
            self.extra_payload,
            self.viscous[0],
            self.viscous[1],
            self.coulomb[0],
            self.coulomb[1],
            self.smoothing,
        ];
        finite("ManipulatorUncertaintyParams", &all)?;
        for (name, value) in [
            ("extra_payload", self.extra_payload),
            ("viscous", self.viscous[0].min(self.viscous[1])),
            ("coulomb", self.coulomb[0].min(self.coulomb[1])),
        ] {
            if value < 0.0 {
                return Err(PlantError::InvalidParameter {
                    name,
                    value,
                    reason: ">= 0",
                });
            }
        }
        if !(self.smoothing > 0.0) {
            return Err(PlantError::InvalidParameter {
                name: "smoothing",
                value: self.smoothing,
                reason: "> 0",
            });
        }
        Ok(JointFriction {
            viscous: self.viscous.map(T::lit),
            coulomb: self.coulomb.map(T::lit),
            smoothing: T::lit(self.smoothing),
        })
    }
}

/// Joint friction as a matched torque: `d_i = −(b_i q̇_i + f_ci tanh(q̇_i/ε))`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointFriction<T> {
    /// b.
    pub viscous: [T; 2],
    /// f_c.
    pub coulomb: [T; 2],
    /// ε.
    pub smoothing: T,
}

impl<T: Real> Disturbance<T> for JointFriction<T> {
    fn dim(&self) -> usize {
        2
    }
    fn eval(&self, _t: T, z: &[T], _input: PlantInput<'_, T>, d: &mut [T]) {
        for i in 0..2 {
            let v = z[2 + i];
            d[i] = -(self.viscous[i] * v + self.coulomb[i] * (v / self.smoothing).tanh());
        }
    }
}

/// The default truth plant (default arm, default uncertainty).
pub fn default_plant<T: Real>() -> ManipulatorPlant<T> {
    ManipulatorParams::default()
        .truth(&ManipulatorUncertaintyParams::default())
        .expect("default manipulator parameters are valid")
}
