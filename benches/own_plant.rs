//! Criterion benchmark of the walkthrough's controller (`docs/own-plant.md`): one evaluation
//! of eq. (26)–(28) on the two-link arm, and one closed-loop right-hand side.
//!
//! Run with `cargo bench --bench own_plant`.

use criterion::{criterion_group, criterion_main, Criterion};
use smc::core::{ControlOutput, Controller};

#[path = "../examples/own_plant.rs"]
mod own_plant;

fn bench(c: &mut Criterion) {
    let mut ctl = own_plant::controller().unwrap();
    let z = own_plant::Z0;
    let w = [0.0, 0.0, 0.5];
    let (mut u, mut s, mut dw) = ([0.0; 2], [0.0; 2], [0.0; 3]);
    c.bench_function("two-link arm: controller (eq. 26-28)", |b| {
        b.iter(|| {
            let out = ControlOutput {
                u: &mut u,
                s: &mut s,
                dw: &mut dw,
            };
            ctl.compute(std::hint::black_box(0.1), std::hint::black_box(&z), &w, out);
            u[0]
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
