//! The streaming metrics ([`smc_sim::MetricsAccumulator`], `Simulation::run_metrics_only`)
//! against the metrics of the stored record, bit for bit: on hand-built records with
//! non-finite values, ties at ε and empty/one-row records, and on whole closed-loop runs.

mod paper;

use nalgebra::{Const, U2, U3};
use paper::HandLorenz;
use proptest::prelude::*;
use smc_control::{PaperAsta, PaperAstaGains, SlidingModeController};
use smc_integrate::Rk4;
use smc_sim::metrics::SETTLE_EPS;
use smc_sim::{Metrics, MetricsAccumulator, Record, RunCounters};
use smc_sim::{Mode, SimOptions, Simulation};
use smc_surface::NonlinearSurface;

/// Every figure as bits (NaN-safe equality).
fn bits(m: &Metrics) -> String {
    format!("{m:?}")
}

/// One grid row: t, z, u, s, w.
type Row = (f64, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

fn both(rows: &[Row], kappa: bool) -> (Metrics, Metrics) {
    let (n, m, q) = (rows[0].1.len(), rows[0].2.len(), rows[0].4.len());
    let labels = (0..q)
        .map(|i| smc_core::StateLabel {
            name: if kappa && i == q - 1 {
                "kappa_hat"
            } else {
                "sigma"
            },
            index: None,
        })
        .collect();
    let mut rec = Record::with_capacity(rows.len(), n, m, q, labels);
    let mut acc = MetricsAccumulator::new(m, kappa.then_some(q - 1), 1e-2, &SETTLE_EPS, &[]);
    for (t, z, u, s, w) in rows {
        rec.push(*t, z, u, s, w);
        acc.push(*t, z, u, s, w);
    }
    let c = RunCounters {
        rhs_evals: 7,
        controller_evals: 3,
        accepted_steps: 2,
        rejected_steps: 1,
        wall_seconds: 0.5,
    };
    (Metrics::from_record(&rec, 1e-2, c), acc.finish(c).0)
}

#[test]
fn empty_and_single_row() {
    let acc = MetricsAccumulator::new(2, None, 1e-2, &SETTLE_EPS, &[1e-1]);
    let rec = Record::with_capacity(0, 3, 2, 0, vec![]);
    let (m, extra) = acc.finish(RunCounters::default());
    assert_eq!(
        bits(&m),
        bits(&Metrics::from_record(&rec, 1e-2, RunCounters::default()))
    );
    assert_eq!(extra[0].time, None);
    let row = vec![(0.25, vec![1e-3, 0.0], vec![2.0], vec![1e-4], vec![0.5])];
    let (a, b) = both(&row, true);
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(b.final_kappa_hat, Some(0.5));
}

#[test]
fn non_finite_values_and_ties_at_eps() {
    let rows = vec![
        (
            0.0,
            vec![1.0, 2.0],
            vec![0.5, -1.0],
            vec![0.3, 0.0],
            vec![0.0, 1.0],
        ),
        (
            0.1,
            vec![f64::NAN, 2.0],
            vec![0.5, 1.0],
            vec![1e-2, 0.0],
            vec![0.0, 1.5],
        ),
        (
            0.2,
            vec![1e-3, 0.0],
            vec![f64::INFINITY, 1.0],
            vec![5e-3, 1e-3],
            vec![0.1, 1.7],
        ),
        (
            0.3,
            vec![1e-2, 0.0],
            vec![1.0, 1.0],
            vec![1e-4, 0.0],
            vec![0.1, 1.8],
        ),
        (
            0.4,
            vec![5e-4, 0.0],
            vec![-1.0, 0.0],
            vec![f64::NAN, 0.0],
            vec![0.1, 1.9],
        ),
    ];
    let (a, b) = both(&rows, true);
    assert_eq!(bits(&a), bits(&b));
    // the tie ‖z‖ = 1e-2 at t = 0.3 is not below ε: the 1e-2 tail starts at t = 0.4
    assert_eq!(b.convergence_time_1e2, Some(0.4));
}

proptest! {
    #[test]
    fn equals_the_record_metrics(
        vals in prop::collection::vec((-3.0f64..3.0, -3.0f64..3.0, -1e-2f64..1e-2, 0.0f64..2.0), 1..60),
        dt in 1e-3f64..0.5,
    ) {
        let rows: Vec<_> = vals
            .iter()
            .enumerate()
            .map(|(k, &(a, b, c, w))| {
                let t = 0.3 + k as f64 * dt;
                let decay = (-(k as f64) / 5.0).exp();
                (t, vec![a * decay, c], vec![b, a * b], vec![c * decay, b * decay], vec![w])
            })
            .collect();
        let (a, b) = both(&rows, true);
        prop_assert_eq!(bits(&a), bits(&b));
    }
}

/// A whole paper-Lorenz run (continuous and sampled) with a record and with the accumulator:
/// the same metrics, final state and stop; the accumulator's run stores no row.
#[test]
fn whole_runs_match_the_recorded_ones() {
    let z0 = [2.0, 4.0, -5.0];
    for mode in [
        Mode::Continuous,
        Mode::Sampled {
            ts: 1e-3,
            substeps: 10,
        },
    ] {
        let ctl = || {
            SlidingModeController::<_, NonlinearSurface<f64, Const<3>, Const<2>>, _, _, U3, U2>::new(
                NonlinearSurface::paper_lorenz(z0).unwrap(),
                HandLorenz,
                PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap(),
            )
            .unwrap()
        };
        let dim = if matches!(mode, Mode::Continuous) {
            6
        } else {
            3
        };
        let opts = SimOptions::new(0.0, 0.5, 1e-3).with_mode(mode);
        let mut a = Simulation::new(HandLorenz, ctl(), &opts).unwrap();
        let full = a.run(&mut Rk4::new(1e-4, dim).unwrap(), &z0).unwrap();
        let mut b = Simulation::new(HandLorenz, ctl(), &opts).unwrap();
        let mut seen = 0usize;
        let mut obs = |s: &smc_sim::Sample<'_>| {
            assert_eq!(s.t, full.record.t(s.index));
            assert_eq!(s.z, full.record.z(s.index));
            seen += 1;
            smc_sim::Flow::Continue
        };
        let (lean, extra) = b
            .run_metrics_only(
                &mut Rk4::new(1e-4, dim).unwrap(),
                &z0,
                Some(&mut obs),
                &[0.05],
            )
            .unwrap();
        assert_eq!(seen, full.record.len());
        assert!(lean.record.is_empty());
        let mut f = full.metrics.clone();
        let mut l = lean.metrics.clone();
        f.wall_seconds = 0.0;
        l.wall_seconds = 0.0;
        assert_eq!(bits(&f), bits(&l));
        assert_eq!(full.final_z, lean.final_z);
        assert_eq!(full.stop, lean.stop);
        assert_eq!(
            extra[0].time,
            smc_sim::metrics::convergence_time(&full.record, 0.05)
        );
        assert!(extra[0].time.is_some());
    }
}

