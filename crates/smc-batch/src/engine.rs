//! The driver: lane groups, run-time width dispatch, `smc_sim::Simulation`'s continuous loop
//! (output grid, step clipping, time snapping, fault checks) per group.

use std::time::Instant;

use pulp::{Arch, Simd, WithSimd};
use smc_sim::{RunCounters, SimOptions, ValidOptions};

use crate::kernel::{Ctl, DuffingLanes, LanePlant, LorenzLanes, Pow, TimeScale, Y};
use crate::lane::L;
use crate::metrics::Acc;
use crate::{
    BatchError, Design, Horizon, LaneFault, LaneMath, LaneResult, LaneStatus, PlantParams,
    Trajectory, Uncertainty,
};

/// The lane-group width [`run`] uses on this host: 8 where the vector unit holds 4 f64
/// (AVX2: two registers per value, two independent chains per instruction stream), else 4
/// (SSE2 on any x86-64, NEON on aarch64: two registers of 2). Decided at run time.
pub fn lane_width() -> usize {
    struct Q;
    impl WithSimd for Q {
        type Output = usize;
        #[inline(always)]
        fn with_simd<S: Simd>(self, _: S) -> usize {
            auto_width::<S>()
        }
    }
    Arch::new().dispatch(Q)
}

fn auto_width<S: Simd>() -> usize {
    if S::F64_LANES >= 4 {
        2 * S::F64_LANES.min(4)
    } else {
        4
    }
}

/// Runs every trajectory of `trajs` under `design` over `horizon`, in lane groups of
/// [`lane_width`]; results in the order of `trajs`.
///
/// # Errors
/// [`BatchError`] when the design, a trajectory or the horizon is outside what the engine
/// covers (see the crate docs); per-trajectory problems of the initial state are not errors
/// but [`LaneFault::Setup`] results.
pub fn run(
    design: &Design,
    trajs: &[Trajectory],
    horizon: &Horizon,
) -> Result<Vec<LaneResult>, BatchError> {
    run_with_width(design, trajs, horizon, None)
}

/// [`run`] with a chosen group width (2, 4, 8 or 16; `None`: [`lane_width`]). Every width gives
/// the same bits; the width changes only the speed (for benchmarks).
///
/// # Errors
/// As [`run`], and for another width.
pub fn run_with_width(
    design: &Design,
    trajs: &[Trajectory],
    horizon: &Horizon,
    width: Option<usize>,
) -> Result<Vec<LaneResult>, BatchError> {
    run_with(design, trajs, horizon, width, LaneMath::Libm)
}

/// [`run_with_width`] with a choice of how the per-lane `sin` and `cos` are evaluated
/// ([`LaneMath`]). Every width gives the same bits for a given `math`.
///
/// # Errors
/// As [`run_with_width`].
pub fn run_with(
    design: &Design,
    trajs: &[Trajectory],
    horizon: &Horizon,
    width: Option<usize>,
    math: LaneMath,
) -> Result<Vec<LaneResult>, BatchError> {
    if let Some(w) = width {
        if ![2, 4, 8, 16].contains(&w) {
            return Err(BatchError::Unsupported(format!(
                "group width {w} (2, 4, 8 or 16)"
            )));
        }
    }
    let prep = Prepared::new(design, trajs, horizon, math)?;
    Ok(Arch::new().dispatch(Job { p: &prep, width }))
}

/// Checked inputs.
struct Prepared<'a> {
    design: &'a Design,
    trajs: &'a [Trajectory],
    horizon: &'a Horizon,
    vo: ValidOptions,
    pow: Pow,
    eps_factor: f64,
    math: LaneMath,
}

fn unsupported<T>(msg: impl Into<String>) -> Result<T, BatchError> {
    Err(BatchError::Unsupported(msg.into()))
}

