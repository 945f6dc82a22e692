//! One lane's metrics on the fly: `smc_sim::MetricsAccumulator` (the scalar path's own
//! accumulator, the same sums in the same order over the same grid samples as
//! `smc_sim::Metrics::from_record`) behind the lane engine's fixed-size signature, so that a
//! lane's metrics are computed by the very code that computes a scalar run's.

use smc_sim::metrics::SETTLE_EPS;

use crate::lane::L;
use smc_sim::{Metrics, MetricsAccumulator, RunCounters};

/// One lane's metrics accumulated at the output-grid samples (m = `M` inputs; the law's memory
/// is reduced to κ̂, eq. 28, the only component the metrics read).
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
    /// ([`norm_lanes`]).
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

/// `smc_core::norm` of the vectors `v[0][l], v[1][l], ...` in every lane `l` at once, with its
/// operations per lane: the max-scaled sum of squares (the scale the largest `|x|`, skipping
/// NaN as its `a > scale` test does), and the scale itself where it is 0 or not finite.
#[inline(always)]
pub(crate) fn norm_lanes<const W: usize>(v: &[L<W>]) -> L<W> {
    let zero = L::splat(0.0);
    let mut scale = zero;
    for x in v {
        let a = x.abs();
        scale = a.gt(scale).select(a, scale);
    }
    let mut acc = zero;
    for &x in v {
        let y = x / scale;
        acc = acc + y * y;
    }
    let r = scale * acc.sqrt();
    // `scale == 0 || !scale.is_finite()`: the scale (the select keeps r where the mask is clear)
    scale.ne(zero).and(scale.finite()).select(r, scale)
}

#[cfg(test)]
mod tests {
    use super::norm_lanes;
    use crate::lane::L;

    #[test]
    fn lane_norms_equal_smc_core_norm_bit_for_bit() {
        let specials = [
            0.0,
            -0.0,
            1.0,
            -3.5,
            1e-310,
            5e-324,
            1e300,
            -1.7e308,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            0.1,
        ];
        let n = specials.len();
        // every triple of special values (lanes 0..3 hold consecutive triples), and pairs
        let mut cases3 = Vec::new();
        for a in 0..n {
            for b in 0..n {
                for c in 0..n {
                    cases3.push([specials[a], specials[b], specials[c]]);
                }
            }
        }
        for chunk in cases3.chunks(4) {
            let mut v = [L([0.0; 4]); 3];
            for (l, case) in chunk.iter().enumerate() {
                for i in 0..3 {
                    v[i].0[l] = case[i];
                }
            }
            let got = norm_lanes(&v);
            for (l, case) in chunk.iter().enumerate() {
                let want = smc_core::norm(case);
                assert_eq!(
                    got.0[l].to_bits(),
                    want.to_bits(),
                    "{case:?}: {} vs {want}",
                    got.0[l]
                );
            }
        }
        for a in 0..n {
            let mut v = [L([0.0; 4]); 2];
            for l in 0..4 {
                v[0].0[l] = specials[a];
                v[1].0[l] = specials[(a + 3 * l + 1) % n];
            }
            let got = norm_lanes(&v);
            for l in 0..4 {
                let want = smc_core::norm(&[v[0].0[l], v[1].0[l]]);
                assert_eq!(got.0[l].to_bits(), want.to_bits(), "lane {l}");
            }
        }
    }
}
