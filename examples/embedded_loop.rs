//! A fixed-rate (10 kHz) sampled-data control loop of the paper's Lorenz example (Section IV-B,
//! eq. 26–28) in `f32`, written the way it would run on a Cortex-M4F: only the `no_std` crates
//! (`smc-core`, `smc-surface`, `smc-control`, `smc-plant`), fixed-size nalgebra types
//! (`Const` dimensions, stack-allocated), no heap.
//!
//! Each tick (Ts = 100 µs): read z (here: from a simulated plant), evaluate the controller once,
//! apply u with a zero-order hold, advance the controller memory w = [σ; κ̂] by one explicit
//! Euler step (`Controller::advance_sampled`). The plant stands in for the hardware and is
//! integrated with RK4 over the hold; `std` is used only for timing and printing.
//!
//! ```text
//! cargo run --release --example embedded_loop            # as fast as possible, 3 s of control
//! cargo run --release --example embedded_loop -- --realtime   # spin-wait to each 100 µs deadline
//! ```
//!
//! Measured on the development machine (2-core shared x86-64 VM, see docs/performance.md):
//! controller tick (compute + memory update) median 39–49 ns in f32 (α = 3/4, so `‖z1‖^α` is
//! `√r·√√r`, no `powf`); memory from `size_of`: controller 464 B (surface 136 B, nominal model
//! 88 B, law 128 B — the law keeps its f64 gain record for reports), loop state (z, w, u, s)
//! 40 B, ẇ scratch 12 B; no heap. One tick is ~60 flops plus four square roots and four
//! divisions; on a Cortex-M4F the square roots come from the `libm` crate's software routine
//! (not measured here: no board), still well inside 100 µs.

use core::mem::size_of;
use std::time::{Duration, Instant};

use nalgebra::{U2, U3};
use smc_control::{PaperAsta, PaperAstaGains, SlidingModeController};
use smc_core::{ControlOutput, Controller, Plant, PlantInput};
use smc_plant::systems::lorenz::{self, LorenzModel, LorenzPlant};
use smc_surface::LorenzSurface;

/// The controller type: everything fixed-size, f32, no allocation.
type Ctl = SlidingModeController<f32, LorenzSurface<f32>, LorenzModel<f32>, PaperAsta<f32>, U3, U2>;

const TS: f32 = 1e-4; // 10 kHz
const T_FINAL: f32 = 3.0;

/// The loop state a microcontroller keeps between ticks.
#[derive(Clone, Copy, Debug, Default)]
struct LoopState {
    z: [f32; 3],
    w: [f32; 3], // σ1, σ2, κ̂
    u: [f32; 2],
    s: [f32; 2],
}

/// RK4 of the plant over one hold interval (this is the simulated hardware, not the controller).
fn plant_hold(p: &mut LorenzPlant<f32>, t: f32, z: &mut [f32; 3], u: &[f32; 2], s: &[f32; 2]) {
    let input = PlantInput { u, s };
    let (mut k1, mut k2, mut k3, mut k4) = ([0f32; 3], [0f32; 3], [0f32; 3], [0f32; 3]);
    let h = TS;
    let add =
        |a: &[f32; 3], k: &[f32; 3], c: f32| [a[0] + c * k[0], a[1] + c * k[1], a[2] + c * k[2]];
    p.rhs(t, z, input, &mut k1);
    p.rhs(t + 0.5 * h, &add(z, &k1, 0.5 * h), input, &mut k2);
    p.rhs(t + 0.5 * h, &add(z, &k2, 0.5 * h), input, &mut k3);
    p.rhs(t + h, &add(z, &k3, h), input, &mut k4);
    for i in 0..3 {
        z[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
}

fn main() {
    let realtime = std::env::args().any(|a| a == "--realtime");
    let z0 = lorenz::paper_initial_state::<f32>();
    let surface = LorenzSurface::<f32>::paper_lorenz(z0).expect("paper surface");
    let law = PaperAsta::<f32>::new(2, PaperAstaGains::LORENZ).expect("paper gains");
    let mut ctl: Ctl =
        SlidingModeController::new(surface, lorenz::paper_model(), law).expect("paper controller");
    let mut plant = lorenz::paper_plant::<f32>();

    let mut st = LoopState {
        z: z0,
        ..Default::default()
    };
    ctl.start(0.0, &st.z, &mut st.w);
    let mut dw = [0f32; 3];

    // host timer overhead (an empty timed interval), subtracted from the tick statistics
    let mut timer: Vec<u32> = (0..10_000)
        .map(|_| {
            let c = Instant::now();
            c.elapsed().as_nanos() as u32
        })
        .collect();
    timer.sort_unstable();
    let overhead = timer[timer.len() / 2];

    let ticks = (T_FINAL / TS).round() as usize;
    let mut cost_ns: Vec<u32> = Vec::with_capacity(ticks); // host-side statistics only
    let mut overruns = 0usize;
    let start = Instant::now();
    let period = Duration::from_micros(100);
    for k in 0..ticks {
        let t = k as f32 * TS;
        // --- the controller tick (what the MCU does every 100 µs) ---
        let c0 = Instant::now();
        ctl.compute(
            t,
            &st.z,
            &st.w,
            ControlOutput {
                u: &mut st.u,
                s: &mut st.s,
                dw: &mut dw,
            },
        );
        ctl.advance_sampled(TS, &mut st.w, &dw);
        cost_ns.push((c0.elapsed().as_nanos() as u32).saturating_sub(overhead));
        // --- the hardware: the plant evolves under the held u ---
        plant_hold(&mut plant, t, &mut st.z, &st.u, &st.s);
        if realtime {
            let deadline = start + period * (k as u32 + 1);
            if Instant::now() > deadline {
                overruns += 1;
            }
            while Instant::now() < deadline {
                std::hint::spin_loop();
            }
        }
    }
    let wall = start.elapsed();
    cost_ns.sort_unstable();
    let pct = |p: f64| cost_ns[((cost_ns.len() - 1) as f64 * p) as usize];
    let zn = (st.z.iter().map(|x| x * x).sum::<f32>()).sqrt();
    println!(
        "paper's Lorenz law, f32, fixed size, Ts = {} µs, {} ticks ({} s)",
        TS * 1e6,
        ticks,
        T_FINAL
    );
    println!(
        "controller tick (compute + advance_sampled): median {} ns, p99 {} ns, max {} ns \
         (host timer overhead {} ns subtracted)",
        pct(0.5),
        pct(0.99),
        pct(1.0),
        overhead
    );
    if realtime {
        println!(
            "real-time mode: wall {:.3} s, {} missed deadlines",
            wall.as_secs_f64(),
            overruns
        );
    } else {
        println!(
            "wall {:.3} s for the whole loop incl. plant simulation",
            wall.as_secs_f64()
        );
    }
    println!("final ‖z‖ = {zn:.3e}, κ̂ = {:.4}, s = {:?}", st.w[2], st.s);
    println!(
        "memory: controller {} B (surface {} B, model {} B, law {} B), loop state {} B (z, w, u, s), ẇ scratch {} B",
        size_of::<Ctl>(),
        size_of::<LorenzSurface<f32>>(),
        size_of::<LorenzModel<f32>>(),
        size_of::<PaperAsta<f32>>(),
        size_of::<LoopState>(),
        size_of::<[f32; 3]>()
    );
}