impl<'a> Prepared<'a> {
    fn new(
        design: &'a Design,
        trajs: &'a [Trajectory],
        horizon: &'a Horizon,
        math: LaneMath,
    ) -> Result<Self, BatchError> {
        let (n, m) = design.nominal.dims();
        let sp = &design.surface;
        if sp.upsilon.len() != m || sp.lambda.len() != m || sp.gamma.len() != m {
            return unsupported(format!(
                "surface: Υ, Λ, Γ must have m = {m} entries (n − m = 1)"
            ));
        }
        if !(sp.alpha > 0.0 && sp.alpha < 1.0) {
            return unsupported(format!("surface: α = {} outside (0, 1)", sp.alpha));
        }
        if !(sp.epsilon.is_finite() && sp.epsilon > 0.0) {
            return unsupported(format!("surface: ε = {} must be > 0", sp.epsilon));
        }
        if let Some(q) = &design.law.qb_inverse {
            if q.len() != m * m {
                return unsupported(format!("(QB*)⁻¹ must have m² = {} entries", m * m));
            }
        }
        for (i, t) in trajs.iter().enumerate() {
            if std::mem::discriminant(&t.truth) != std::mem::discriminant(&design.nominal) {
                return unsupported(format!("trajectory {i}: truth plant of another system"));
            }
            if t.z0.len() != n {
                return unsupported(format!(
                    "trajectory {i}: z0 has {} entries, n = {n}",
                    t.z0.len()
                ));
            }
            let ok = matches!(
                (&design.nominal, &t.uncertainty),
                (_, Uncertainty::None)
                    | (PlantParams::Lorenz(_), Uncertainty::Lorenz(_))
                    | (PlantParams::Duffing(_), Uncertainty::Duffing(_))
            );
            if !ok {
                return unsupported(format!("trajectory {i}: uncertainty of another system"));
            }
        }
        let mut so = SimOptions::new(horizon.t0, horizon.t_final, horizon.dt_out);
        so.divergence_bound = horizon.divergence_bound;
        so.reach_eps = horizon.reach_eps;
        let vo = so
            .validate()
            .map_err(|e| BatchError::Horizon(e.to_string()))?;
        if !(horizon.h.is_finite() && horizon.h > 0.0) {
            return Err(BatchError::Horizon(format!(
                "RK4 step h = {} must be finite and > 0",
                horizon.h
            )));
        }
        Ok(Self {
            design,
            trajs,
            horizon,
            vo,
            pow: Pow::new(sp.alpha),
            eps_factor: sp.epsilon.powf(sp.alpha - 1.0),
            math,
        })
    }

    /// The controller of a group (lanes `idx`; padding lanes repeat the first).
    fn ctl<const W: usize, const M: usize>(&self, idx: &[usize; W]) -> Ctl<W, M> {
        let sp = &self.design.surface;
        let lp = &self.design.law;
        let (g, sg) = (&lp.gains, &lp.safeguards);
        let mut lin0 = [L::splat(0.0); M];
        for i in 0..M {
            for (l, &k) in idx.iter().enumerate() {
                let c = self.trajs[k].z1_initial_norm;
                lin0[i].0[l] = sp.upsilon[i] + c * sp.gamma[i];
            }
        }
        let qb_inv = lp.qb_inverse.as_ref().map(|q| {
            let mut a = [[0.0; M]; M];
            for i in 0..M {
                for j in 0..M {
                    a[i][j] = q[i * M + j];
                }
            }
            a
        });
        Ctl {
            lin0,
            lam: core::array::from_fn(|i| sp.lambda[i]),
            alpha: sp.alpha,
            pow: self.pow,
            eps: sp.epsilon,
            eps_factor: self.eps_factor,
            paper_form: matches!(sp.jacobian, smc_surface::JacobianForm::Paper),
            k1: g.k1,
            k2: g.k2,
            k3: g.k3,
            two_delta: 2.0 * g.delta,
            qbn: lp.qb_norm,
            plain: sg.dead_zone == 0.0 && sg.leakage == 0.0,
            dead_zone: sg.dead_zone,
            leakage: sg.leakage,
            leak_target: sg.leakage_target.unwrap_or(g.kappa_hat0),
            kappa_max: sg.kappa_max,
            qb_inv,
        }
    }

