//! Legendre-Gauss-Lobatto nodes, quadrature weights and the differentiation matrix
//! (Canuto, Hussaini, Quarteroni & Zang, *Spectral Methods*, 2006, section 2.3; docs/method.md
//! section 4).
//!
//! The `N + 1` nodes on [-1, 1] are the ends and the roots of `P_N'`. They are found by Newton
//! iteration from the Chebyshev-Gauss-Lobatto points on the identity
//! `(1 - x^2) P_N'(x) = N (P_{N-1}(x) - x P_N(x))`, which converges to machine precision for
//! every N tried here (up to 400).

/// Nodes, weights and differentiation matrix of one LGL rule.
#[derive(Debug, Clone, PartialEq)]
pub struct LglRule {
    /// Nodes `tau_0 = -1 < ... < tau_N = 1`.
    pub nodes: Vec<f64>,
    /// Quadrature weights `w_k = 2 / (N (N + 1) P_N(tau_k)^2)`.
    pub weights: Vec<f64>,
    /// Differentiation matrix, row-major `(N + 1) x (N + 1)`: `(D p)(tau_k) = p'(tau_k)` for
    /// every polynomial `p` of degree at most N.
    pub differentiation: Vec<f64>,
    /// `1 / P_N(tau_k)`: the barycentric interpolation weights.
    inverse_legendre: Vec<f64>,
}

/// `(P_N(x), P_{N-1}(x))` by the three-term recurrence.
fn legendre_pair(n: usize, x: f64) -> (f64, f64) {
    let (mut p_prev, mut p) = (1.0, x);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let next = ((2 * k - 1) as f64 * x * p - (k - 1) as f64 * p_prev) / k as f64;
        p_prev = p;
        p = next;
    }
    (p, p_prev)
}

impl LglRule {
    /// The rule of degree `n` (`n + 1` nodes), `n >= 1`.
    pub fn new(n: usize) -> Self {
        assert!(n >= 1, "an LGL rule needs at least two nodes");
        let count = n + 1;
        let mut nodes = vec![0.0; count];
        let nf = n as f64;
        for (k, node) in nodes.iter_mut().enumerate() {
            // Chebyshev-Gauss-Lobatto start, ascending.
            let mut x = -(std::f64::consts::PI * k as f64 / nf).cos();
            if k == 0 || k == n {
                *node = x.round();
                continue;
            }
            for _ in 0..100 {
                let (p, q) = legendre_pair(n, x);
                // f = (1 - x^2) P_N' / N = q - x p; f' = -(N + 1) p ... (Newton on the
                // identity; see the module docs).
                let f = q - x * p;
                let df = -(nf + 1.0) * p;
                let step = f / df;
                x -= step;
                if step.abs() < 1e-16 {
                    break;
                }
            }
            *node = x;
        }
        // Symmetrise: nodes are symmetric about 0 exactly.
        for k in 0..count / 2 {
            let m = 0.5 * (nodes[count - 1 - k] - nodes[k]);
            nodes[k] = -m;
            nodes[count - 1 - k] = m;
        }
        if count % 2 == 1 {
            nodes[n / 2] = 0.0;
        }
        let p: Vec<f64> = nodes.iter().map(|&x| legendre_pair(n, x).0).collect();
        let weights = p
            .iter()
            .map(|pk| 2.0 / (nf * (nf + 1.0) * pk * pk))
            .collect();
        let mut differentiation = vec![0.0; count * count];
        for k in 0..count {
            let mut row_sum = 0.0;
            for l in 0..count {
                if k != l {
                    let d = p[k] / (p[l] * (nodes[k] - nodes[l]));
                    differentiation[k * count + l] = d;
                    row_sum += d;
                }
            }
            // The diagonal as minus the off-diagonal sum ("negative sum trick", Baltensperger &
            // Trummer 2003): D times a constant is zero to round-off, which the closed form
            // (-N(N+1)/4, 0, ..., N(N+1)/4) only approaches.
            differentiation[k * count + k] = -row_sum;
        }
        Self {
            nodes,
            weights,
            differentiation,
            inverse_legendre: p.iter().map(|pk| 1.0 / pk).collect(),
        }
    }

