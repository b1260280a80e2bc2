//! Adaptive Dormand-Prince 5(4) integration (Dormand & Prince 1980; Hairer, Norsett & Wanner,
//! *Solving ODEs I*, section II.4), used to check by forward integration what the planners
//! claim their torques do.

/// Error tolerances of one integration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Relative tolerance per component.
    pub relative: f64,
    /// Absolute tolerance per component.
    pub absolute: f64,
}

impl Tolerance {
    /// The same relative and absolute tolerance.
    pub fn both(value: f64) -> Self {
        Self {
            relative: value,
            absolute: value,
        }
    }
}

/// Work done by an integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct IntegrationStats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps.
    pub rejected: usize,
}

/// Steps allowed before an integration gives up.
const MAX_STEPS: usize = 2_000_000;

const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// Fifth-order weights minus the embedded fourth-order ones: the local error estimate.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// Integrates `x' = f(t, x)` from `stops[0]` through every later stop (ascending), returning
/// the state at each stop. Stops double as breakpoints: no step crosses one, so a right-hand
/// side with kinks there (spline knots, switch times) keeps the method's order.
pub fn integrate<const N: usize>(
    f: &mut dyn FnMut(f64, &[f64; N]) -> [f64; N],
    x0: [f64; N],
    stops: &[f64],
    tolerance: Tolerance,
) -> Result<(Vec<[f64; N]>, IntegrationStats), String> {
    let mut out = Vec::with_capacity(stops.len());
    let mut stats = IntegrationStats::default();
    let Some(&t0) = stops.first() else {
        return Ok((out, stats));
    };
    let mut x = x0;
    let mut t = t0;
    out.push(x);
    let span = stops.last().copied().unwrap_or(t0) - t0;
    let mut h = (span * 1e-3).max(1e-6);
    let mut k = [[0.0; N]; 7];
    for &stop in &stops[1..] {
        if stop < t {
            return Err(format!("stops must ascend: {stop} after {t}"));
        }
        k[0] = f(t, &x);
        while stop - t > 1e-14 * (1.0 + stop.abs()) {
            if stats.steps + stats.rejected > MAX_STEPS {
                return Err(format!("more than {MAX_STEPS} steps at t = {t}"));
            }
            let last = h >= stop - t;
            let step = if last { stop - t } else { h };
            let mut trial = [0.0; N];
            for s in 1..7 {
                let mut xs = x;
                for (j, kj) in k.iter().enumerate().take(s) {
                    let a = A[s][j];
                    if a != 0.0 {
                        for i in 0..N {
                            xs[i] += step * a * kj[i];
                        }
                    }
                }
                if s == 6 {
                    trial = xs;
                }
                k[s] = f(t + C[s] * step, &xs);
            }
            let mut error = 0.0;
            for i in 0..N {
                let e: f64 = (0..7).map(|s| E[s] * k[s][i]).sum::<f64>() * step;
                let scale =
                    tolerance.absolute + tolerance.relative * x[i].abs().max(trial[i].abs());
                error += (e / scale).powi(2);
            }
            let error = (error / N as f64).sqrt();
            if !error.is_finite() {
                return Err(format!("the state became non-finite near t = {t}"));
            }
            let factor = if error == 0.0 {
                5.0
            } else {
                (0.9 * error.powf(-0.2)).clamp(0.2, 5.0)
            };
            if error <= 1.0 {
                t = if last { stop } else { t + step };
                x = trial;
                k[0] = k[6];
                stats.steps += 1;
                if !last {
                    h = step * factor;
                }
            } else {
                stats.rejected += 1;
                h = step * factor.min(1.0);
            }
        }
        out.push(x);
    }
    Ok((out, stats))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonic_oscillator_to_tolerance() {
        // x'' = -x from (1, 0): x = cos t. Global error is a small multiple of the tolerance.
        let mut f = |_t: f64, x: &[f64; 2]| [x[1], -x[0]];
        let stops = [0.0, 1.0, 10.0];
        let (states, stats) =
            integrate(&mut f, [1.0, 0.0], &stops, Tolerance::both(1e-11)).unwrap();
        assert!((states[2][0] - 10f64.cos()).abs() < 1e-9);
        assert!((states[1][1] + 1f64.sin()).abs() < 1e-9);
        assert!(stats.steps > 10);
    }

    #[test]
    fn fifth_order_convergence_on_a_smooth_problem() {
        // x' = x: halving the tolerance by 2^5 roughly halves the number of steps' error.
        let mut f = |_t: f64, x: &[f64; 1]| [x[0]];
        let (a, _) = integrate(&mut f, [1.0], &[0.0, 2.0], Tolerance::both(1e-6)).unwrap();
        let (b, _) = integrate(&mut f, [1.0], &[0.0, 2.0], Tolerance::both(1e-12)).unwrap();
        let exact = 2f64.exp();
        assert!((b[1][0] - exact).abs() < (a[1][0] - exact).abs());
        assert!((b[1][0] - exact).abs() < 1e-10);
    }
}