    fn time_scale<const W: usize>(&self, idx: &[usize; W]) -> TimeScale<W> {
        TimeScale::of(idx.map(|k| self.trajs[k].time_scale.unwrap_or(1.0)))
    }

    fn lorenz<const W: usize>(&self, idx: &[usize; W]) -> Result<LorenzLanes<W>, BatchError> {
        let PlantParams::Lorenz(nom) = self.design.nominal else {
            return unsupported("not Lorenz");
        };
        let tru: [[f64; 3]; W] = idx.map(|k| match self.trajs[k].truth {
            PlantParams::Lorenz(p) => p,
            PlantParams::Duffing(_) => nom,
        });
        let same_model = tru
            .iter()
            .all(|p| p.iter().zip(&nom).all(|(a, b)| a.to_bits() == b.to_bits()));
        let uncs: [Uncertainty; W] = idx.map(|k| self.trajs[k].uncertainty);
        let unc = match uncs[0] {
            Uncertainty::None => {
                if uncs.iter().any(|u| *u != Uncertainty::None) {
                    return unsupported("a group mixes trajectories with and without uncertainty");
                }
                None
            }
            Uncertainty::Lorenz(u0) => {
                let mut scale = L::splat(0.0);
                let mut g = [[L::splat(0.0); 2]; 2];
                for (l, u) in uncs.iter().enumerate() {
                    let Uncertainty::Lorenz(u) = u else {
                        return unsupported(
                            "a group mixes trajectories with and without uncertainty",
                        );
                    };
                    if u.s_power.to_bits() != u0.s_power.to_bits() {
                        return unsupported("the ‖s‖ power p of the Lorenz uncertainty differs between trajectories");
                    }
                    scale.0[l] = u.scale;
                    for i in 0..2 {
                        for j in 0..2 {
                            g[i][j].0[l] = u.input_gain[i][j];
                        }
                    }
                }
                Some((u0.s_power, scale, g))
            }
            Uncertainty::Duffing(_) => return unsupported("Duffing uncertainty on Lorenz"),
        };
        Ok(LorenzLanes {
            nom,
            tru: core::array::from_fn(|i| L(tru.map(|p| p[i]))),
            same_model,
            unc,
            ts: self.time_scale(idx),
            poly: self.math == LaneMath::Polynomial,
        })
    }

    fn duffing<const W: usize>(&self, idx: &[usize; W]) -> Result<DuffingLanes<W>, BatchError> {
        let PlantParams::Duffing(nom) = self.design.nominal else {
            return unsupported("not Duffing");
        };
        let tru: [[f64; 4]; W] = idx.map(|k| match self.trajs[k].truth {
            PlantParams::Duffing(p) => p,
            PlantParams::Lorenz(_) => nom,
        });
        let same_model = tru
            .iter()
            .all(|p| p.iter().zip(&nom).all(|(a, b)| a.to_bits() == b.to_bits()));
        let omega_uniform = tru.iter().all(|p| p[3].to_bits() == tru[0][3].to_bits());
        let uncs: [Uncertainty; W] = idx.map(|k| self.trajs[k].uncertainty);
        let unc = match uncs[0] {
            Uncertainty::None => {
                if uncs.iter().any(|u| *u != Uncertainty::None) {
                    return unsupported("a group mixes trajectories with and without uncertainty");
                }
                None
            }
            Uncertainty::Duffing(u0) => {
                let mut v = [L::splat(0.0); 4];
                for (l, u) in uncs.iter().enumerate() {
                    let Uncertainty::Duffing(u) = u else {
                        return unsupported(
                            "a group mixes trajectories with and without uncertainty",
                        );
                    };
                    if u.frequency.to_bits() != u0.frequency.to_bits() {
                        return unsupported("the frequency ν of the Duffing uncertainty differs between trajectories (draw a disturbance_frequency_scale instead)");
                    }
                    v[0].0[l] = u.amplitude;
                    v[1].0[l] = u.sin_gain;
                    v[2].0[l] = u.product_gain;
                    v[3].0[l] = u.input_gain;
                }
                Some((v[0], u0.frequency, v[1], v[2], v[3]))
            }
            Uncertainty::Lorenz(_) => return unsupported("Lorenz uncertainty on Duffing"),
        };
        Ok(DuffingLanes {
            nom,
            tru: core::array::from_fn(|i| L(tru.map(|p| p[i]))),
            same_model,
            omega_uniform,
            unc,
            ts: self.time_scale(idx),
            poly: self.math == LaneMath::Polynomial,
        })
    }