    /// Number of nodes (`N + 1`).
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Never empty; present for clippy's `len_without_is_empty`.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The unit left null vector of the differentiation matrix, `v' D = 0`:
    /// `v_k = w_k P_N(tau_k) = 2 / (N (N + 1) P_N(tau_k))`, normalised. For every polynomial `p`
    /// of degree at most N, `sum_k v_k p'(tau_k)` is the LGL quadrature of `P_N p'`, exact
    /// (degree at most 2N - 1) and zero (`P_N` is orthogonal to every polynomial of lower degree).
    /// It is why the defects of a short segment are nearly dependent (the transcription's
    /// recombined defect, `SqpSettings::recombined_defects`).
    pub fn left_null_vector(&self) -> Vec<f64> {
        let norm = self
            .inverse_legendre
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt();
        self.inverse_legendre.iter().map(|v| v / norm).collect()
    }

    /// Entry `(k, l)` of the differentiation matrix.
    pub fn d(&self, k: usize, l: usize) -> f64 {
        self.differentiation[k * self.len() + l]
    }

    /// The Lagrange basis at `tau` in [-1, 1]: `l_k(tau)` for every node `k`, so that
    /// `sum_k l_k(tau) v_k` is [`LglRule::interpolate`] of `v` (the same barycentric form).
    pub fn basis(&self, tau: f64) -> Vec<f64> {
        if let Some(k) = self.nodes.iter().position(|&x| x == tau) {
            return (0..self.len())
                .map(|l| f64::from(u8::from(l == k)))
                .collect();
        }
        let terms: Vec<f64> = self
            .nodes
            .iter()
            .zip(&self.inverse_legendre)
            .map(|(&x, &w)| w / (tau - x))
            .collect();
        let denominator: f64 = terms.iter().sum();
        terms.iter().map(|w| w / denominator).collect()
    }

    /// Lagrange interpolation of nodal `values` at `tau` in [-1, 1], in barycentric form. For
    /// LGL nodes `l_k(x) = (x^2 - 1) P_N'(x) / (N (N + 1) P_N(x_k) (x - x_k))`, so the
    /// barycentric weights are `1 / P_N(x_k)`.
    pub fn interpolate(&self, values: &[f64], tau: f64) -> f64 {
        let mut numerator = 0.0;
        let mut denominator = 0.0;
        for (k, (&x, &v)) in self.nodes.iter().zip(values).enumerate() {
            let diff = tau - x;
            if diff == 0.0 {
                return v;
            }
            let w = self.inverse_legendre[k] / diff;
            numerator += w * v;
            denominator += w;
        }
        numerator / denominator
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `v' D = 0` to round-off, for rules of 2 to 31 nodes.
    #[test]
    fn the_left_null_vector_annihilates_the_differentiation_matrix() {
        for n in [1, 2, 3, 7, 12, 30] {
            let r = LglRule::new(n);
            let v = r.left_null_vector();
            let count = r.len();
            assert!((v.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-14);
            let largest = r.differentiation.iter().fold(0.0f64, |m, d| m.max(d.abs()));
            for l in 0..count {
                let s: f64 = (0..count).map(|k| v[k] * r.d(k, l)).sum();
                // Round-off: count terms of size up to `largest`.
                assert!(
                    s.abs() <= 1e-13 * largest * count as f64,
                    "n {n} column {l}: {s}"
                );
            }
        }
    }

    /// The basis reproduces `interpolate` and sums to one, at nodes and between them.
    #[test]
    fn the_basis_matches_interpolation() {
        let r = LglRule::new(7);
        let values: Vec<f64> = (0..r.len()).map(|i| (1.3 * i as f64).sin()).collect();
        for tau in [-1.0, -0.95, -0.3, 0.0, r.nodes[2], 0.41, 1.0] {
            let basis = r.basis(tau);
            let sum: f64 = basis.iter().sum();
            let combined: f64 = basis.iter().zip(&values).map(|(l, v)| l * v).sum();
            // Round-off of 8 terms of order 1.
            assert!((sum - 1.0).abs() < 1e-14, "tau {tau}: sum {sum}");
            assert!((combined - r.interpolate(&values, tau)).abs() < 1e-14);
        }
    }

    #[test]
    fn small_rules_match_closed_forms() {
        let r = LglRule::new(2);
        assert_eq!(r.nodes, vec![-1.0, 0.0, 1.0]);
        for (w, e) in r.weights.iter().zip([1.0 / 3.0, 4.0 / 3.0, 1.0 / 3.0]) {
            assert!((w - e).abs() < 1e-15);
        }
        let r = LglRule::new(4);
        let x = (3.0f64 / 7.0).sqrt();
        assert!((r.nodes[1] + x).abs() < 1e-15 && (r.nodes[3] - x).abs() < 1e-15);
        assert!((r.weights[0] - 0.1).abs() < 1e-15 && (r.weights[2] - 32.0 / 45.0).abs() < 1e-15);
    }
}
