//! The LGL rule against exact calculus: quadrature exact for degree <= 2N - 1,
//! differentiation exact for degree <= N, and the summation-by-parts identity.

use slew_lgl::LglRule;

/// `x^m` and its derivative and integral over [-1, 1].
fn monomial(m: usize, x: f64) -> f64 {
    x.powi(m as i32)
}

#[test]
fn quadrature_is_exact_to_degree_2n_minus_1() {
    for n in [3, 10, 25, 49, 100, 200] {
        let r = LglRule::new(n);
        for m in 0..2 * n {
            let q: f64 = r
                .nodes
                .iter()
                .zip(&r.weights)
                .map(|(&x, w)| w * monomial(m, x))
                .sum();
            let exact = if m % 2 == 1 {
                0.0
            } else {
                2.0 / (m + 1) as f64
            };
            // Sums of N terms of size <= 2/N: round-off ~ N eps.
            assert!(
                (q - exact).abs() < 1e-13,
                "N {n}, degree {m}: {q} vs {exact}"
            );
        }
    }
}

#[test]
fn differentiation_is_exact_to_degree_n() {
    for n in [3, 10, 25, 49, 100, 200] {
        let r = LglRule::new(n);
        let count = n + 1;
        // Legendre polynomials of degree <= N are well scaled on [-1, 1] (|P_m| <= 1, |P_m'| <=
        // m(m+1)/2), unlike monomials; compare D P_m with P_m' from the recurrence.
        for m in [0, 1, 2, n / 2, n - 1, n] {
            let values: Vec<f64> = r.nodes.iter().map(|&x| legendre(m, x).0).collect();
            for k in 0..count {
                let derivative: f64 = (0..count).map(|l| r.d(k, l) * values[l]).sum();
                let exact = legendre(m, r.nodes[k]).1;
                let scale = 1.0 + (m * (m + 1)) as f64 / 2.0;
                // 1e-12 relative to the largest derivative magnitude m(m+1)/2.
                assert!(
                    (derivative - exact).abs() < 1e-12 * scale * (count as f64).sqrt(),
                    "N {n}, P_{m}' at node {k}: {derivative} vs {exact}"
                );
            }
        }
    }
}

#[test]
fn summation_by_parts_holds() {
    for n in [5, 49, 200] {
        let r = LglRule::new(n);
        let c = n + 1;
        for i in 0..c {
            for j in 0..c {
                let v = r.weights[i] * r.d(i, j) + r.weights[j] * r.d(j, i);
                let expected = if i == j && i == 0 {
                    -1.0
                } else if i == j && i == n {
                    1.0
                } else {
                    0.0
                };
                assert!((v - expected).abs() < 1e-12, "N {n} ({i}, {j}): {v}");
            }
        }
    }
}

#[test]
fn interpolation_reproduces_polynomials_of_degree_n() {
    let r = LglRule::new(12);
    let values: Vec<f64> = r.nodes.iter().map(|&x| legendre(12, x).0 + x * x).collect();
    for i in 0..50 {
        let x = -1.0 + i as f64 * 0.0401;
        let exact = legendre(12, x).0 + x * x;
        assert!((r.interpolate(&values, x) - exact).abs() < 1e-13);
    }
}

/// `(P_m(x), P_m'(x))`.
fn legendre(m: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    let (mut d0, mut d1) = (0.0, 1.0);
    if m == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=m {
        let kf = k as f64;
        let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
        let d2 = d0 + (2.0 * kf - 1.0) * p1;
        p0 = p1;
        p1 = p2;
        d0 = d1;
        d1 = d2;
    }
    (p1, d1)
}