    /// Why trajectory `k` is not started (non-finite z(0), ‖z(0)‖ above the bound), as
    /// `Simulation::run` refuses it.
    fn setup_fault(&self, k: usize) -> Option<String> {
        let z0 = &self.trajs[k].z0;
        if let Some(i) = z0.iter().position(|x| !x.is_finite()) {
            return Some(format!("non-finite initial state z0[{i}] = {}", z0[i]));
        }
        let k0 = self.design.law.gains.kappa_hat0;
        if !k0.is_finite() {
            return Some(format!("non-finite κ̂(0) = {k0}"));
        }
        let nz = smc_core::norm(z0);
        let b = self.horizon.divergence_bound;
        if nz > b {
            return Some(format!("‖z(0)‖ = {nz} exceeds the divergence bound {b}"));
        }
        None
    }
}

struct Job<'a, 'b> {
    p: &'b Prepared<'a>,
    width: Option<usize>,
}

impl WithSimd for Job<'_, '_> {
    type Output = Vec<LaneResult>;
    #[inline(always)]
    fn with_simd<S: Simd>(self, _: S) -> Vec<LaneResult> {
        match self.width.unwrap_or_else(auto_width::<S>) {
            2 => all_groups::<2>(self.p),
            4 => all_groups::<4>(self.p),
            16 => all_groups::<16>(self.p),
            _ => all_groups::<8>(self.p),
        }
    }
}

#[inline(always)]
fn all_groups<const W: usize>(p: &Prepared<'_>) -> Vec<LaneResult> {
    let k = p.trajs.len();
    let mut out: Vec<Option<LaneResult>> = vec![None; k];
    let mut start = 0;
    while start < k {
        let end = (start + W).min(k);
        let idx: [usize; W] =
            core::array::from_fn(|l| if start + l < end { start + l } else { start });
        let active: [bool; W] = core::array::from_fn(|l| start + l < end);
        let res = match p.design.nominal {
            PlantParams::Lorenz(_) => match p.lorenz::<W>(&idx) {
                Ok(pl) => Ok(group::<W, 2, _>(p, &p.ctl::<W, 2>(&idx), &pl, &idx, active)),
                Err(e) => Err(e),
            },
            PlantParams::Duffing(_) => match p.duffing::<W>(&idx) {
                Ok(pl) => Ok(group::<W, 1, _>(p, &p.ctl::<W, 1>(&idx), &pl, &idx, active)),
                Err(e) => Err(e),
            },
        };
        match res {
            Ok(rs) => {
                for (l, r) in rs.into_iter().enumerate() {
                    if let Some(r) = r {
                        out[start + l] = Some(r);
                    }
                }
            }
            Err(e) => {
                // a group that cannot be assembled (mixed uncertainty kinds): its lanes fail
                for j in start..end {
                    out[j] = Some(setup_result(p, j, format!("{e}")));
                }
            }
        }
        start = end;
    }
    out.into_iter()
        .enumerate()
        .map(|(j, r)| r.unwrap_or_else(|| setup_result(p, j, "not run".into())))
        .collect()
}

