//! Synthetic, deterministic demonstrations with known ground truth: the Protoss-like
//! macro-management domain ([`macro_domain`], standing in for the MSC data of §5.3.3).
//!
//! The forging teleoperation demonstrations (thesis §5.2, Fig 5.2, Table 5.1) are not generated
//! here: the simulated forging cell of `umbra_cells` (`umbra sim forging --demos N --out DIR`,
//! or `umbra learn --generate-forging N`) runs its reference tree with a simulated operator and
//! writes them in this crate's trajectory format ([`crate::demo`]). One generator, one source
//! of truth; this crate stays independent of the cells.
//!
//! The generator takes a seed and uses [`rand_chacha::ChaCha8Rng`] (portable, no OS entropy):
//! the same seed gives the same demonstrations on every platform.

pub mod macro_domain;

use rand::{Rng, RngExt};

/// A standard normal sample (Box–Muller), so no distribution crate is needed; the simulated
/// cells draw their noise with it too.
pub fn standard_normal(rng: &mut impl Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The number of whole steps in `value` (rounded; negative and NaN values count as 0).
pub(crate) fn whole(value: f64) -> usize {
    // The value is clamped to ≥ 0 first, so no sign is lost.
    #[allow(clippy::cast_sign_loss)]
    let count = value.round().max(0.0) as usize;
    count
}
