//! Theorem 1's Lyapunov function and its rate bound as code, evaluated on a state.
//!
//! The proof of Theorem 1 takes `V = z1ᵀz1` (eq. 15) on the sliding manifold `s = 0` (eq. 11)
//! and shows the rate bound (20),
//!
//! ```text
//! V̇ = 2 z1ᵀ ż1 ≤ −χ‖z1‖² − 2η‖z1‖^(α+1) − 2θ‖z1‖²‖z1(0)‖,
//! ```
//!
//! from which the finite-time bound (24) follows. This module gives the two sides of (20) on
//! a concrete `(z1, ż1)`:
//!
//! * [`theorem1_v`] — `V` of eq. (15);
//! * [`theorem1_v_dot`] — `V̇ = 2 z1ᵀż1`, the left side of (20), for a given `ż1` (from a
//!   plant, or from the reduced dynamics (14));
//! * (feature `std`) [`Theorem1Report::lyapunov_rate_bound_at`] — the right side of (20) at
//!   a given `z1` (built on [`Theorem1Report::lyapunov_rate_bound`], which takes `‖z1‖`), and
//!   [`Theorem1Report::lyapunov_decrease`] / [`Theorem1Report::lyapunov_decrease_at_state`],
//!   both sides together as a [`Theorem1Decrease`].
//!
//! (20) is a statement about states **on the manifold** `s = 0`: to property-test it on a
//! plant, put the state there first with
//! [`NonlinearSurface::project_to_manifold`](crate::NonlinearSurface::project_to_manifold)
//! (eq. 11) and take `ż` from the plant at that state.
//!
//! The functions on slices are `no_std`; the ones on [`Theorem1Report`] need `std` like the
//! report itself.

use smc_core::Real;

#[cfg(feature = "std")]
use crate::theorem1::Theorem1Report;

/// `V = z1ᵀz1 = ‖z1‖²`, Theorem 1's Lyapunov function, eq. (15).
///
/// ```
/// assert_eq!(smc_surface::theorem1_v(&[3.0, 4.0]), 25.0);
/// ```
#[inline]
pub fn theorem1_v<T: Real>(z1: &[T]) -> T {
    dot(z1, z1)
}

/// `V̇ = 2 z1ᵀż1`, the derivative of eq. (15) along `ż1`: the left side of the rate bound (20).
///
/// `z1_dot` is the rate of the unactuated state (the first `n − m` entries of `ż`). Panics
/// (debug) if the lengths differ; in release the shorter length is used.
///
/// ```
/// // ż1 = −z1 gives V̇ = −2V.
/// assert_eq!(smc_surface::theorem1_v_dot(&[3.0, 4.0], &[-3.0, -4.0]), -50.0);
/// ```
#[inline]
pub fn theorem1_v_dot<T: Real>(z1: &[T], z1_dot: &[T]) -> T {
    debug_assert_eq!(
        z1.len(),
        z1_dot.len(),
        "z1 and z1_dot must have the same length"
    );
    T::lit(2.0) * dot(z1, z1_dot)
}

fn dot<T: Real>(a: &[T], b: &[T]) -> T {
    let mut acc = T::zero();
    for (&x, &y) in a.iter().zip(b) {
        acc += x * y;
    }
    acc
}

/// Both sides of Theorem 1's rate bound (20) at one state: `V` (eq. 15), `V̇ = 2z1ᵀż1` and the
/// bound `−χ‖z1‖² − 2η‖z1‖^(α+1) − 2θ‖z1‖²‖z1(0)‖`. Produced by
/// [`Theorem1Report::lyapunov_decrease`].
#[cfg(feature = "std")]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Theorem1Decrease<T> {
    /// `V = z1ᵀz1`, eq. (15).
    pub v: T,
    /// `V̇ = 2 z1ᵀż1`, the left side of eq. (20).
    pub v_dot: T,
    /// The right side of eq. (20).
    pub bound: T,
}

#[cfg(feature = "std")]
impl<T: Real> Theorem1Decrease<T> {
    /// `bound − V̇`: non-negative exactly when (20) holds at this state.
    pub fn margin(&self) -> T {
        self.bound - self.v_dot
    }

    /// Whether (20) holds up to an absolute tolerance: `V̇ ≤ bound + tol`.
    pub fn holds(&self, tol: T) -> bool {
        self.v_dot <= self.bound + tol
    }
}

#[cfg(feature = "std")]
impl<T: Real> Theorem1Report<T> {
    /// The right side of the rate bound (20) at the state `z1`:
    /// `−χ‖z1‖² − 2η‖z1‖^(α+1) − 2θ‖z1‖²‖z1(0)‖` —
    /// [`Theorem1Report::lyapunov_rate_bound`] at `r = ‖z1‖`.
    pub fn lyapunov_rate_bound_at(&self, z1: &[T], z1_0_norm: T) -> T {
        self.lyapunov_rate_bound(smc_core::norm(z1), z1_0_norm)
    }

    /// Both sides of (20) at `(z1, ż1)` with `‖z1(0)‖ = z1_0_norm`: `V` (eq. 15),
    /// `V̇ = 2z1ᵀż1` ([`theorem1_v_dot`]) and the bound
    /// ([`Theorem1Report::lyapunov_rate_bound_at`]).
    ///
    /// The theorem asserts `V̇ ≤ bound` on the manifold `s = 0` (eq. 11) with ż1 from the
    /// reduced dynamics (14); off the manifold the comparison has no meaning.
    pub fn lyapunov_decrease(&self, z1: &[T], z1_dot: &[T], z1_0_norm: T) -> Theorem1Decrease<T> {
        Theorem1Decrease {
            v: theorem1_v(z1),
            v_dot: theorem1_v_dot(z1, z1_dot),
            bound: self.lyapunov_rate_bound_at(z1, z1_0_norm),
        }
    }

    /// [`Theorem1Report::lyapunov_decrease`] on a full closed-loop state `z` (length n) and its
    /// rate `ż` (from the plant): `z1` and `ż1` are their first `n − m` entries (eq. 5).
    ///
    /// # Panics
    /// If `z` or `zdot` is shorter than `n − m`.
    pub fn lyapunov_decrease_at_state(
        &self,
        z: &[T],
        zdot: &[T],
        z1_0_norm: T,
    ) -> Theorem1Decrease<T> {
        let k = self.n_minus_m;
        self.lyapunov_decrease(&z[..k], &zdot[..k], z1_0_norm)
    }
}