fn setup_result(p: &Prepared<'_>, k: usize, why: String) -> LaneResult {
    let (n, m) = p.design.nominal.dims();
    let acc_m = |_: ()| {
        let (met, extra) = Acc::<0>::new(p.horizon.reach_eps, &p.horizon.extra_eps)
            .finish(p.horizon.reach_eps, RunCounters::default());
        (met, extra)
    };
    let (mut metrics, extra) = acc_m(());
    metrics.max_abs_u = vec![0.0; m];
    metrics.total_variation_u = vec![0.0; m];
    LaneResult {
        status: LaneStatus::Failed(LaneFault::Setup(why)),
        metrics,
        extra_convergence: extra,
        t_reached: p.horizon.t0,
        final_z: p.trajs[k].z0.clone(),
        final_w: {
            let mut w = vec![0.0; m + 1];
            w[m] = p.design.law.gains.kappa_hat0;
            let _ = n;
            w
        },
    }
}

/// `clip_step` of `smc_integrate`: `h`, or the remainder when it is at most `h(1 + 1e-9)`.
#[inline(always)]
fn clip_step(t: f64, h: f64, t_end: f64) -> (f64, f64) {
    let rem = t_end - t;
    if rem <= h * (1.0 + 1e-9) {
        (rem, t_end)
    } else {
        (h, t + h)
    }
}

