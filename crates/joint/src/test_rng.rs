//! A seeded generator for the unit tests (the integration tests use
//! `cqhb_mesh::synthetic::Rng`).

/// Uniform numbers in $[-1/2, 1/2)$ from a 64-bit linear congruential
/// generator (Knuth's MMIX constants), the top 53 bits of the state.
pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}
