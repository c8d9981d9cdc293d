//! Helpers shared by the tests that compare engines bit for bit.

use brittle::engine::State;
use brittle::{RunConfig, Sample};

/// The reference case with `key=value` overrides.
pub fn sample(overrides: &[&str]) -> Sample {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Sample::build(&RunConfig::from_json_with_overrides(None, &o).unwrap()).unwrap()
}

/// Every displacement and velocity as bits, for exact comparison.
pub fn bits(s: &State) -> Vec<u64> {
    [&s.ux, &s.uy, &s.vx, &s.vy]
        .iter()
        .flat_map(|v| v.iter().map(|x| x.to_bits()))
        .collect()
}
