//! Clamped cubic B-splines on the unit interval (de Boor; Piegl & Tiller, *The NURBS Book*,
//! algorithms A2.1 and A2.3).
//!
//! The parameter is normalised time `u = t / tf` in `[0, 1]`, so the basis at fixed sample
//! parameters is the same for every particle of a swarm and can be tabulated once
//! ([`BasisTable`]); derivatives with respect to real time follow by the chain rule
//! (`d/dt = (1/tf) d/du`, `d2/dt2 = (1/tf^2) d2/du2`).

/// Polynomial degree of the splines (cubic).
pub const DEGREE: usize = 3;
/// Basis functions that are non-zero on one knot span (degree + 1).
pub const ACTIVE: usize = DEGREE + 1;

/// Errors in constructing a spline.
#[derive(Debug, Clone, PartialEq)]
pub enum SplineError {
    /// A clamped cubic needs at least four control points.
    TooFewControlPoints(usize),
    /// A sample parameter was outside `[0, 1]` or not finite.
    ParameterOutOfRange(f64),
}

impl std::fmt::Display for SplineError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::TooFewControlPoints(n) => {
                write!(
                    f,
                    "a clamped cubic B-spline needs at least 4 control points, got {n}"
                )
            }
            Self::ParameterOutOfRange(u) => write!(f, "spline parameter {u} is outside [0, 1]"),
        }
    }
}

impl std::error::Error for SplineError {}

/// The active basis functions at one parameter value: the span index and, for the four
/// functions non-zero there, their value, first and second derivative with respect to `u`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpanBasis {
    /// Index of the first active control point (`span - DEGREE`).
    pub first: usize,
    /// `derivatives[k][j]`: k-th derivative of basis function `first + j`.
    pub derivatives: [[f64; ACTIVE]; 3],
}

impl SpanBasis {
    /// Value, first and second derivative (with respect to `u`) of the spline with these
    /// control points.
    #[inline(always)]
    pub fn evaluate(&self, control_points: &[f64]) -> [f64; 3] {
        let p = &control_points[self.first..self.first + ACTIVE];
        let mut out = [0.0; 3];
        for (k, row) in self.derivatives.iter().enumerate() {
            out[k] = row[0] * p[0] + row[1] * p[1] + row[2] * p[2] + row[3] * p[3];
        }
        out
    }
}

/// A clamped cubic B-spline basis on `[0, 1]`: four knots at each end and uniformly spaced
/// interior knots, `control_points - 3` spans in all.
#[derive(Debug, Clone, PartialEq)]
pub struct ClampedCubic {
    knots: Vec<f64>,
    control_points: usize,
}

impl ClampedCubic {
    /// The basis for `control_points` control points. With 10 control points the interior
    /// knots are `k/7`, `k = 1..6`: the layout of Basu (2018), section 3.
    pub fn uniform(control_points: usize) -> Result<Self, SplineError> {
        if control_points < ACTIVE {
            return Err(SplineError::TooFewControlPoints(control_points));
        }
        let spans = control_points - DEGREE;
        let mut knots = vec![0.0; DEGREE + 1];
        knots.extend((1..spans).map(|k| k as f64 / spans as f64));
        knots.extend([1.0; DEGREE + 1]);
        Ok(Self {
            knots,
            control_points,
        })
    }

    /// The knot vector (length `control_points + 4`).
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// Number of control points.
    pub fn control_points(&self) -> usize {
        self.control_points
    }

    /// The interior knots, where the second derivative has kinks: breakpoints for an
    /// integrator that must not step across them blindly.
    pub fn interior_knots(&self) -> &[f64] {
        &self.knots[DEGREE + 1..self.control_points]
    }

    /// Index `i` of the knot span `[knots[i], knots[i+1])` that holds `u` (the last span holds 1).
    fn find_span(&self, u: f64) -> usize {
        let n = self.control_points;
        if u >= self.knots[n] {
            return n - 1;
        }
        if u <= self.knots[DEGREE] {
            return DEGREE;
        }
        // Uniform interior knots: the span follows from a multiplication, corrected for
        // rounding at the knots themselves.
        let spans = (n - DEGREE) as f64;
        let mut span = (DEGREE + (u * spans) as usize).clamp(DEGREE, n - 1);
        while span > DEGREE && u < self.knots[span] {
            span -= 1;
        }
        while span < n - 1 && u >= self.knots[span + 1] {
            span += 1;
        }
        span
    }

