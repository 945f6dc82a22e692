//! The driver: lane groups, run-time width dispatch, `smc_sim::Simulation`'s continuous loop
//! (output grid, step clipping, time snapping, fault checks) per group.

use std::time::Instant;

use pulp::{Arch, Simd, WithSimd};
use smc_sim::{RunCounters, SimOptions, ValidOptions};

use crate::kernel::{Ctl, DuffingLanes, LanePlant, LorenzLanes, Pow, SPow, TimeScale, K, Y};
use crate::lane::{norm_lanes, L};
use crate::metrics::{Acc, LaneAcc};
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

/// Whether this host has the hardware fused multiply–add that [`LaneMath::Fast`] needs:
/// AVX2 and FMA on x86-64 (pulp's V3 level), always on aarch64, never elsewhere.
pub fn hardware_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        pulp::x86::V3::try_new().is_some()
    }
    #[cfg(target_arch = "aarch64")]
    {
        true
    }
    #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
    {
        false
    }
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
    if math == LaneMath::Fast {
        if let Some(w @ (2 | 16)) = width {
            return Err(BatchError::Unsupported(format!(
                "group width {w} with LaneMath::Fast (4 or 8)"
            )));
        }
    }
    let prep = Prepared::new(design, trajs, horizon, math)?;
    let job = Job { p: &prep, width };
    if math == LaneMath::Fast {
        return dispatch_fast(job).ok_or_else(|| {
            BatchError::Unsupported(
                "LaneMath::Fast on a host without a hardware fused multiply-add (use LaneMath::Polynomial)"
                    .into(),
            )
        });
    }
    Ok(Arch::new().dispatch(job))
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

    /// Column 0 of the linear terms `[Υ + ‖z1(0)‖Γ  I]` of a group (lanes `idx`; padding
    /// lanes repeat the first).
    fn lin0<const W: usize, const M: usize>(&self, idx: &[usize; W]) -> [L<W>; M] {
        let sp = &self.design.surface;
        let mut lin0 = [L::splat(0.0); M];
        for i in 0..M {
            for (l, &k) in idx.iter().enumerate() {
                let c = self.trajs[k].z1_initial_norm;
                lin0[i].0[l] = sp.upsilon[i] + c * sp.gamma[i];
            }
        }
        lin0
    }

    /// The controller's parameters every group shares.
    fn ctl<const W: usize, const M: usize>(&self) -> Ctl<W, M> {
        let sp = &self.design.surface;
        let lp = &self.design.law;
        let (g, sg) = (&lp.gains, &lp.safeguards);
        let qb_inv = lp.qb_inverse.as_ref().map(|q| {
            let mut a = [[L::splat(0.0); M]; M];
            for i in 0..M {
                for j in 0..M {
                    a[i][j] = L::splat(q[i * M + j]);
                }
            }
            a
        });
        Ctl {
            lam: core::array::from_fn(|i| L::splat(sp.lambda[i])),
            alpha: L::splat(sp.alpha),
            alpha_m1: L::splat(sp.alpha - 1.0),
            pow: self.pow,
            eps: L::splat(sp.epsilon),
            eps_factor: L::splat(self.eps_factor),
            paper_form: matches!(sp.jacobian, smc_surface::JacobianForm::Paper),
            k1: L::splat(g.k1),
            mk2: L::splat(-g.k2),
            k3: L::splat(g.k3),
            two_delta: L::splat(2.0 * g.delta),
            qbn: L::splat(lp.qb_norm),
            plain: sg.dead_zone == 0.0 && sg.leakage == 0.0,
            dead_zone: L::splat(sg.dead_zone),
            leaky: sg.leakage > 0.0,
            leakage: L::splat(sg.leakage),
            leak_target: L::splat(sg.leakage_target.unwrap_or(g.kappa_hat0)),
            kappa_max: L::splat(sg.kappa_max),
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
                Some((SPow::new(u0.s_power), scale, g))
            }
            Uncertainty::Duffing(_) => return unsupported("Duffing uncertainty on Lorenz"),
        };
        let [a, b, c] = core::array::from_fn(|i| L(tru.map(|p| p[i])));
        Ok(LorenzLanes {
            nom_l: [nom[0], -nom[0], nom[1], -nom[2]].map(L::splat),
            tru: [a, -a, b, -c],
            same_model,
            unc,
            ts: self.time_scale(idx),
            poly: self.math != LaneMath::Libm,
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
            poly: self.math != LaneMath::Libm,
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
            2 => all_groups::<2, false>(self.p),
            4 => all_groups::<4, false>(self.p),
            16 => all_groups::<16, false>(self.p),
            _ => all_groups::<8, false>(self.p),
        }
    }
}

