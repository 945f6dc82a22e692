//! The metrics of a lane group on the fly: the figures of `smc_sim::MetricsAccumulator` (the
//! scalar path's accumulator: the same sums in the same order over the same grid samples as
//! `smc_sim::Metrics::from_record`) for W trajectories at once, one lane each.
//!
//! [`LaneAcc::push`] performs, per lane, exactly the operations of
//! `MetricsAccumulator::push_norms` in its order (every sum, product, `abs` and `max` is
//! correctly rounded, so a vector lane gives the scalar bits; the "stays below ε" tails become
//! per-lane selects of what the scalar branch stores). A lane's figures then go back into a
//! scalar accumulator ([`LaneAcc::lane`], through `MetricsAccumulator::set_state`), whose
//! `finish` makes the [`Metrics`]: the figures are computed once per sample for the whole group,
//! the report is still made by the one implementation of the metrics. The unit tests below
//! check every lane against a scalar accumulator fed the same rows, bit for bit.

use smc_sim::metrics::SETTLE_EPS;
use smc_sim::{AccumulatorState, Metrics, MetricsAccumulator, RunCounters};

use crate::lane::L;

/// One lane's metrics: a scalar accumulator (m = `M` inputs; the law's memory is reduced to κ̂,
/// eq. 28, the only component the metrics read).
#[derive(Clone, Debug)]
pub(crate) struct Acc<const M: usize> {
    inner: MetricsAccumulator,
}

impl<const M: usize> Acc<M> {
    /// ε_s of the reaching time and the extra "stays below" thresholds of ‖z‖; the settle
    /// times at [`SETTLE_EPS`], as a scalar run reports them.
    pub(crate) fn new(reach_eps: f64, extra_eps: &[f64]) -> Self {
        Self {
            inner: MetricsAccumulator::new(M, Some(0), reach_eps, &SETTLE_EPS, extra_eps),
        }
    }

    /// One recorded sample (t, ‖z‖, u, ‖s‖, κ̂), the norms as `smc_core::norm` computes them
    /// ([`crate::lane::norm_lanes`]).
    #[cfg(test)]
    pub(crate) fn push(&mut self, t: f64, zn: f64, u: &[f64; M], sn: f64, kappa: f64) {
        self.inner.push_norms(t, zn, sn, u, &[kappa]);
    }

    /// The metrics and the extra convergence times (one per `extra_eps`); `reach_eps` is the
    /// one given to [`Acc::new`].
    pub(crate) fn finish(&self, reach_eps: f64, c: RunCounters) -> (Metrics, Vec<Option<f64>>) {
        let (m, extra) = self.inner.finish(c);
        debug_assert_eq!(m.reach_eps.to_bits(), reach_eps.to_bits());
        (m, extra.into_iter().map(|x| x.time).collect())
    }
}

/// The start of the current below-ε tail of one norm in every lane: row index (as f64, exact
/// below 2^53; −1 for none) and time.
#[derive(Clone, Copy, Debug)]
struct TailL<const W: usize> {
    eps: L<W>,
    k: L<W>,
    t: L<W>,
}

impl<const W: usize> TailL<W> {
    fn new(eps: f64) -> Self {
        Self {
            eps: L::splat(eps),
            k: L::splat(-1.0),
            t: L::splat(0.0),
        }
    }
    /// `Tail::push` per lane: below ε, the tail starts here unless it has started; else none.
    #[inline(always)]
    fn push(&mut self, k: L<W>, t: L<W>, v: L<W>, none_k: L<W>) {
        let below = v.lt(self.eps);
        let none = self.k.lt(L::splat(0.0));
        self.t = below.and(none).select(t, self.t);
        self.k = below.select(none.select(k, self.k), none_k);
    }
    fn lane(&self, l: usize) -> Option<(usize, f64)> {
        let k = self.k.0[l];
        (k >= 0.0).then(|| (k as usize, self.t.0[l]))
    }
}

