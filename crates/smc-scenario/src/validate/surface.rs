//! `[surface]`.

use super::V;
use crate::raw::{RawController, RawSurface};
use crate::spec::{JacobianKind, Mat, ScenarioError, SurfaceSpec};

/// `[surface]`, which every law but `tsmc-lmi` needs (that one defines its own).
pub(super) fn surface(
    v: &V<'_>,
    raw: Option<RawSurface>,
    controller: &RawController,
    m: usize,
    p: usize,
) -> Result<SurfaceSpec, ScenarioError> {
    let is_tsmc = matches!(controller, RawController::TsmcLmi { .. });
    let surface = match raw {
        None if is_tsmc => SurfaceSpec::Integral,
        Some(_) if is_tsmc => {
            return Err(v.src.invalid(
                "surface",
                "law = \"tsmc-lmi\" defines its own integral sliding variable s = G z − w (set controller.g): remove [surface]",
            ))
        }
        None => {
            return Err(v.src.invalid(
                "surface",
                "missing table [surface] (required by every law except \"tsmc-lmi\")",
            ))
        }
        Some(s) => validate_surface(v, s, m, p)?,
    };
    if matches!(controller, RawController::SmcNdo { .. })
        && !matches!(surface, SurfaceSpec::Linear { .. })
    {
        return Err(v.src.invalid(
            "surface.kind",
            "law = \"smc-ndo\" uses the linear surface s = Q z: set kind = \"linear\"",
        ));
    }
    Ok(surface)
}

/// `[surface]` for the laws that take one (everything but `tsmc-lmi`); `p = n − m`.
fn validate_surface(
    v: &V<'_>,
    s: RawSurface,
    m: usize,
    p: usize,
) -> Result<SurfaceSpec, ScenarioError> {
    let kind = v.choice(
        "surface.kind",
        s.kind.as_deref().unwrap_or("nonlinear"),
        &["linear", "nonlinear"],
    )?;
    let upsilon = match &s.upsilon {
        Some(u) => v.matrix("surface.upsilon", u, Some(m), Some(p))?,
        None => {
            return Err(v.src.invalid(
                "surface",
                "missing key `upsilon` (m×(n−m) matrix, Q = [Υ I])",
            ))
        }
    };
    Ok(if kind == "linear" {
        for (key, given) in [
            ("surface.lambda", s.lambda.is_some()),
            ("surface.gamma", s.gamma.is_some()),
            ("surface.alpha", s.alpha.is_some()),
            ("surface.jacobian", s.jacobian.is_some()),
        ] {
            if given {
                return Err(v.src.invalid(
                    key,
                    "not used by kind = \"linear\" (remove it or use kind = \"nonlinear\")",
                ));
            }
        }
        SurfaceSpec::Linear { upsilon }
    } else {
        let lambda = match &s.lambda {
            Some(l) => v.matrix("surface.lambda", l, Some(m), Some(p))?,
            None => {
                return Err(v.src.invalid(
                    "surface",
                    "missing key `lambda` (m×(n−m) matrix) for kind = \"nonlinear\"",
                ))
            }
        };
        let gamma = match &s.gamma {
            Some(g) => v.matrix("surface.gamma", g, Some(m), Some(p))?,
            None => Mat {
                rows: m,
                cols: p,
                data: vec![0.0; m * p],
            },
        };
        let alpha = match s.alpha {
            Some(a) => {
                let a = v.finite("surface.alpha", a)?;
                if !(a > 0.0 && a < 1.0) {
                    return Err(v.src.invalid(
                        "surface.alpha",
                        format!("must lie in the open interval (0, 1), got {a}"),
                    ));
                }
                a
            }
            None => {
                return Err(v.src.invalid(
                    "surface",
                    "missing key `alpha` (0 < α < 1) for kind = \"nonlinear\"",
                ))
            }
        };
        let jacobian = match v.choice(
            "surface.jacobian",
            s.jacobian.as_deref().unwrap_or("exact"),
            &["exact", "paper"],
        )? {
            "paper" => JacobianKind::Paper,
            _ => JacobianKind::Exact,
        };
        SurfaceSpec::Nonlinear {
            upsilon,
            lambda,
            gamma,
            alpha,
            jacobian,
        }
    })
}
