//! Instruction-count driver for `valgrind --tool=callgrind` (not a criterion benchmark): runs
//! one kernel a given number of times, so that the per-step instruction count is
//! `(Ir(N2) − Ir(N1)) / (N2 − N1)`, free of set-up cost and of timing noise.
//!
//! ```text
//! cargo bench --bench icount --no-run
//! valgrind --tool=callgrind --callgrind-out-file=/tmp/cg.out target/release/deps/icount-* lorenz_fixed 100000
//! ```
//! Kernels: `baseline`, `baseline_sqrt` (the same with `1/√√|z1|` for the power), `lorenz_fixed`,
//! `lorenz_fixed_libm` (the library forced to `powf`), `*_latency` variants of these four (each
//! step waits for the previous u), `lorenz_fixed_handmodel`, `lorenz_dyn`, `duffing_fixed`, `duffing_dyn`,
//! `n12_fixed`, `n12_dyn`, `rk4_lorenz`, `rk4_lorenz_libm`, `rk4_lorenz_handplant` (library loop over a hand-written plant), `rk4_baseline` (the hand-written closed loop), `rk4_baseline_sqrt`, `lanes_poly`, `lanes_libm`, `lanes_fast`, `lanes_w4_poly`, `lanes_w16_poly` (`smc::batch::run_with` over the 1024 trajectories of `benches/lanes.rs` for `iters` RK4 steps: divide by 1024 for a trajectory-step), `none`; and `export_lorenz 0 PATH` (CSV of our Lorenz
//! closed loop for `benches/python/`).

mod common;

use common::*;
use smc::core::Controller;
use smc::integrate::{Rk4, Stepper};
use smc::plant::systems::lorenz;
use smc::sim::ClosedLoop;
use std::hint::black_box;

fn ctl_loop<C: Controller<f64>>(mut c: C, iters: u64, t: f64, z: &[f64], w: &[f64]) -> f64 {
    let m = c.input_dim();
    let mut u = vec![0.0; m];
    let mut s = vec![0.0; m];
    let mut dw = vec![0.0; c.memory_dim()];
    let mut acc = 0.0;
    for _ in 0..iters {
        step(
            &mut c,
            black_box(t),
            black_box(z),
            black_box(w),
            &mut u,
            &mut s,
            &mut dw,
        );
        acc += black_box(u[0]);
    }
    acc
}

/// Latency variant of [`ctl_loop`]: each step's z depends on the previous step's u (through
/// `z0 += 1e-300·u0`, which leaves z0 unchanged in value: 1e-300·|u| is far below half an ulp of
/// z0), so consecutive steps cannot overlap in the out-of-order core and the time per step is
/// the latency z → u, the figure that matters for one sample of a real-time loop.
fn ctl_latency<C: Controller<f64>>(mut c: C, iters: u64, t: f64, z: &[f64], w: &[f64]) -> f64 {
    let m = c.input_dim();
    let mut u = vec![0.0; m];
    let mut s = vec![0.0; m];
    let mut dw = vec![0.0; c.memory_dim()];
    let mut z = z.to_vec();
    for _ in 0..iters {
        step(&mut c, t, &z, w, &mut u, &mut s, &mut dw);
        z[0] += 1e-300 * u[0];
    }
    z[0]
}

/// [`ctl_latency`] for a hand-written baseline.
fn baseline_latency(law: BaselineLaw, iters: u64, t: f64, z: &[f64; 3], w: &[f64; 3]) -> f64 {
    let mut z = *z;
    for _ in 0..iters {
        let (u, _, _) = law(t, &z, w);
        z[0] += 1e-300 * u[0];
    }
    z[0]
}

