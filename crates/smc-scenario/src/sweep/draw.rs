//! Per-run seeds and the draw of one run's random parts.
//!
//! Run `i` of a sweep with master seed `S` uses the generator ChaCha8 seeded with
//! [`run_seed`]`(S, i)`, a SplitMix64 mix of both numbers. A run therefore depends on
//! `(scenario, S, i)` only, never on the thread that runs it or on the other runs: the
//! results do not depend on the thread count, the shard layout or the order of completion.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::spec::{IntegratorSpec, Mat, Mode, PlantSpec, Scenario, UncertaintySpec};

use crate::spec::SweepSpec;

/// SplitMix64's output function (Steele, Lea, Flood 2014): a bijective 64-bit mixer.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of run `index` of a sweep with master seed `master`.
pub fn run_seed(master: u64, index: u64) -> u64 {
    splitmix64(splitmix64(master) ^ splitmix64(index ^ 0x632B_E59B_D9B4_E019))
}

/// The random parts of one run, as drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct Draw {
    /// Run index.
    pub index: u64,
    /// Its seed, [`run_seed`]`(S, index)`.
    pub seed: u64,
    /// z(0).
    pub z0: Vec<f64>,
    /// Factor on the uncertainty amplitude (None: not randomized).
    pub uncertainty_scale: Option<f64>,
    /// Factor on the time argument of d (None: not randomized).
    pub frequency_scale: Option<f64>,
    /// Std of the measurement noise (0: none).
    pub noise_std: f64,
    /// Seed of the measurement noise sequence.
    pub noise_seed: u64,
    /// Sample period actually used (rounded to a multiple of a fixed step h; None: not
    /// randomized).
    pub ts: Option<f64>,
    /// Truth-plant parameters `(name, value)` (empty without parameter mismatch).
    pub params: Vec<(String, f64)>,
}

/// The named scalar parameters of a plant (for the linear plant: the nonzero entries of A and
/// B, named `a[i][j]`, `b[i][j]`, 0-based).
pub fn plant_params(p: &PlantSpec) -> Vec<(String, f64)> {
    match p {
        PlantSpec::Linear { a, b, .. } => {
            let mut v = Vec::new();
            for (name, m) in [("a", a), ("b", b)] {
                for i in 0..m.rows {
                    for j in 0..m.cols {
                        if m.get(i, j) != 0.0 {
                            v.push((format!("{name}[{i}][{j}]"), m.get(i, j)));
                        }
                    }
                }
            }
            v
        }
        // the truth plant's values of [plant.params]: a mismatch draws around them
        PlantSpec::Custom(c) => c.truth_params.clone(),
        named => named
            .named_params()
            .into_iter()
            .map(|(k, x)| (k.to_string(), x))
            .collect(),
    }
}

fn set_linear(m: &mut Mat, values: &mut impl Iterator<Item = f64>) {
    for x in m.data.iter_mut().filter(|x| **x != 0.0) {
        if let Some(v) = values.next() {
            *x = v;
        }
    }
}

/// Writes parameter values in the order of [`plant_params`] back into a plant.
pub fn set_plant_params(p: &mut PlantSpec, values: &[f64]) {
    let mut it = values.iter().copied();
    match p {
        PlantSpec::Linear { a, b, .. } => {
            // Row-major nonzero entries of A, then of B: the order of `plant_params`.
            set_linear(a, &mut it);
            set_linear(b, &mut it);
        }
        PlantSpec::Custom(c) => {
            for ((_, x), v) in c.truth_params.iter_mut().zip(it) {
                *x = v;
            }
        }
        named => {
            for (x, v) in named.named_params_mut().into_iter().zip(it) {
                *x = v;
            }
        }
    }
}

fn uniform(rng: &mut ChaCha8Rng, (lo, hi): (f64, f64)) -> f64 {
    if hi > lo {
        lo + (hi - lo) * rng.random::<f64>()
    } else {
        lo
    }
}

/// The fixed step of the scenario's integrator, if it has one.
fn fixed_h(sc: &Scenario) -> Option<f64> {
    match sc.integrator {
        IntegratorSpec::Euler { h } | IntegratorSpec::Rk4 { h } => Some(h),
        IntegratorSpec::Dopri5(_) => None,
    }
}

/// Draws run `index` of a sweep with master seed `master`. The draw order is fixed: z(0), the
/// uncertainty scale, the frequency scale, Ts, the plant parameters, the noise seed (each only
/// when the `[sweep]` table randomizes it).
pub fn draw(sc: &Scenario, spec: &SweepSpec, master: u64, index: u64) -> Draw {
    let seed = run_seed(master, index);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let z0 = match &spec.initial_state {
        Some((lo, hi)) => lo
            .iter()
            .zip(hi)
            .map(|(&l, &h)| uniform(&mut rng, (l, h)))
            .collect(),
        None => sc.simulation.initial_state.clone(),
    };
    let uncertainty_scale = spec.uncertainty_scale.map(|r| uniform(&mut rng, r));
    let frequency_scale = spec
        .disturbance_frequency_scale
        .map(|r| uniform(&mut rng, r));
    let ts = spec.ts.map(|r| {
        let ts = uniform(&mut rng, r);
        match fixed_h(sc) {
            // Sampled mode with a fixed-step integrator needs ts/h integer.
            Some(h) => h * (ts / h).round().max(1.0),
            None => ts,
        }
    });
    let params = if spec.parameter_mismatch > 0.0 {
        plant_params(&sc.plant)
            .into_iter()
            .map(|(k, v)| {
                let x = spec.parameter_mismatch;
                (k, v * uniform(&mut rng, (1.0 - x, 1.0 + x)))
            })
            .collect()
    } else {
        Vec::new()
    };
    let noise_seed = if spec.measurement_noise_std > 0.0 {
        rng.random::<u64>()
    } else {
        0
    };
    Draw {
        index,
        seed,
        z0,
        uncertainty_scale,
        frequency_scale,
        noise_std: spec.measurement_noise_std,
        noise_seed,
        ts,
        params,
    }
}

/// The (nominal, truth) scenarios of a draw: both start at the drawn z(0) and use the drawn Ts;
/// the truth also carries the drawn plant parameters and uncertainty scale. The controller is
/// built from the nominal one (the designer's model), the plant from the truth.
pub fn apply(sc: &Scenario, d: &Draw) -> (Scenario, Scenario) {
    let mut nominal = sc.clone();
    nominal.simulation.initial_state = d.z0.clone();
    if let Some(ts) = d.ts {
        nominal.simulation.mode = Mode::Sampled { ts };
    }
    let mut truth = nominal.clone();
    if !d.params.is_empty() {
        let v: Vec<f64> = d.params.iter().map(|(_, x)| *x).collect();
        set_plant_params(&mut truth.plant, &v);
    }
    if let (Some(k), UncertaintySpec::Paper { scale } | UncertaintySpec::Expression { scale, .. }) =
        (d.uncertainty_scale, &mut truth.uncertainty)
    {
        *scale *= k;
    }
    (nominal, truth)
}