/// [`Job`] with fused multiply–adds ([`LaneMath::Fast`]): instantiated only for the
/// instruction sets that have them ([`dispatch_fast`]) and the widths 4 and 8.
struct FastJob<'a, 'b>(Job<'a, 'b>);

impl WithSimd for FastJob<'_, '_> {
    type Output = Vec<LaneResult>;
    #[inline(always)]
    fn with_simd<S: Simd>(self, _: S) -> Vec<LaneResult> {
        match self.0.width.unwrap_or_else(auto_width::<S>) {
            4 => all_groups::<4, true>(self.0.p),
            _ => all_groups::<8, true>(self.0.p),
        }
    }
}

/// Runs `job` with fused multiply–adds where the host has them in hardware: AVX2 + FMA (pulp's
/// V3) on x86-64, every level on aarch64 (its base instruction set has them); None elsewhere.
fn dispatch_fast(job: Job<'_, '_>) -> Option<Vec<LaneResult>> {
    #[cfg(target_arch = "x86_64")]
    {
        pulp::x86::V3::try_new().map(|s| Simd::vectorize(s, FastJob(job)))
    }
    #[cfg(target_arch = "aarch64")]
    {
        Some(Arch::new().dispatch(FastJob(job)))
    }
    #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
    {
        let _ = job;
        None
    }
}

/// Trajectories per block: the chunks (lane groups of W) that share one time loop and advance
/// stage by stage together (`block`); 128 keeps a block's states and RK4 sums in the L1 cache.
const BLOCK_TRAJECTORIES: usize = 128;

#[inline(always)]
fn all_groups<const W: usize, const F: bool>(p: &Prepared<'_>) -> Vec<LaneResult> {
    let k = p.trajs.len();
    let mut out: Vec<Option<LaneResult>> = vec![None; k];
    let per_block = (BLOCK_TRAJECTORIES / W).max(1) * W;
    let mut start = 0;
    while start < k {
        let block_end = (start + per_block).min(k);
        match p.design.nominal {
            PlantParams::Lorenz(_) => {
                run_block::<W, 2, _, F>(p, start, block_end, &mut out, |idx| p.lorenz::<W>(idx))
            }
            PlantParams::Duffing(_) => {
                run_block::<W, 1, _, F>(p, start, block_end, &mut out, |idx| p.duffing::<W>(idx))
            }
        }
        start = block_end;
    }
    out.into_iter()
        .enumerate()
        .map(|(j, r)| r.unwrap_or_else(|| setup_result(p, j, "not run".into())))
        .collect()
}