/// The figures of `MetricsAccumulator` for W lanes (module docs); every lane receives every
/// sample (a lane that fails keeps a copy of its figures from the moment it failed, see
/// `engine::ChunkState`), so the row count and times are shared.
#[derive(Clone, Debug)]
pub(crate) struct LaneAcc<const W: usize, const M: usize> {
    len: usize,
    t0: f64,
    t_prev: f64,
    z_prev: L<W>,
    zsq_prev: L<W>,
    tz_prev: L<W>,
    usq_prev: L<W>,
    u_prev: [L<W>; M],
    iae: L<W>,
    ise: L<W>,
    itae: L<W>,
    energy: L<W>,
    max_abs_u: [L<W>; M],
    total_variation_u: [L<W>; M],
    kappa: L<W>,
    /// Tails of ‖s‖: reach_eps, then SETTLE_EPS (the scalar accumulator's `reaching`,
    /// `reaching_list`).
    s_tails: Vec<TailL<W>>,
    /// Tails of ‖z‖: 1e-2, 1e-3, SETTLE_EPS, extra_eps (`conv_1e2`, `conv_1e3`,
    /// `convergence_list`, `extra`).
    z_tails: Vec<TailL<W>>,
    /// A fresh scalar accumulator with the same thresholds: the template of [`LaneAcc::lane`].
    proto: Acc<M>,
}

/// `Iterator::sum`'s initial value for f64 (as `MetricsAccumulator`'s sums start from it).
fn sum_zero() -> f64 {
    core::iter::empty::<f64>().sum()
}

impl<const W: usize, const M: usize> LaneAcc<W, M> {
    /// As [`Acc::new`], for W lanes.
    pub(crate) fn new(reach_eps: f64, extra_eps: &[f64]) -> Self {
        let s_tails = core::iter::once(reach_eps)
            .chain(SETTLE_EPS)
            .map(TailL::new)
            .collect();
        let z_tails = [1e-2, 1e-3]
            .into_iter()
            .chain(SETTLE_EPS)
            .chain(extra_eps.iter().copied())
            .map(TailL::new)
            .collect();
        let zero = L::splat(0.0);
        let sz = L::splat(sum_zero());
        Self {
            len: 0,
            t0: 0.0,
            t_prev: 0.0,
            z_prev: zero,
            zsq_prev: zero,
            tz_prev: zero,
            usq_prev: zero,
            u_prev: [zero; M],
            iae: sz,
            ise: sz,
            itae: sz,
            energy: sz,
            max_abs_u: [zero; M],
            total_variation_u: [zero; M],
            kappa: zero,
            s_tails,
            z_tails,
            proto: Acc::new(reach_eps, extra_eps),
        }
    }

    /// `MetricsAccumulator::push_norms(t, ‖z‖, ‖s‖, u, [κ̂])` in every lane.
    #[inline(always)]
    pub(crate) fn push(&mut self, t: f64, zn: L<W>, u: &[L<W>; M], sn: L<W>, kappa: L<W>) {
        let k = self.len;
        if k == 0 {
            self.t0 = t;
        }
        let zsq = zn * zn;
        let tz = L::splat(t - self.t0) * zn;
        let mut usq = L::splat(sum_zero());
        for ui in u {
            usq = usq + *ui * *ui;
        }
        if k > 0 {
            let hd = L::splat((t - self.t_prev) * 0.5);
            self.iae = self.iae + hd * (self.z_prev + zn);
            self.ise = self.ise + hd * (self.zsq_prev + zsq);
            self.itae = self.itae + hd * (self.tz_prev + tz);
            self.energy = self.energy + hd * (self.usq_prev + usq);
        }
        for i in 0..M {
            let a = u[i].abs();
            let mut mx = self.max_abs_u[i];
            for l in 0..W {
                mx.0[l] = mx.0[l].max(a.0[l]);
            }
            self.max_abs_u[i] = mx;
            if k > 0 {
                self.total_variation_u[i] =
                    self.total_variation_u[i] + (u[i] - self.u_prev[i]).abs();
            }
            self.u_prev[i] = u[i];
        }
        self.kappa = kappa;
        let (kf, tl, none) = (L::splat(k as f64), L::splat(t), L::splat(-1.0));
        for tail in &mut self.s_tails {
            tail.push(kf, tl, sn, none);
        }
        for tail in &mut self.z_tails {
            tail.push(kf, tl, zn, none);
        }
        self.t_prev = t;
        self.z_prev = zn;
        self.zsq_prev = zsq;
        self.tz_prev = tz;
        self.usq_prev = usq;
        self.len = k + 1;
    }

