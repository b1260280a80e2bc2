//! The fitness kernel: torque and cone excess over the samples, eight samples at a time in
//! SIMD lanes, with entry points compiled for AVX-512 and AVX2 and chosen at run time.

use super::*;

/// Samples evaluated together, one per SIMD lane (8 doubles fill an AVX-512 register, two AVX2
/// ones); the sample list is padded to a multiple with copies of the last sample, masked out.
const LANES: usize = 8;

impl InverseDynamics {
    /// Torque and cone excess summed over the samples: the body of the fitness. Written as
    /// loops over `LANES` samples with branch-free bodies so that the compiler runs them in
    /// SIMD lanes; `#[inline(always)]` lets each target-feature entry point below get its own
    /// vectorised copy.
    #[inline(always)]
    fn excess_sums(&self, particle: &[f64]) -> (f64, f64) {
        let tf = self.final_time(particle);
        let scale = [1.0, 1.0 / tf, 1.0 / (tf * tf)];
        let n = self.free + 4;
        let mut points = [[0.0f64; MAX_FREE_CONTROL_POINTS + 4]; 3];
        for (k, p) in points.iter_mut().enumerate() {
            self.fill_control_points(particle, k, p);
        }
        let rows = &self.samples.rows;
        let mut torque_excess = [0.0f64; LANES];
        let mut cone_excess = [0.0f64; LANES];
        for block in 0..rows.len().div_ceil(LANES) {
            let mut angles = [[[0.0f64; 3]; 3]; LANES];
            let mut mask = [0.0f64; LANES];
            for (lane, angle) in angles.iter_mut().enumerate() {
                let index = block * LANES + lane;
                mask[lane] = if index < rows.len() { 1.0 } else { 0.0 };
                let row = &rows[index.min(rows.len() - 1)];
                for k in 0..3 {
                    let value = row.evaluate(&points[k][..n]);
                    for d in 0..3 {
                        angle[k][d] = value[d] * scale[d];
                    }
                }
            }
            let mut torques = [[0.0f64; LANES]; 3];
            let mut rotations = [[0.0f64; 4]; LANES];
            let mut rates = [[0.0f64; 3]; LANES];
            for lane in 0..LANES {
                let state = self.relative_state(&angles[lane]);
                for i in 0..3 {
                    torques[i][lane] = state.torques[i];
                }
                rotations[lane] = state.rotation;
                rates[lane] = state.rates;
            }
            // The rate limit is priced like the torque limit (issue 14: "stage one prices it
            // like the torque limit"); without one nothing is added, so those sums are
            // unchanged to the bit.
            if let Some(limit) = &self.rate_limit {
                for lane in 0..LANES {
                    torque_excess[lane] += mask[lane] * limit.excess(&rates[lane]);
                }
            }
            for i in 0..3 {
                for lane in 0..LANES {
                    torque_excess[lane] +=
                        mask[lane] * (torques[i][lane].abs() - self.torque_limit[i]).max(0.0);
                }
            }
            for group in &self.cone_groups {
                let mut sensors = [[0.0f64; LANES]; 3];
                for lane in 0..LANES {
                    let s = rotate(&rotations[lane], &group.axis);
                    for i in 0..3 {
                        sensors[i][lane] = s[i];
                    }
                }
                for (d, c) in &group.cones {
                    for lane in 0..LANES {
                        let dot = sensors[0][lane] * d[0]
                            + sensors[1][lane] * d[1]
                            + sensors[2][lane] * d[2];
                        cone_excess[lane] += mask[lane] * (dot - c).max(0.0);
                    }
                }
            }
        }
        (torque_excess.iter().sum(), cone_excess.iter().sum())
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq,avx512vl,fma")]
    fn excess_sums_avx512(&self, particle: &[f64]) -> (f64, f64) {
        self.excess_sums(particle)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn excess_sums_avx2(&self, particle: &[f64]) -> (f64, f64) {
        self.excess_sums(particle)
    }

    /// The excess sums on the widest SIMD this processor has (checked once, cached by std).
    fn excess_sums_dispatch(&self, particle: &[f64]) -> (f64, f64) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512dq")
                && std::arch::is_x86_feature_detected!("avx512vl")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: the features this function is compiled for were detected above.
                return unsafe { self.excess_sums_avx512(particle) };
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: as above.
                return unsafe { self.excess_sums_avx2(particle) };
            }
        }
        self.excess_sums(particle)
    }
}

impl Objective for InverseDynamics {
    type Workspace = ();

    fn dimension(&self) -> usize {
        3 * self.free + 1
    }

    fn workspace(&self) {}

    /// The eigenaxis slew, when it is feasible: an answer the swarm must beat. Where it
    /// crosses a cone it is left out, since as the least-violating particle of a random start
    /// it would pull the swarm towards the cone it crosses.
    fn seeds(&self) -> Vec<Vec<f64>> {
        let eigenaxis = self.eigenaxis_particle();
        if self.evaluate(&eigenaxis, &mut ()).is_feasible() {
            vec![eigenaxis]
        } else {
            Vec::new()
        }
    }

    /// The route past the cones (`domain::route`): paths on different routes are different
    /// local optima for stage two, so the swarm keeps the best of each.
    fn class(&self, particle: &[f64]) -> Option<u64> {
        Some(self.route(particle).key())
    }

    fn evaluate(&self, particle: &[f64], _: &mut ()) -> Fitness {
        let (torque_excess, cone_excess) = self.excess_sums_dispatch(particle);
        Fitness {
            cost: self.weights.time * self.final_time(particle),
            violation: self.weights.torque * torque_excess + self.weights.cone * cone_excess,
        }
    }
}
