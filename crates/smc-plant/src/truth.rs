//! Truth models: a nominal model plus a matched uncertainty, `ż = a(t, z) + B* (u + d)`.

use nalgebra::{allocator::Allocator, DefaultAllocator, OMatrix, OVector, U1};
use smc_core::{Disturbance, NominalModel, Plant, PlantInput, Real};

use crate::{error::PlantError, model::ModelDims};

/// The truth model of eq. (5): `ż = a(t, z) + B*(t, z) (u + d(t, z, u, s))`, composed from
/// any model (drift `a` and input matrix `B*`) and any [`Disturbance`].
///
/// A constant `B*` is copied from the model once at construction. A model with
/// [`NominalModel::constant_input`] `= false` (e.g. a [`crate::ControlAffineModel`]) has
/// `B*(t, z)` evaluated at every `rhs` ([`NominalModel::input_matrix_at`]), so a truth model
/// whose input gain differs from the controller's nominal one — a manipulator carrying another
/// payload than the design assumed — makes the input-gain mismatch part of the uncertainty.
/// `rhs` allocates nothing (the disturbance and `B*(t, z)` are evaluated into buffers held
/// here). The disturbance sees the input `(u, s)`: see [`PlantInput`].
#[derive(Clone, Debug)]
pub struct UncertainPlant<T: Real, Mo: ModelDims, D>
where
    DefaultAllocator: Allocator<Mo::N, Mo::M> + Allocator<Mo::M>,
{
    model: Mo,
    dist: D,
    b: OMatrix<T, Mo::N, Mo::M>,
    /// `B* = [0; I]` exactly (both of the paper's examples): `ż2 += u + d`.
    b_unit: bool,
    /// `B*(t, z)` is re-evaluated at every `rhs` (the model's `constant_input()` is `false`).
    b_varying: bool,
    d: OVector<T, Mo::M>,
}

impl<T: Real, Mo: NominalModel<T> + ModelDims, D: Disturbance<T>> UncertainPlant<T, Mo, D>
where
    DefaultAllocator: Allocator<Mo::N, Mo::M> + Allocator<Mo::M>,
{
    /// Composes `model` and `dist`; errors if `dist.dim()` differs from the model's m or the
    /// model's `B*` is not finite.
    pub fn new(model: Mo, dist: D) -> Result<Self, PlantError> {
        if dist.dim() != model.input_dim() {
            return Err(PlantError::DimensionMismatch {
                what: "disturbance length vs model inputs m",
                expected: model.input_dim(),
                got: dist.dim(),
            });
        }
        let plant = Self::from_checked(model, dist);
        crate::error::check_finite("B*", plant.b.as_slice())?;
        Ok(plant)
    }

    /// Composes without the size check (callers guarantee `dist.dim() = m`).
    pub(crate) fn from_checked(model: Mo, dist: D) -> Self {
        let (nd, md) = model.dims();
        let mut b = OMatrix::<T, Mo::N, Mo::M>::zeros_generic(nd, md);
        model.input_matrix(b.as_mut_slice());
        let (n, m) = b.shape();
        let b_varying = !model.constant_input();
        let b_unit = !b_varying
            && m <= n
            && (0..m).all(|j| {
                (0..n).all(|i| b[(i, j)] == if i == n - m + j { T::one() } else { T::zero() })
            });
        Self {
            model,
            dist,
            b,
            b_unit,
            b_varying,
            d: OVector::<T, Mo::M>::zeros_generic(md, U1),
        }
    }

    /// The nominal model.
    pub fn model(&self) -> &Mo {
        &self.model
    }

    /// The disturbance.
    pub fn disturbance(&self) -> &D {
        &self.dist
    }

    /// The disturbance, mutably (e.g. to rescale it between runs).
    pub fn disturbance_mut(&mut self) -> &mut D {
        &mut self.dist
    }

    /// `B*` (n×m) as copied from the model at construction; for a state-dependent model, the
    /// `B*(t, z)` of the latest `rhs` (at construction: the model's reference value).
    pub fn input_matrix(&self) -> &OMatrix<T, Mo::N, Mo::M> {
        &self.b
    }

    /// Splits into model and disturbance.
    pub fn into_parts(self) -> (Mo, D) {
        (self.model, self.dist)
    }

    /// Evaluates the disturbance `d(t, z, u, s)` alone into `d` (length m), e.g. to record it.
    pub fn eval_disturbance(&self, t: T, z: &[T], input: PlantInput<'_, T>, d: &mut [T]) {
        self.dist.eval(t, z, input, d)
    }
}