/// One lane group over the whole horizon: `smc_sim`'s continuous loop (`Run::continuous`).
#[inline(always)]
fn group<const W: usize, const M: usize, P: LanePlant<W, M>>(
    p: &Prepared<'_>,
    ctl: &Ctl<W, M>,
    plant: &P,
    idx: &[usize; W],
    active: [bool; W],
) -> [Option<LaneResult>; W] {
    let started = Instant::now();
    let hz = p.horizon;
    let vo = &p.vo;
    let n = M + 1;
    let kappa0 = p.design.law.gains.kappa_hat0;
    let mut alive = active;
    let mut setup: [Option<String>; W] = core::array::from_fn(|_| None);
    for l in 0..W {
        if active[l] {
            if let Some(why) = p.setup_fault(idx[l]) {
                setup[l] = Some(why);
                alive[l] = false;
            }
        }
    }
    // y0 (a lane that is not run keeps a finite placeholder: the group's first z0 or zeros)
    let mut y = Y::<W, M> {
        z1: L::splat(0.0),
        z2: [L::splat(0.0); M],
        sg: [L::splat(0.0); M],
        kp: L::splat(kappa0),
    };
    let mut wz = [0.0; 4];
    wz[M] = kappa0;
    for l in 0..W {
        if alive[l] {
            y.set_lane(l, &p.trajs[idx[l]].z0, &wz);
        }
    }
    let y0 = y;
    let mut acc: [Acc<M>; W] = core::array::from_fn(|_| Acc::new(hz.reach_eps, &hz.extra_eps));
    let mut fault: [Option<LaneFault>; W] = core::array::from_fn(|_| None);
    let mut end: [(f64, u64, u64, Y<W, M>); W] = [(hz.t0, 0, 0, y0); W];
    let n_grid = vo.grid_points() as u64;
    let dt_out = hz.dt_out;
    let tol = |t: f64| 1e-9 * dt_out + 8.0 * f64::EPSILON * t.abs().max(1.0);
    let bound = hz.divergence_bound;
    let thr = {
        let b = bound * (1.0 - 1e-9);
        b * b
    };
    let fast_bound = bound >= 1e-100 && thr.is_finite();
    let mut t = vo.options().t0;
    let mut kg: u64 = 0;
    let mut steps: u64 = 0;
    let mut evals: u64 = 0;
    let any_alive = |a: &[bool; W]| a.iter().any(|&x| x);
    'outer: loop {
        if !any_alive(&alive) {
            break;
        }
        if vo.grid_time(kg) <= t + tol(t) {
            evals += 1;
            let o = ctl.eval(plant, t, &y);
            for l in 0..W {
                if !alive[l] {
                    continue;
                }
                let u: [f64; M] = core::array::from_fn(|i| o.u[i].0[l]);
                let s: [f64; M] = core::array::from_fn(|i| o.s[i].0[l]);
                let (z, w) = y.lane(l);
                if u.iter().any(|x| !x.is_finite()) {
                    fault[l] = Some(LaneFault::NonFinite { t });
                    end[l] = (t, steps, evals, y);
                    alive[l] = false;
                    continue;
                }
                acc[l].push(t, &z[..n], &u, &s, w[M]);
            }
            kg += 1;
            if kg >= n_grid {
                break;
            }
        }
        let target = vo.grid_time(kg);
        let tl = tol(t);
        while target - t > tl {
            let t_prev = t;
            let y_prev = y;
            let tn = if t >= target {
                t
            } else {
                let (hh, t_new) = clip_step(t, hz.h, target);
                let (v, ok) = ctl.rk4(plant, t, hh, t_new, &y);
                y = v;
                for l in 0..W {
                    if alive[l] && !ok.get(l) {
                        fault[l] = Some(LaneFault::NonFinite { t: t_prev });
                        end[l] = (t_prev, steps, evals, y_prev);
                        alive[l] = false;
                    }
                }
                t_new
            };
            steps += 1;
            if tn.is_nan() || tn <= t_prev {
                for l in 0..W {
                    if alive[l] {
                        fault[l] = Some(LaneFault::StepUnderflow { t });
                        end[l] = (t, steps, evals, y_prev);
                        alive[l] = false;
                    }
                }
                break 'outer;
            }
            t = if target - tn <= tl { target } else { tn };
            ctl.project(&mut y);
            // ‖z‖ > bound: a sum of squares clearly below bound² needs no max-scaled norm
            let mut ss = y.z1 * y.z1;
            for j in 0..M {
                ss = ss + y.z2[j] * y.z2[j];
            }
            for l in 0..W {
                if !alive[l] {
                    // masked: back to its finite initial state, so nothing non-finite runs
                    let (z, w) = y0.lane(l);
                    y.set_lane(l, &z, &w);
                    continue;
                }
                let v = ss.0[l];
                if !(fast_bound && v.is_finite() && v <= thr) {
                    let (z, _) = y.lane(l);
                    let zn = smc_core::norm(&z[..n]);
                    if zn > bound {
                        fault[l] = Some(LaneFault::Diverged { t, norm: zn });
                        end[l] = (t, steps, evals, y);
                        alive[l] = false;
                        let (z0, w0) = y0.lane(l);
                        y.set_lane(l, &z0, &w0);
                    }
                }
            }
            if !any_alive(&alive) {
                break 'outer;
            }
        }
        t = target;
    }
    let wall = started.elapsed().as_secs_f64() / W as f64;
    core::array::from_fn(|l| {
        if !active[l] {
            return None;
        }
        if let Some(why) = setup[l].take() {
            return Some(setup_result(p, idx[l], why));
        }
        let (status, (t_end, st, ev, yl)) = match fault[l].take() {
            Some(f) => (LaneStatus::Failed(f), end[l]),
            None => (LaneStatus::Completed, (t, steps, evals, y)),
        };
        let c = RunCounters {
            rhs_evals: 4 * st,
            controller_evals: ev,
            accepted_steps: st,
            rejected_steps: 0,
            wall_seconds: wall,
        };
        let (metrics, extra_convergence) = acc[l].finish(hz.reach_eps, c);
        let (z, w) = yl.lane(l);
        Some(LaneResult {
            status,
            metrics,
            extra_convergence,
            t_reached: t_end,
            final_z: z[..n].to_vec(),
            final_w: w[..M + 1].to_vec(),
        })
    })
}
