//! The switching function `ψ` of first-order reaching laws, shared by every crate of the
//! workspace (the classical laws of `smc-control`, the comparison methods of `smc-compare`).

use core::fmt;

use crate::{sat, sgn, Real};

/// The switching function `ψ` of a reaching term `K ψ(s)`, applied component-wise.
///
/// Parameters are plain `f64` data (validated by [`Switching::validate`]); evaluation is generic
/// over [`Real`].
///
/// With the `serde` feature the variants are spelled in kebab-case and externally tagged:
/// `"sign"`, `{"saturation": {"phi": 0.1}}` (alias `"sat"`, `"boundary-layer"`),
/// `{"tanh": {"phi": 0.1}}`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(rename_all = "kebab-case", deny_unknown_fields)
)]
pub enum Switching {
    /// `ψ(s_i) = sgn(s_i)` with `sgn(0) = 0` ([`crate::sgn`]).
    Sign,
    /// Boundary layer of width `φ > 0`: `ψ(s_i) = sat(s_i/φ)` ([`crate::sat`]).
    #[cfg_attr(feature = "serde", serde(alias = "sat", alias = "boundary-layer"))]
    Saturation {
        /// Boundary-layer width φ.
        phi: f64,
    },
    /// `ψ(s_i) = tanh(s_i/φ)`, `φ > 0`.
    Tanh {
        /// Width φ of the smooth switching region.
        phi: f64,
    },
}

/// A [`Switching`] parameter outside its admissible range, as reported by
/// [`Switching::validate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InvalidSwitching {
    /// The field name of the offending parameter (`"phi"`).
    pub param: &'static str,
    /// Its value.
    pub value: f64,
    /// The condition it violates, in words.
    pub requirement: &'static str,
}

impl fmt::Display for InvalidSwitching {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "switching parameter `{}` = {} is invalid: it must be {}",
            self.param, self.value, self.requirement
        )
    }
}

impl core::error::Error for InvalidSwitching {}

impl Switching {
    /// The width `φ` of the boundary layer or the `tanh` region; `None` for [`Switching::Sign`].
    pub fn width(&self) -> Option<f64> {
        match *self {
            Switching::Sign => None,
            Switching::Saturation { phi } | Switching::Tanh { phi } => Some(phi),
        }
    }

    /// Checks the parameters: `φ` finite and `> 0` for the boundary layer and `tanh`.
    ///
    /// # Errors
    /// [`InvalidSwitching`] naming the parameter (`param = "phi"`) and its value.
    pub fn validate(&self) -> Result<(), InvalidSwitching> {
        match self.width() {
            Some(phi) if !(phi.is_finite() && phi > 0.0) => Err(InvalidSwitching {
                param: "phi",
                value: phi,
                requirement: "finite and > 0",
            }),
            _ => Ok(()),
        }
    }

    /// `ψ(s)` for one component, with the width converted from the stored `f64`.
    #[inline]
    pub fn eval<T: Real>(&self, s: T) -> T {
        match *self {
            Switching::Sign => sgn(s),
            Switching::Saturation { phi } | Switching::Tanh { phi } => {
                self.eval_with_width(s, T::lit(phi))
            }
        }
    }

    /// `ψ(s)` for one component with the width `φ` already in `T` (hot paths convert it once at
    /// construction); `phi` is ignored by [`Switching::Sign`].
    #[inline(always)]
    pub fn eval_with_width<T: Real>(&self, s: T, phi: T) -> T {
        match *self {
            Switching::Sign => sgn(s),
            Switching::Saturation { .. } => sat(s, phi),
            Switching::Tanh { .. } => (s / phi).tanh(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eval_and_validate() {
        assert_eq!(Switching::Sign.eval(0.0f64), 0.0);
        assert_eq!(Switching::Sign.eval(-3.0f32), -1.0);
        assert_eq!(Switching::Saturation { phi: 2.0 }.eval(1.0f64), 0.5);
        assert_eq!(Switching::Saturation { phi: 2.0 }.eval(5.0f64), 1.0);
        assert_eq!(Switching::Tanh { phi: 2.0 }.eval(1.0f64), 0.5f64.tanh());
        assert!(Switching::Sign.validate().is_ok());
        let e = Switching::Tanh { phi: -1.0 }.validate().unwrap_err();
        assert_eq!(e.param, "phi");
        assert_eq!(e.value, -1.0);
        assert!(Switching::Saturation { phi: f64::NAN }.validate().is_err());
    }
}
