//! TSMC-LMI and SMC-NDO are designed for a constant `B*`: a nominal model whose input matrix
//! depends on `(t, z)` is refused at construction with [`CompareError::StateDependentInput`].

use smc_compare::{CompareError, SmcNdo, TsmcLmi};
use smc_core::NominalModel;

/// The paper's Duffing drift with `B2(z) = 1 + 0.5 sin z1`.
struct VaryingDuffing;

impl NominalModel<f64> for VaryingDuffing {
    fn state_dim(&self) -> usize {
        2
    }
    fn input_dim(&self) -> usize {
        1
    }
    fn drift(&self, t: f64, z: &[f64], out: &mut [f64]) {
        out[0] = z[1];
        out[1] = z[0] - 0.25 * z[1] - z[0].powi(3) + 0.3 * t.cos();
    }
    fn input_matrix(&self, out: &mut [f64]) {
        out.copy_from_slice(&[0.0, 1.0]);
    }
    fn input_matrix_at(&self, _t: f64, z: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&[0.0, 1.0 + 0.5 * z[0].sin()]);
    }
    fn constant_input(&self) -> bool {
        false
    }
}

#[test]
fn comparison_methods_refuse_a_state_dependent_input_matrix() {
    match TsmcLmi::paper_duffing(VaryingDuffing) {
        Err(e @ CompareError::StateDependentInput { method: "TSMC-LMI" }) => {
            assert!(e.to_string().contains("state-dependent"), "{e}");
        }
        Err(e) => panic!("wrong error {e}"),
        Ok(_) => panic!("TSMC-LMI accepted a state-dependent B*"),
    }
    match SmcNdo::paper_duffing(VaryingDuffing) {
        Err(CompareError::StateDependentInput { method: "SMC-NDO" }) => {}
        Err(e) => panic!("wrong error {e}"),
        Ok(_) => panic!("SMC-NDO accepted a state-dependent B*"),
    }
}
