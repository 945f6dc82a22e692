//! One lane's metrics on the fly: `smc_sim::MetricsAccumulator` (the scalar path's own
//! accumulator, the same sums in the same order over the same grid samples as
//! `smc_sim::Metrics::from_record`) behind the lane engine's fixed-size signature, so that a
//! lane's metrics are computed by the very code that computes a scalar run's.

use smc_sim::metrics::SETTLE_EPS;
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
    /// ([`crate::lane::norm_lanes`]).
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