    /// The active basis functions and their first two derivatives at `u` in `[0, 1]`.
    pub fn basis(&self, u: f64) -> Result<SpanBasis, SplineError> {
        if !(0.0..=1.0).contains(&u) {
            return Err(SplineError::ParameterOutOfRange(u));
        }
        let span = self.find_span(u);
        Ok(SpanBasis {
            first: span - DEGREE,
            derivatives: basis_derivatives(&self.knots, span, u),
        })
    }

    /// Value, first and second derivative (with respect to `u`) at `u`, with `u` clamped to
    /// `[0, 1]`.
    pub fn evaluate(&self, control_points: &[f64], u: f64) -> [f64; 3] {
        debug_assert_eq!(control_points.len(), self.control_points);
        let u = u.clamp(0.0, 1.0);
        let span = self.find_span(u);
        SpanBasis {
            first: span - DEGREE,
            derivatives: basis_derivatives(&self.knots, span, u),
        }
        .evaluate(control_points)
    }

    /// The basis tabulated at fixed parameters (for example the sample times of a fitness
    /// function, which are the same for every particle).
    pub fn tabulate(&self, parameters: &[f64]) -> Result<BasisTable, SplineError> {
        let rows = parameters
            .iter()
            .map(|&u| self.basis(u))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(BasisTable {
            parameters: parameters.to_vec(),
            rows,
        })
    }
}

/// The basis of a [`ClampedCubic`] at fixed parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct BasisTable {
    /// The parameters `u` in `[0, 1]`.
    pub parameters: Vec<f64>,
    /// The active basis at each parameter.
    pub rows: Vec<SpanBasis>,
}

