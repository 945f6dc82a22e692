//! Runs the "bring your own plant" walkthrough (`examples/own_plant.rs`, `docs/own-plant.md`):
//! the simulation converges, the κ estimate is consistent with the analytic bound, the Lyapunov
//! property test passes, and every Rust block of the document is code from the example (or
//! the bench), so the document cannot drift from what is compiled and run.

#[path = "../examples/own_plant.rs"]
mod own_plant;

#[test]
fn walkthrough_runs_and_converges() {
    let w = own_plant::walkthrough().expect("walkthrough");
    let m = &w.run.metrics;
    let reach = m.reaching_time.expect("reaches ‖s‖ < 1e-2");
    let conv = m.convergence_time_1e3.expect("‖z‖ < 1e-3");
    println!(
        "reaching time {reach} s, ‖z‖ < 1e-3 from {conv} s, κ = {:?}",
        w.kappa
    );
    assert!(reach < conv && conv < 10.0);
    assert!(m.final_norm_z < 1e-3);
    // d = ‖s‖^(1/2) d̃ with ‖d̃‖ ≤ √(0.8² + (0.5 + 0.3·3)²) on the region, QB* = I: the sampled
    // κ cannot exceed that bound and comes close to it
    let analytic = (0.8f64.powi(2) + 1.4f64.powi(2)).sqrt();
    assert!(w.kappa.kappa <= analytic * (1.0 + 1e-12), "{:?}", w.kappa);
    assert!(w.kappa.kappa > 0.9 * analytic, "{:?}", w.kappa);
    assert_eq!(w.kappa.qb_norm, 1.0);
    assert_eq!(w.cases, 256);
    // at rest on q_ref the torque τ = M(q)u holds the arm against gravity: g(q_ref)
    let last = w.run.record.last().unwrap();
    let tau = own_plant::arm().torque(last.z, last.u);
    let q = nalgebra::Vector2::from(own_plant::Q_REF);
    let g = own_plant::ArmParams::TEXTBOOK.bias(q, nalgebra::Vector2::zeros());
    assert!(
        (tau - g).norm() < 1e-2 * g.norm(),
        "τ = {tau}, g(q_ref) = {g}"
    );
}

#[test]
fn document_code_is_the_example() {
    let root = env!("CARGO_MANIFEST_DIR");
    let doc = std::fs::read_to_string(format!("{root}/docs/own-plant.md")).unwrap();
    let sources = [
        std::fs::read_to_string(format!("{root}/examples/own_plant.rs")).unwrap(),
        std::fs::read_to_string(format!("{root}/benches/own_plant.rs")).unwrap(),
    ];
    let mut blocks = 0;
    let mut lines = doc.lines();
    while let Some(line) = lines.next() {
        if line.trim_start().starts_with("```rust") {
            let block: Vec<&str> = lines
                .by_ref()
                .take_while(|l| !l.starts_with("```"))
                .collect();
            let block = block.join("\n");
            assert!(
                sources.iter().any(|s| s.contains(&block)),
                "docs/own-plant.md has a Rust block that is not in examples/own_plant.rs or \
                 benches/own_plant.rs:\n{block}"
            );
            blocks += 1;
        }
    }
    assert!(blocks >= 6, "only {blocks} Rust blocks");
}
