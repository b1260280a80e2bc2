//! Sine and cosine together, branch-free for the arguments the swarm produces.
//!
//! The fitness kernel needs three sine-cosine pairs per sample, 75 per particle; libm's
//! separate `sin` and `cos` cost more than the rest of the kernel together. This shares one
//! Cody-Waite reduction by pi/2 between both and uses fdlibm's minimax polynomials on
//! [-pi/4, pi/4] (`__kernel_sin`, `__kernel_cos`), accurate to about one ulp.
// The constants are fdlibm's, digit for digit as published, so they can be checked against it.
#![allow(clippy::excessive_precision)]

const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;
// pi/2 split into three parts whose products with a small integer are exact (fdlibm).
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e+00;
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
const PIO2_3: f64 = 2.022_266_248_795_950_631_54e-21;
const S1: f64 = -1.666_666_666_666_663_243_48e-01;
const S2: f64 = 8.333_333_333_322_489_461_24e-03;
const S3: f64 = -1.984_126_982_985_794_931_34e-04;
const S4: f64 = 2.755_731_370_707_006_767_89e-06;
const S5: f64 = -2.505_076_025_340_686_341_95e-08;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;
const C1: f64 = 4.166_666_666_666_660_190_37e-02;
const C2: f64 = -1.388_888_888_887_410_957_49e-03;
const C3: f64 = 2.480_158_728_947_672_941_78e-05;
const C4: f64 = -2.755_731_435_139_066_330_35e-07;
const C5: f64 = 2.087_572_321_298_174_827_90e-09;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;
/// Beyond this the three-part reduction loses accuracy; such arguments go to libm.
const REDUCTION_LIMIT: f64 = 1.0e5;

/// Adding and subtracting 1.5 * 2^52 rounds a double of magnitude below 2^51 to the nearest
/// integer with two additions, which vectorise where `f64::round` may not.
const ROUNDING: f64 = 6_755_399_441_055_744.0;

/// `(sin x, cos x)`.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() > REDUCTION_LIMIT || !x.is_finite() {
        return x.sin_cos();
    }
    sin_cos_small(x)
}

/// `(sin x, cos x)` for `|x| <= 1e5` (the caller guarantees it), without branches, so that a
/// loop over samples calling it can run in SIMD lanes.
#[inline(always)]
pub fn sin_cos_small(x: f64) -> (f64, f64) {
    let k = (x * FRAC_2_PI + ROUNDING) - ROUNDING;
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    let z = r * r;
    let s = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    let c = 1.0 - 0.5 * z + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    // Quadrant k mod 4 in {0, 1, 2, 3}, as a double so that the selects below vectorise.
    let quadrant = k - 4.0 * (k * 0.25).floor();
    let odd = quadrant == 1.0 || quadrant == 3.0;
    let (sin, cos) = if odd { (c, s) } else { (s, c) };
    let sin = if quadrant >= 2.0 { -sin } else { sin };
    let cos = if quadrant == 1.0 || quadrant == 2.0 {
        -cos
    } else {
        cos
    };
    (sin, cos)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_libm_to_a_few_ulp() {
        let mut worst: f64 = 0.0;
        for i in -200_000..=200_000 {
            let x = i as f64 * 1.0e-4 * std::f64::consts::PI;
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        // Values are at most 1 in size: 4 ulp of 1 is 8.9e-16.
        assert!(worst < 9e-16, "worst absolute error {worst:e}");
        assert_eq!(sin_cos(1e6).0, 1e6f64.sin());
        assert!(sin_cos(f64::NAN).0.is_nan());
        for i in 0..10_000 {
            let x = (i as f64 - 5000.0) * 19.99;
            let (s, c) = sin_cos_small(x);
            // Larger arguments: the reduction's error grows with |x| (1e5 * 2e-21 * ...).
            assert!(
                (s - x.sin()).abs() < 1e-14 && (c - x.cos()).abs() < 1e-14,
                "{x}"
            );
        }
    }
}