    /// Lane `l`'s figures in a scalar accumulator (for its `finish`, or to keep them when the
    /// lane fails).
    pub(crate) fn lane(&self, l: usize) -> Acc<M> {
        let at = |x: &L<W>| x.0[l];
        let st = AccumulatorState {
            len: self.len,
            t0: self.t0,
            t_prev: self.t_prev,
            z_prev: at(&self.z_prev),
            zsq_prev: at(&self.zsq_prev),
            tz_prev: at(&self.tz_prev),
            usq_prev: at(&self.usq_prev),
            u_prev: self.u_prev.iter().map(at).collect(),
            iae: at(&self.iae),
            ise: at(&self.ise),
            itae: at(&self.itae),
            energy: at(&self.energy),
            max_abs_u: self.max_abs_u.iter().map(at).collect(),
            total_variation_u: self.total_variation_u.iter().map(at).collect(),
            final_kappa_hat: (self.len > 0).then(|| at(&self.kappa)),
            reaching: self.s_tails[0].lane(l),
            conv_1e2: self.z_tails[0].lane(l),
            conv_1e3: self.z_tails[1].lane(l),
            reaching_list: self.s_tails[1..].iter().map(|x| x.lane(l)).collect(),
            convergence_list: self.z_tails[2..2 + SETTLE_EPS.len()]
                .iter()
                .map(|x| x.lane(l))
                .collect(),
            extra: self.z_tails[2 + SETTLE_EPS.len()..]
                .iter()
                .map(|x| x.lane(l))
                .collect(),
        };
        let mut acc = self.proto.clone();
        acc.inner
            .set_state(&st)
            .expect("a lane's state has the lengths of the accumulator it was made for");
        acc
    }
}

#[cfg(test)]
mod tests {
    use super::{Acc, LaneAcc};
    use crate::lane::L;
    use smc_sim::RunCounters;

    /// A small deterministic generator (no dependency for a unit test).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Rows whose norms cross the tails' thresholds back and forth (values spread over
    /// 1e-6 .. 1e1, some exactly at a threshold, some ±0 inputs), on an uneven time grid: every
    /// lane's figures equal a scalar accumulator's fed the same rows, bit for bit, after every
    /// row count from 0 up.
    #[test]
    fn every_lane_equals_a_scalar_accumulator_bit_for_bit() {
        const W: usize = 8;
        let extra = [0.05, 2e-3];
        let reach = 0.02;
        let mut g = Lcg(7);
        let mut lanes = LaneAcc::<W, 2>::new(reach, &extra);
        let mut scalar: Vec<Acc<2>> = (0..W).map(|_| Acc::new(reach, &extra)).collect();
        let pick = |g: &mut Lcg| -> f64 {
            let r = g.next();
            if r < 0.1 {
                [1e-2, 1e-3, 0.02, 0.05, 2e-3][(g.next() * 5.0) as usize]
            } else {
                10f64.powf(-6.0 + 7.0 * g.next())
            }
        };
        let mut t = 0.25;
        let same = |a: &Acc<2>, b: &Acc<2>| {
            let c = RunCounters::default();
            let (ma, ea) = a.finish(reach, c);
            let (mb, eb) = b.finish(reach, c);
            format!("{ma:?} {ea:?}") == format!("{mb:?} {eb:?}")
                && [ma.iae, ma.ise, ma.itae, ma.control_energy, ma.final_norm_z]
                    .iter()
                    .zip([mb.iae, mb.ise, mb.itae, mb.control_energy, mb.final_norm_z])
                    .all(|(x, y)| x.to_bits() == y.to_bits())
        };
        for row in 0..400 {
            for l in 0..W {
                assert!(same(&lanes.lane(l), &scalar[l]), "row {row}, lane {l}");
            }
            let zn = L(core::array::from_fn(|_| pick(&mut g)));
            let sn = L(core::array::from_fn(|_| pick(&mut g)));
            let kp = L(core::array::from_fn(|_| g.next() * 3.0));
            let u: [L<W>; 2] = core::array::from_fn(|_| {
                L(core::array::from_fn(|_| {
                    let r = g.next();
                    if r < 0.05 {
                        -0.0
                    } else if r < 0.1 {
                        0.0
                    } else {
                        (g.next() - 0.5) * 40.0
                    }
                }))
            });
            lanes.push(t, zn, &u, sn, kp);
            for (l, s) in scalar.iter_mut().enumerate() {
                s.push(t, zn.0[l], &[u[0].0[l], u[1].0[l]], sn.0[l], kp.0[l]);
            }
            t += if row % 7 == 3 { 1e-3 * g.next() } else { 0.01 };
        }
        for l in 0..W {
            assert!(same(&lanes.lane(l), &scalar[l]), "end, lane {l}");
        }
    }
}