/// Non-zero basis functions of degree 3 and their first two derivatives at `u` on knot span
/// `span` (The NURBS Book, algorithm A2.3, specialised to p = 3, n = 2).
fn basis_derivatives(knots: &[f64], span: usize, u: f64) -> [[f64; ACTIVE]; 3] {
    const P: usize = DEGREE;
    const N: usize = 2;
    let mut ndu = [[0.0f64; ACTIVE]; ACTIVE];
    let mut left = [0.0f64; ACTIVE];
    let mut right = [0.0f64; ACTIVE];
    ndu[0][0] = 1.0;
    for j in 1..=P {
        left[j] = u - knots[span + 1 - j];
        right[j] = knots[span + j] - u;
        let mut saved = 0.0;
        for r in 0..j {
            ndu[j][r] = right[r + 1] + left[j - r];
            let temp = ndu[r][j - 1] / ndu[j][r];
            ndu[r][j] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        ndu[j][j] = saved;
    }
    let mut ders = [[0.0f64; ACTIVE]; 3];
    for j in 0..=P {
        ders[0][j] = ndu[j][P];
    }
    for r in 0..=P as isize {
        let (mut s1, mut s2) = (0usize, 1usize);
        let mut a = [[0.0f64; ACTIVE]; 2];
        a[0][0] = 1.0;
        for k in 1..=N as isize {
            let mut d = 0.0;
            let rk = r - k;
            let pk = P as isize - k;
            if r >= k {
                a[s2][0] = a[s1][0] / ndu[(pk + 1) as usize][rk as usize];
                d = a[s2][0] * ndu[rk as usize][pk as usize];
            }
            let j1 = if rk >= -1 { 1 } else { -rk };
            let j2 = if r - 1 <= pk { k - 1 } else { P as isize - r };
            for j in j1..=j2 {
                let j = j as usize;
                let idx = (rk + j as isize) as usize;
                a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[(pk + 1) as usize][idx];
                d += a[s2][j] * ndu[idx][pk as usize];
            }
            if r <= pk {
                a[s2][k as usize] = -a[s1][(k - 1) as usize] / ndu[(pk + 1) as usize][r as usize];
                d += a[s2][k as usize] * ndu[r as usize][pk as usize];
            }
            ders[k as usize][r as usize] = d;
            std::mem::swap(&mut s1, &mut s2);
        }
    }
    let mut factor = P as f64;
    for (k, row) in ders.iter_mut().enumerate().skip(1) {
        for value in row.iter_mut() {
            *value *= factor;
        }
        factor *= (P - k) as f64;
    }
    ders
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_control_points() -> Vec<f64> {
        vec![0.3, 0.3, -1.2, 0.8, 2.5, -0.4, 1.1, 0.9, 1.7, 1.7]
    }

    #[test]
    fn knot_layout_matches_the_dissertation() {
        let spline = ClampedCubic::uniform(10).unwrap();
        let k = spline.knots();
        assert_eq!(k.len(), 14);
        assert_eq!(&k[..4], &[0.0; 4]);
        assert_eq!(&k[10..], &[1.0; 4]);
        for i in 1..=6 {
            assert!((k[3 + i] - i as f64 / 7.0).abs() < 1e-15);
        }
    }

    #[test]
    fn basis_is_a_partition_of_unity() {
        let spline = ClampedCubic::uniform(10).unwrap();
        for i in 0..=1000 {
            let b = spline.basis(i as f64 / 1000.0).unwrap();
            let sum: f64 = b.derivatives[0].iter().sum();
            let dsum: f64 = b.derivatives[1].iter().sum();
            let ddsum: f64 = b.derivatives[2].iter().sum();
            // Round-off of a few operations on numbers of order 1 to 50.
            assert!((sum - 1.0).abs() < 1e-13, "sum {sum}");
            assert!(dsum.abs() < 1e-11 && ddsum.abs() < 1e-9);
            assert!(b.derivatives[0].iter().all(|&v| v >= -1e-15));
        }
    }

    #[test]
    fn derivatives_match_central_differences() {
        let spline = ClampedCubic::uniform(10).unwrap();
        let p = sample_control_points();
        let h = 1e-6;
        // Stay away from knots by more than h, where the second derivative has kinks.
        for i in 0..200 {
            let u = 0.0013 + i as f64 * 0.00497;
            if spline.knots().iter().any(|&k| (u - k).abs() < 2.0 * h) {
                continue;
            }
            let [_, d1, d2] = spline.evaluate(&p, u);
            let fd1 = (spline.evaluate(&p, u + h)[0] - spline.evaluate(&p, u - h)[0]) / (2.0 * h);
            let fd2 = (spline.evaluate(&p, u + h)[1] - spline.evaluate(&p, u - h)[1]) / (2.0 * h);
            // Central differences: truncation O(h^2 f''') ~ 1e-9 plus round-off eps/h ~ 1e-10,
            // on derivatives of order 10 to 500.
            assert!(
                (d1 - fd1).abs() < 1e-6 * (1.0 + d1.abs()),
                "u {u}: {d1} vs {fd1}"
            );
            assert!(
                (d2 - fd2).abs() < 1e-6 * (1.0 + d2.abs()),
                "u {u}: {d2} vs {fd2}"
            );
        }
    }

    #[test]
    fn repeated_end_points_clamp_the_slope_to_zero() {
        let spline = ClampedCubic::uniform(10).unwrap();
        let p = sample_control_points();
        let start = spline.evaluate(&p, 0.0);
        let end = spline.evaluate(&p, 1.0);
        assert!((start[0] - 0.3).abs() < 1e-15 && start[1].abs() < 1e-12);
        assert!((end[0] - 1.7).abs() < 1e-15 && end[1].abs() < 1e-12);
    }

    #[test]
    fn tabulated_basis_equals_direct_evaluation() {
        let spline = ClampedCubic::uniform(10).unwrap();
        let p = sample_control_points();
        let us: Vec<f64> = (0..25).map(|i| i as f64 / 24.0).collect();
        let table = spline.tabulate(&us).unwrap();
        for (row, &u) in table.rows.iter().zip(&us) {
            assert_eq!(row.evaluate(&p), spline.evaluate(&p, u));
        }
        assert!(spline.tabulate(&[1.5]).is_err());
        assert!(ClampedCubic::uniform(3).is_err());
    }
}