/// Assembles the chunks of trajectories `start..end` (groups of W; padding lanes repeat the
/// chunk's first trajectory), runs them as one block and stores their results in `out`. A chunk
/// that cannot be assembled (mixed uncertainty kinds) fails its lanes and leaves the others.
#[inline(always)]
fn run_block<const W: usize, const M: usize, P: LanePlant<W, M>, const F: bool>(
    p: &Prepared<'_>,
    start: usize,
    end: usize,
    out: &mut [Option<LaneResult>],
    plant_of: impl Fn(&[usize; W]) -> Result<P, BatchError>,
) {
    let mut chunks = Vec::new();
    let mut first = start;
    while first < end {
        let last = (first + W).min(end);
        let idx: [usize; W] =
            core::array::from_fn(|l| if first + l < last { first + l } else { first });
        let active: [bool; W] = core::array::from_fn(|l| first + l < last);
        match plant_of(&idx) {
            Ok(pl) => chunks.push(ChunkSpec {
                lin0: p.lin0::<W, M>(&idx),
                plant: pl,
                idx,
                active,
            }),
            Err(e) => {
                for j in first..last {
                    out[j] = Some(setup_result(p, j, format!("{e}")));
                }
            }
        }
        first = last;
    }
    // the shared parameters and constants stay in memory, opaque to the optimiser (see
    // `kernel::K`): each is an operand of the instruction that uses it
    let ctl = std::hint::black_box(p.ctl::<W, M>());
    let k = std::hint::black_box(K::<W, F>::new());
    for (spec, rs) in chunks.iter().zip(block(p, &ctl, &k, &chunks)) {
        for (l, r) in rs.into_iter().enumerate() {
            if let Some(r) = r {
                out[spec.idx[l]] = Some(r);
            }
        }
    }
}

/// One lane group of a block: its controller, plant, trajectory indices and which lanes are
/// real (not padding).
struct ChunkSpec<const W: usize, const M: usize, P> {
    /// Column 0 of the group's linear terms.
    lin0: [L<W>; M],
    plant: P,
    idx: [usize; W],
    active: [bool; W],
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

/// The run-time state of one chunk of a block.
struct ChunkState<const W: usize, const M: usize> {
    y: Y<W, M>,
    y0: Y<W, M>,
    alive: [bool; W],
    setup: [Option<String>; W],
    /// Every lane's metrics so far (a failed lane's keep receiving samples of its masked
    /// stand-in state; its figures are those kept in `frozen`).
    acc: LaneAcc<W, M>,
    /// A failed lane's metrics as they stood when it failed.
    frozen: [Option<Acc<M>>; W],
    fault: [Option<LaneFault>; W],
    end: [(f64, u64, u64, Y<W, M>); W],
    /// Some lane still runs.
    live: bool,
    /// Every lane still runs (none masked, no padding).
    all_alive: bool,
}

impl<const W: usize, const M: usize> ChunkState<W, M> {
    /// Lane `l` fails with `fault`; `end` = (time, steps, evaluations, state) it reports. Its
    /// metrics stop here.
    fn fail(&mut self, l: usize, fault: LaneFault, end: (f64, u64, u64, Y<W, M>)) {
        self.frozen[l] = Some(self.acc.lane(l));
        self.fault[l] = Some(fault);
        self.end[l] = end;
        self.alive[l] = false;
        self.all_alive = false;
    }

