//! Counter-based random streams: every draw is a pure function of (seed, purpose, particle,
//! iteration), so a run gives the same numbers whatever the number of threads or the order in
//! which rayon schedules the particles.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// What a stream is used for; separate purposes never share numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Purpose {
    /// Initial positions and velocities.
    Initialise = 1,
    /// The random factors of the velocity update.
    Move = 2,
    /// Stagnation resets: which particles, and where to.
    Reset = 3,
}

/// Words reserved for one (particle, iteration): 2^16 32-bit words, enough for
/// 16,384 dimensions with two `f64` draws each.
const WORDS_PER_ITERATION: u32 = 16;

/// The stream for one particle at one iteration. ChaCha's key holds the seed and purpose,
/// its 64-bit stream id the particle, and its block counter the iteration.
pub fn stream(seed: u64, purpose: Purpose, particle: u64, iteration: u64) -> ChaCha8Rng {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    key[8..16].copy_from_slice(&(purpose as u64).to_le_bytes());
    let mut rng = ChaCha8Rng::from_seed(key);
    rng.set_stream(particle);
    rng.set_word_pos(u128::from(iteration) << WORDS_PER_ITERATION);
    rng
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: f64 = stream(7, Purpose::Move, 3, 11).random();
        let b: f64 = stream(7, Purpose::Move, 3, 11).random();
        assert_eq!(a.to_bits(), b.to_bits());
        let others = [
            stream(8, Purpose::Move, 3, 11).random::<f64>(),
            stream(7, Purpose::Reset, 3, 11).random::<f64>(),
            stream(7, Purpose::Move, 4, 11).random::<f64>(),
            stream(7, Purpose::Move, 3, 12).random::<f64>(),
        ];
        assert!(others.iter().all(|o| o.to_bits() != a.to_bits()));
    }
}