impl<T: Real, Mo: NominalModel<T> + ModelDims, D: Disturbance<T>> Plant<T>
    for UncertainPlant<T, Mo, D>
where
    DefaultAllocator: Allocator<Mo::N, Mo::M> + Allocator<Mo::M>,
{
    fn state_dim(&self) -> usize {
        self.model.state_dim()
    }

    fn input_dim(&self) -> usize {
        self.model.input_dim()
    }

    /// `ż = a(t, z) + B*(t, z) (u + d(t, z, u, s))` (eq. 5). Requires `input.u.len() = m`.
    ///
    /// Always inlined: once per closed-loop right-hand side, instantiated in the caller's
    /// crate; inlined there, the model's drift and the disturbance become one body with the
    /// loop's (a call per part cost as much as the paper's Lorenz drift).
    #[inline(always)]
    fn rhs(&mut self, t: T, z: &[T], input: PlantInput<'_, T>, dz: &mut [T]) {
        debug_assert_eq!(input.u.len(), self.d.len(), "u must have length m");
        self.model.drift(t, z, dz);
        self.dist.eval(t, z, input, self.d.as_mut_slice());
        // n as a compile-time constant for a `Const` state dimension (the loop unrolls).
        let n = <Mo::N as nalgebra::Dim>::try_to_usize().unwrap_or(dz.len());
        let dz = &mut dz[..n];
        if self.b_unit {
            // for finite values the same as the product below (dz_i + 1·w_j, + 0·w elsewhere)
            let k = n - self.d.len();
            for (j, dzi) in dz[k..].iter_mut().enumerate() {
                *dzi += input.u[j] + self.d[j];
            }
            return;
        }
        // never together with `b_unit`: the paper's `B* = [0; I]` path above is unchanged
        if self.b_varying {
            self.model.input_matrix_at(t, z, self.b.as_mut_slice());
        }
        for j in 0..self.d.len() {
            let w = input.u[j] + self.d[j];
            for (i, dzi) in dz.iter_mut().enumerate() {
                *dzi += self.b[(i, j)] * w;
            }
        }
    }
}

/// The uncontrolled system `ż = a(t, z)` (u = 0, d = 0) of a nominal model as a [`Plant`]
/// that ignores its input: the paper's Figures 1–2 and 8–9.
///
/// `input_dim()` still reports the model's m so that a simulator's size checks pass.
#[derive(Clone, Debug)]
pub struct Uncontrolled<Mo> {
    model: Mo,
}

impl<Mo> Uncontrolled<Mo> {
    /// Wraps a nominal model.
    pub fn new(model: Mo) -> Self {
        Self { model }
    }

    /// The nominal model.
    pub fn model(&self) -> &Mo {
        &self.model
    }
}

impl<T: Real, Mo: NominalModel<T>> Plant<T> for Uncontrolled<Mo> {
    fn state_dim(&self) -> usize {
        self.model.state_dim()
    }

    fn input_dim(&self) -> usize {
        self.model.input_dim()
    }

    /// `ż = a(t, z)`; `input` is ignored.
    fn rhs(&mut self, t: T, z: &[T], _input: PlantInput<'_, T>, dz: &mut [T]) {
        self.model.drift(t, z, dz)
    }
}
