//! Counter-based random streams: every draw is a pure function of (seed, purpose, particle,
//! iteration), so a run gives the same numbers whatever the number of threads or the order in
//! which rayon schedules the particles.
//!
//! A stream is SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number
//! generators", OOPSLA 2014; it passes BigCrush) started from a hash of the four coordinates.
//! It is cheap to create, which matters here: the swarm opens one stream per particle per
//! iteration, and ChaCha8's set-up and block refills cost a quarter of the fitness kernel's time.

use std::convert::Infallible;

use rand::TryRng;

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

const GOLDEN_GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// SplitMix64's output function (a bijective 64-bit finaliser).
#[inline(always)]
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A SplitMix64 stream; implements `rand`'s `Rng` (through `TryRng`), so `rand::RngExt`
/// gives uniform doubles and ranges.
#[derive(Debug, Clone)]
pub struct Stream {
    state: u64,
}

impl TryRng for Stream {
    type Error = Infallible;

    #[inline(always)]
    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        Ok((self.try_next_u64()? >> 32) as u32)
    }

    #[inline(always)]
    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        self.state = self.state.wrapping_add(GOLDEN_GAMMA);
        Ok(mix(self.state))
    }

    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
        for chunk in dst.chunks_mut(8) {
            let bytes = self.try_next_u64()?.to_le_bytes();
            chunk.copy_from_slice(&bytes[..chunk.len()]);
        }
        Ok(())
    }
}

/// The stream for one particle at one iteration.
#[inline]
pub fn stream(seed: u64, purpose: Purpose, particle: u64, iteration: u64) -> Stream {
    let mut h = mix(seed.wrapping_add(GOLDEN_GAMMA));
    h = mix(h ^ (purpose as u64).wrapping_mul(0xd1b5_4a32_d192_ed03));
    h = mix(h ^ particle.wrapping_mul(0xaef1_7502_108e_f2d9));
    h = mix(h ^ iteration.wrapping_mul(0xf135_7aea_2e62_a9c5));
    Stream { state: h }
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
            stream(7, Purpose::Move, 11, 3).random::<f64>(),
        ];
        assert!(others.iter().all(|o| o.to_bits() != a.to_bits()));
    }

    #[test]
    fn uniform_draws_have_the_right_moments() {
        // 200 streams x 500 draws: mean 1/2 and variance 1/12 within 5 standard errors.
        let mut sum = 0.0;
        let mut sum_sq = 0.0;
        let n = 200 * 500;
        for p in 0..200 {
            let mut s = stream(1, Purpose::Move, p, 0);
            for _ in 0..500 {
                let x: f64 = s.random();
                sum += x;
                sum_sq += x * x;
            }
        }
        let mean = sum / n as f64;
        let var = sum_sq / n as f64 - mean * mean;
        assert!(
            (mean - 0.5).abs() < 5.0 * (1.0 / 12.0 / n as f64).sqrt(),
            "{mean}"
        );
        assert!((var - 1.0 / 12.0).abs() < 2e-3, "{var}");
    }
}