/// `state` / `set_state`: a fresh accumulator given another's state continues and finishes as
/// that one does (after every row count, then with further rows on both); states of the wrong
/// shape are refused, not applied.
#[test]
fn a_state_handed_to_a_fresh_accumulator_continues_as_the_original() {
    let extra = [0.3];
    let mk = || MetricsAccumulator::new(2, Some(1), 0.05, &SETTLE_EPS, &extra);
    let mut a = mk();
    let rows: Vec<(f64, f64, f64, [f64; 2])> = (0..60)
        .map(|i| {
            let x = i as f64;
            let zn = 0.5 * (1.0 + (0.7 * x).cos()) * (-0.05 * x).exp();
            (
                0.1 * x,
                zn,
                0.3 * zn * (1.3 * x).sin().abs(),
                [x.sin(), -x.cos()],
            )
        })
        .collect();
    for (i, &(t, zn, sn, u)) in rows.iter().enumerate() {
        let mut b = mk();
        b.set_state(&a.state()).unwrap();
        assert_eq!(b.state(), a.state(), "row {i}");
        let c = RunCounters::default();
        assert_eq!(bits(&a.finish(c).0), bits(&b.finish(c).0), "row {i}");
        assert_eq!(
            format!("{:?}", a.finish(c).1),
            format!("{:?}", b.finish(c).1)
        );
        a.push_norms(t, zn, sn, &u, &[0.0, 1.0 + t]);
        b.push_norms(t, zn, sn, &u, &[0.0, 1.0 + t]);
        assert_eq!(bits(&a.finish(c).0), bits(&b.finish(c).0), "row {i} pushed");
    }
    let good = a.state();
    let mut b = mk();
    let mut s = good.clone();
    s.u_prev.push(0.0);
    assert!(b.set_state(&s).is_err());
    let mut s = good.clone();
    s.extra.clear();
    assert!(b.set_state(&s).is_err());
    let mut s = good.clone();
    s.reaching = Some((s.len, 1.0));
    assert!(b.set_state(&s).is_err());
    // nothing of a refused state was applied
    assert_eq!(b.state(), mk().state());
}