/// `iters` closed-loop RK4 steps (h = 1e-4) of the Lorenz loop from the paper's z(0), with the
/// library's `ClosedLoop` and `Rk4` over `plant` and `ctl`.
fn rk4_loop<P: smc::core::Plant<f64>, C: Controller<f64>>(plant: P, ctl: C, iters: u64) -> f64 {
    let mut cl = ClosedLoop::new(plant, ctl).unwrap();
    let mut y = vec![0.0; cl.ode_dim()];
    cl.initial_state(0.0, &LORENZ_Z0, &mut y).unwrap();
    let mut rk = Rk4::new(1e-4, cl.ode_dim()).unwrap();
    let mut t = 0.0;
    for _ in 0..iters {
        t = rk.step(&mut cl, t, &mut y, f64::INFINITY).unwrap();
        cl.project(&mut y);
    }
    y[0]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    // `cargo bench` passes `--bench`; ignore anything that is not ours.
    let kernel = args.get(1).map(String::as_str).unwrap_or("none");
    let iters: u64 = args.get(2).and_then(|x| x.parse().ok()).unwrap_or(0);
    let (lt, lz, lw) = LORENZ_POINT;
    let (dt, dz, dw) = DUFFING_POINT;
    let (nt, nz, nw) = n12_point();
    let started = std::time::Instant::now();
    let r = match kernel {
        "baseline" => {
            let mut acc = 0.0;
            for _ in 0..iters {
                acc += lorenz_baseline(black_box(lt), black_box(&lz), black_box(&lw)).0[0];
            }
            acc
        }
        "baseline_sqrt" => {
            let mut acc = 0.0;
            for _ in 0..iters {
                acc += lorenz_baseline_sqrt(black_box(lt), black_box(&lz), black_box(&lw)).0[0];
            }
            acc
        }
        "baseline_latency" => baseline_latency(lorenz_baseline, iters, lt, &lz, &lw),
        "baseline_sqrt_latency" => baseline_latency(lorenz_baseline_sqrt, iters, lt, &lz, &lw),
        "lorenz_fixed_latency" => ctl_latency(lorenz_paper(), iters, lt, &lz, &lw),
        "lorenz_fixed_libm_latency" => ctl_latency(lorenz_paper_libm(), iters, lt, &lz, &lw),
        "lorenz_fixed" => ctl_loop(lorenz_paper(), iters, lt, &lz, &lw),
        "lorenz_fixed_libm" => ctl_loop(lorenz_paper_libm(), iters, lt, &lz, &lw),
        "lorenz_fixed_handmodel" => ctl_loop(lorenz_paper_handmodel(), iters, lt, &lz, &lw),
        "lorenz_dyn" => ctl_loop(lorenz_paper_dyn(), iters, lt, &lz, &lw),
        "duffing_fixed" => ctl_loop(duffing_paper(), iters, dt, &dz, &dw),
        "duffing_dyn" => ctl_loop(duffing_paper_dyn(), iters, dt, &dz, &dw),
        "n12_fixed" => ctl_loop(n12_paper(), iters, nt, &nz, &nw),
        "n12_dyn" => ctl_loop(n12_paper_dyn(), iters, nt, &nz, &nw),
        "rk4_lorenz" => rk4_loop(lorenz::paper_plant(), lorenz_paper(), iters),
        "rk4_lorenz_handplant" => rk4_loop(HandLorenzPlant, lorenz_paper(), iters),
        // the closed loops `smc run` builds from lorenz.toml and lorenz-expr.toml (the same
        // plant as `system = "custom"` expressions): benches/expr_plant.rs in counts
        "rk4_file_lorenz" | "rk4_file_lorenz_expr" => {
            let file = if kernel == "rk4_file_lorenz" {
                "lorenz.toml"
            } else {
                "lorenz-expr.toml"
            };
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("examples/scenarios")
                .join(file);
            let sc = smc::scenario::load(&path).unwrap();
            let b = smc::scenario::build::build(&sc).unwrap();
            rk4_loop(b.plant, b.controller, iters)
        }
        "rk4_lorenz_libm" => rk4_loop(lorenz::paper_plant(), lorenz_paper_libm(), iters),
        "rk4_baseline_sqrt" => {
            let mut yb = [2.0, 4.0, -5.0, 0.0, 0.0, 1.0];
            let mut t = 0.0;
            for _ in 0..iters {
                rk4_baseline_sqrt_step(black_box(t), &mut yb, 1e-4);
                t += 1e-4;
            }
            yb[0]
        }
        "rk4_baseline" => {
            // The hand-written closed loop; first check one step against the library's.
            let mut cl = ClosedLoop::new(lorenz::paper_plant(), lorenz_paper()).unwrap();
            let mut y = vec![0.0; cl.ode_dim()];
            cl.initial_state(0.0, &LORENZ_Z0, &mut y).unwrap();
            let mut rk = Rk4::new(1e-4, cl.ode_dim()).unwrap();
            let mut yb: [f64; 6] = y.as_slice().try_into().unwrap();
            for k in 0..100 {
                let t = k as f64 * 1e-4;
                rk.step(&mut cl, t, &mut y, f64::INFINITY).unwrap();
                rk4_baseline_step(t, &mut yb, 1e-4);
            }
            for (a, b) in y.iter().zip(&yb) {
                assert!(
                    (a - b).abs() <= 1e-12 * (1.0 + a.abs()),
                    "library {a} vs hand {b}"
                );
            }
            let mut t = 0.0;
            for _ in 0..iters {
                rk4_baseline_step(black_box(t), &mut yb, 1e-4);
                t += 1e-4;
            }
            yb[0]
        }
        "export_lorenz" => {
            // Our Lorenz closed loop (RK4 h = 1e-4, 3 s, continuous), recorded every 1 ms, as CSV
            // for the Python comparison: `icount export_lorenz 0 /tmp/ours.csv`.
            let path = args
                .get(3)
                .map(String::as_str)
                .unwrap_or("/tmp/smc_lorenz.csv");
            let opts = smc::sim::SimOptions::new(0.0, 3.0, 1e-3);
            let mut rk = Rk4::new(1e-4, 6).unwrap();
            let o = smc::sim::simulate(
                lorenz::paper_plant(),
                lorenz_paper(),
                &mut rk,
                &LORENZ_Z0,
                &opts,
            )
            .unwrap();
            let mut csv = String::from("t,z1,z2,z3,u1,u2,s1,s2,sigma1,sigma2,kappa_hat\n");
            for k in 0..o.record.len() {
                let r = &o.record;
                let row: Vec<String> = std::iter::once(r.t(k))
                    .chain(r.z(k).iter().copied())
                    .chain(r.u(k).iter().copied())
                    .chain(r.s(k).iter().copied())
                    .chain(r.w(k).iter().copied())
                    .map(|x| format!("{x:.17e}"))
                    .collect();
                csv.push_str(&row.join(","));
                csv.push('\n');
            }
            std::fs::write(path, csv).unwrap();
            println!("wrote {} rows to {path}", o.record.len());
            o.metrics.wall_seconds
        }
        "lanes_poly" | "lanes_libm" | "lanes_fast" | "lanes_w4_poly" | "lanes_w16_poly" => {
            // `iters` RK4 steps of the lanes benchmark's batch (LANES_N trajectories):
            // instructions per trajectory-step = ΔIr / (Δiters · LANES_N)
            let math = if kernel.ends_with("libm") {
                smc::batch::LaneMath::Libm
            } else if kernel.ends_with("fast") {
                smc::batch::LaneMath::Fast
            } else {
                smc::batch::LaneMath::Polynomial
            };
            let width = match kernel {
                "lanes_w4_poly" => Some(4),
                "lanes_w16_poly" => Some(16),
                _ => None,
            };
            let trajs = lanes_trajectories(&lanes_initial_states());
            let r = smc::batch::run_with(
                &lanes_design(),
                &trajs,
                &lanes_horizon(iters as usize),
                width,
                math,
            )
            .unwrap();
            r.iter().map(|x| x.metrics.iae).sum()
        }
        _ => 0.0,
    };
    let ns = started.elapsed().as_nanos() as f64 / iters.max(1) as f64;
    println!("{kernel} x {iters}: {ns:.2} ns/iter (checksum {r})");
}