    /// The grid sample at `t` of every running lane (`n` = state dimension) from the
    /// controller's `u` and `s` at the chunk's state: a lane whose `u` is not finite fails
    /// there (state and counters as they stand), the others push `(t, z, u, s, κ̂)`.
    #[inline(always)]
    fn sample(&mut self, n: usize, u: &[L<W>; M], s: &[L<W>; M], t: f64, steps: u64, evals: u64) {
        let mut fin = u[0].finite();
        for ui in &u[1..] {
            fin = fin.and(ui.finite());
        }
        if !fin.all() {
            for l in 0..W {
                if self.alive[l] && !fin.get(l) {
                    self.fail(l, LaneFault::NonFinite { t }, (t, steps, evals, self.y));
                }
            }
            self.live = self.alive.iter().any(|&x| x);
        }
        // ‖z‖ and ‖s‖ of every lane at once, and the sample into every lane's metrics (a
        // failed lane's figures are kept apart)
        let mut z = [self.y.z1; 4];
        z[1..n].copy_from_slice(&self.y.z2);
        let zn = norm_lanes(&z[..n]);
        let sn = norm_lanes(s);
        self.acc.push(t, zn, u, sn, self.y.kp);
    }
}

/// The chunks of one block over the whole horizon: `smc_sim`'s continuous loop
/// (`Run::continuous`) with one time line for all of them. Each RK4 stage is evaluated for
/// every live chunk before the next stage starts (the iterations of a stage are independent,
/// which the processor may overlap; the time terms are shared between them); per lane, the
/// operations and their order are exactly those of one group stepped alone.
#[inline(always)]
fn block<const W: usize, const M: usize, P: LanePlant<W, M>, const F: bool>(
    p: &Prepared<'_>,
    ctl: &Ctl<W, M>,
    k: &K<W, F>,
    chunks: &[ChunkSpec<W, M, P>],
) -> Vec<[Option<LaneResult>; W]> {
    let started = Instant::now();
    let hz = p.horizon;
    let vo = &p.vo;
    let n = M + 1;
    let kappa0 = p.design.law.gains.kappa_hat0;
    let mut st: Vec<ChunkState<W, M>> = chunks
        .iter()
        .map(|c| {
            let mut alive = c.active;
            let mut setup: [Option<String>; W] = core::array::from_fn(|_| None);
            for l in 0..W {
                if c.active[l] {
                    if let Some(why) = p.setup_fault(c.idx[l]) {
                        setup[l] = Some(why);
                        alive[l] = false;
                    }
                }
            }
            // y0 (a lane that is not run keeps a finite placeholder: zeros)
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
                    y.set_lane(l, &p.trajs[c.idx[l]].z0, &wz);
                }
            }
            ChunkState {
                y,
                y0: y,
                alive,
                setup,
                acc: LaneAcc::new(hz.reach_eps, &hz.extra_eps),
                frozen: core::array::from_fn(|_| None),
                fault: core::array::from_fn(|_| None),
                end: [(hz.t0, 0, 0, y); W],
                live: alive.iter().any(|&x| x),
                all_alive: alive.iter().all(|&x| x),
            }
        })
        .collect();
    let nc = chunks.len();
    // chunks whose time terms agree share one evaluation per time: class[c] = the first such
    let class: Vec<usize> = (0..nc)
        .map(|c| {
            (0..c)
                .find(|&d| chunks[d].plant.same_time_terms(&chunks[c].plant))
                .unwrap_or(c)
        })
        .collect();
    // per chunk: the RK4 stage input, the running sum k1 + 2k2 + 2k3 + k4, k1's finiteness
    let mut hot: Vec<Stage<W, M>> = st
        .iter()
        .zip(&class)
        .map(|(c, &class)| Stage {
            tmp: c.y,
            sum: c.y,
            fin1: L::splat(0.0),
            class,
        })
        .collect();
    let n_grid = vo.grid_points() as u64;
    let dt_out = hz.dt_out;
    let tol = |t: f64| 1e-9 * dt_out + 8.0 * f64::EPSILON * t.abs().max(1.0);
    let bound = hz.divergence_bound;
    let thr = {
        let b = bound * (1.0 - 1e-9);
        b * b
    };
    let fast_bound = bound >= 1e-100 && thr.is_finite();
    let thr_l = L::splat(thr);
    let mut t = vo.options().t0;
    let mut kg: u64 = 0;
    let mut steps: u64 = 0;
    let mut evals: u64 = 0;
    let any_live = |st: &[ChunkState<W, M>]| st.iter().any(|c| c.live);
    // a grid sample at t left to the next step's first stage
    let mut pending = false;
    'outer: loop {
        if !any_live(&st) {
            break;
        }
        if vo.grid_time(kg) <= t + tol(t) {
            evals += 1;
            kg += 1;
            // the sample's u and s are those of the next step's first stage, which evaluates
            // the controller at the same (t, y) (the same operations on the same inputs: the
            // same bits) — unless no step follows: after the last grid point, or when the next
            // one is within the tolerance of this one
            if kg < n_grid && vo.grid_time(kg) - t > tol(t) {
                pending = true;
            } else {
                let mut cache: Option<(usize, P::Tt)> = None;
                for (ci, (c, spec)) in st.iter_mut().zip(chunks).enumerate() {
                    if !c.live {
                        continue;
                    }
                    let tt = time_terms(&mut cache, class[ci], &spec.plant, k, t);
                    let o = ctl.eval(&spec.lin0, k, &spec.plant, &tt, &c.y);
                    c.sample(n, &o.u, &o.s, t, steps, evals);
                }
            }
            if kg >= n_grid {
                break;
            }
        }
        let target = vo.grid_time(kg);
        let tl = tol(t);
        while target - t > tl {
            let t_prev = t;
            // a step that will not advance time keeps the state before it for the report
            let stalls = |tn: f64| tn.is_nan() || tn <= t_prev;
            let tn = if t >= target {
                t
            } else {
                let (hh, t_new) = clip_step(t, hz.h, target);
                let half = 0.5 * hh;
                // classical RK4 (`smc_integrate::Rk4::step`), stage by stage over the chunks:
                // k_s = f(t_s, y + a_s k_(s−1)); sum = ((k1 + 2 k2) + 2 k3) + k4, the
                // association of `y + h/6 (k1 + 2 k2 + 2 k3 + k4)`; 1·k4 = k4 exactly
                let stage_t = [t, t + half, t + half, t_new];
                let next_a = [half, half, hh];
                let sum_w = [0.0, 2.0, 2.0, 1.0];
                for s in 0..4 {
                    let ts = stage_t[s];
                    let mut cache: Option<(usize, P::Tt)> = None;
                    for ((c, spec), h) in st.iter_mut().zip(chunks).zip(hot.iter_mut()) {
                        if !c.live {
                            continue;
                        }
                        let tt = time_terms(&mut cache, h.class, &spec.plant, k, ts);
                        let input = if s == 0 { &c.y } else { &h.tmp };
                        let kv = if s == 0 && pending {
                            let (kv, u, sv) = ctl.rhs(&spec.lin0, k, &spec.plant, &tt, input);
                            c.sample(n, &u, &sv, t, steps, evals);
                            kv
                        } else {
                            ctl.rhs(&spec.lin0, k, &spec.plant, &tt, input).0
                        };
                        if s == 0 {
                            h.fin1 = kv.finite_sum();
                            h.sum = kv;
                        } else {
                            h.sum = h.sum.axpy::<F>(sum_w[s], &kv);
                        }
                        if s < 3 {
                            h.tmp = c.y.axpy::<F>(next_a[s], &kv);
                        }
                    }
                    pending = false;
                }
                let keep = stalls(t_new);
                for (c, h) in st.iter_mut().zip(hot.iter_mut()) {
                    if !c.live {
                        continue;
                    }
                    let v = c.y.axpy::<F>(hh / 6.0, &h.sum);
                    // zero in the lanes where k1 and the new state are finite, NaN elsewhere
                    let fin = h.fin1 + v.finite_sum();
                    if keep {
                        // kept for the underflow report below
                        h.tmp = c.y;
                    }
                    if fin.eq(L::splat(0.0)).all() {
                        // every lane finite (the common case): nothing to mask
                        c.y = v;
                        continue;
                    }
                    let ok = fin.eq(L::splat(0.0));
                    let y_prev = c.y;
                    c.y = v;
                    for l in 0..W {
                        if c.alive[l] && !ok.get(l) {
                            let end = (t_prev, steps, evals, y_prev);
                            c.fail(l, LaneFault::NonFinite { t: t_prev }, end);
                        }
                    }
                }
                t_new
            };
            steps += 1;
            if tn.is_nan() || tn <= t_prev {
                for (ci, c) in st.iter_mut().enumerate() {
                    if !c.live {
                        continue;
                    }
                    // the state before this (non-advancing) step
                    let y_prev = if t >= target { c.y } else { hot[ci].tmp };
                    for l in 0..W {
                        if c.alive[l] {
                            c.fail(l, LaneFault::StepUnderflow { t }, (t, steps, evals, y_prev));
                        }
                    }
                    c.live = false;
                }
                break 'outer;
            }
            t = if target - tn <= tl { target } else { tn };
            for c in st.iter_mut() {
                if !c.live {
                    continue;
                }
                ctl.project(&mut c.y);
                // ‖z‖ > bound: a sum of squares clearly below bound² needs no max-scaled norm
                let mut ss = c.y.z1 * c.y.z1;
                for j in 0..M {
                    ss = ss + c.y.z2[j] * c.y.z2[j];
                }
                // (ss ≤ thr with a finite thr implies a finite ss)
                if c.all_alive && fast_bound && ss.le(thr_l).all() {
                    // every lane runs and is clearly inside the bound (the common case)
                    continue;
                }
                for l in 0..W {
                    if !c.alive[l] {
                        // masked: back to its finite initial state, so nothing non-finite runs
                        let (z, w) = c.y0.lane(l);
                        c.y.set_lane(l, &z, &w);
                        continue;
                    }
                    let v = ss.0[l];
                    if !(fast_bound && v.is_finite() && v <= thr) {
                        let (z, _) = c.y.lane(l);
                        let zn = smc_core::norm(&z[..n]);
                        if zn > bound {
                            let end = (t, steps, evals, c.y);
                            c.fail(l, LaneFault::Diverged { t, norm: zn }, end);
                            let (z0, w0) = c.y0.lane(l);
                            c.y.set_lane(l, &z0, &w0);
                        }
                    }
                }
                c.live = c.alive.iter().any(|&x| x);
                c.all_alive = c.alive.iter().all(|&x| x);
            }
            if !any_live(&st) {
                break 'outer;
            }
        }
        t = target;
    }
    let wall = started.elapsed().as_secs_f64() / (W * nc.max(1)) as f64;
    st.iter_mut()
        .zip(chunks)
        .map(|(c, spec)| {
            core::array::from_fn(|l| {
                if !spec.active[l] {
                    return None;
                }
                if let Some(why) = c.setup[l].take() {
                    return Some(setup_result(p, spec.idx[l], why));
                }
                let (status, (t_end, stp, ev, yl)) = match c.fault[l].take() {
                    Some(f) => (LaneStatus::Failed(f), c.end[l]),
                    None => (LaneStatus::Completed, (t, steps, evals, c.y)),
                };
                let cn = RunCounters {
                    rhs_evals: 4 * stp,
                    controller_evals: ev,
                    accepted_steps: stp,
                    rejected_steps: 0,
                    wall_seconds: wall,
                };
                let acc = c.frozen[l].take().unwrap_or_else(|| c.acc.lane(l));
                let (metrics, extra_convergence) = acc.finish(hz.reach_eps, cn);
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
        })
        .collect()
}

/// The RK4 stage data of one chunk (kept apart from [`ChunkState`] so that the stage loop
/// walks a compact array).
struct Stage<const W: usize, const M: usize> {
    /// The input of the next stage, `y + a k`.
    tmp: Y<W, M>,
    /// `k1 + 2 k2 + 2 k3 + k4` so far.
    sum: Y<W, M>,
    /// [`Y::finite_sum`] of k1.
    fin1: L<W>,
    /// The first chunk whose time terms equal this one's.
    class: usize,
}

/// The time terms of `plant` at `t`, reused from `cache` when it holds those of the same class.
#[inline(always)]
fn time_terms<const W: usize, const M: usize, P: LanePlant<W, M>, const F: bool>(
    cache: &mut Option<(usize, P::Tt)>,
    class: usize,
    plant: &P,
    k: &K<W, F>,
    t: f64,
) -> P::Tt {
    match *cache {
        Some((c, v)) if c == class => v,
        _ => {
            let v = plant.time_terms(k, t);
            *cache = Some((class, v));
            v
        }
    }
}
