//! The Hessian of the Lagrangian: per-node blocks in `(x, u)` by central differences of the
//! analytic gradient, made positive semidefinite and weighted, plus a proximal diagonal.

use nalgebra::{DMatrix, SymmetricEigen};

use crate::problem::OptimalControlProblem;
use crate::settings::{HessianKind, SqpSettings};
use crate::transcription::Transcription;

/// Relative step of the central differences, `h = 1e-6 (1 + |x|)`: near the cube root of
/// machine epsilon, where truncation and rounding errors of a central difference balance.
const DIFFERENCE_STEP: f64 = 1e-6;

/// The Hessian as upper-triangular triplets `(row, col, value)`.
pub(crate) type Triplets = Vec<(usize, usize, f64)>;

/// `H v` for the symmetric `H` stored as its upper triangle.
pub(crate) fn symmetric_product(h: &Triplets, v: &[f64], n: usize) -> Vec<f64> {
    let mut out = vec![0.0; n];
    for &(r, c, x) in h {
        out[r] += x * v[c];
        if r != c {
            out[c] += x * v[r];
        }
    }
    out
}

/// Per-node blocks of the Lagrangian's Hessian in `(x, u)`, by central differences of the
/// analytic gradient, symmetrised, negative eigenvalues clipped to zero and the rest scaled by
/// `curvature_weight` (the convex path rows' part at full weight); every variable, the
/// durations included, gets the larger of `hessian_floor` and the proximal term added on the
/// diagonal, and each variable its own flip damping (`damping`, empty for none).
pub(crate) fn hessian<P: OptimalControlProblem>(
    t: &Transcription<P>,
    z: &[f64],
    multipliers: &[f64],
    settings: &SqpSettings,
    proximal: f64,
    damping: &[f64],
) -> Triplets {
    let mut h: Triplets = Vec::new();
    let mut diagonal = vec![settings.hessian_floor.max(proximal); t.variables()];
    for (d, extra) in diagonal.iter_mut().zip(damping) {
        *d += extra;
    }
    if settings.hessian == HessianKind::Exact {
        // The blocks read each node's plain-defect multipliers.
        let multipliers = &t.defect_multipliers(z, multipliers);
        let mut row = 0;
        for k in 0..t.segments() {
            for i in 0..t.rules[k].len() {
                node_block(
                    t,
                    z,
                    multipliers,
                    settings,
                    (k, i, row),
                    &mut h,
                    &mut diagonal,
                );
                row += 1;
            }
        }
    }
    for (i, d) in diagonal.into_iter().enumerate() {
        h.push((i, i, d));
    }
    h
}

/// The clipped, weighted block of node `i` of segment `k` (its defect and path rows are
/// number `row`), off-diagonal entries into `h`, diagonal ones added to `diagonal`.
fn node_block<P: OptimalControlProblem>(
    t: &Transcription<P>,
    z: &[f64],
    multipliers: &[f64],
    settings: &SqpSettings,
    (k, i, row): (usize, usize, usize),
    h: &mut Triplets,
    diagonal: &mut [f64],
) {
    let (nx, nu, np) = (t.nx, t.nu, t.np);
    let b = nx + nu;
    let half = 0.5 * z[t.t_index(k)];
    let s = t.state_node(k, i);
    let c = t.control_node(k, i);
    let nu_defect = &multipliers[row * nx..(row + 1) * nx];
    let mu = &multipliers[t.equality_rows + row * np..t.equality_rows + (row + 1) * np];
    if nu_defect.iter().all(|v| *v == 0.0) && mu.iter().all(|v| *v == 0.0) {
        return;
    }
    let mut point = vec![0.0; b];
    point[..nx].copy_from_slice(&z[t.x_index(s, 0)..t.x_index(s, 0) + nx]);
    point[nx..].copy_from_slice(&z[t.u_index(c, 0)..t.u_index(c, 0) + nu]);
    // The convex rows' multipliers apart: their curvature is kept at full weight, so it is
    // added divided by the weight that scales the whole clipped block below, which keeps the
    // clipped sum `clip(w H_rest + H_convex)`. Without such a row the block is as before.
    let convex = &t.convex_path_rows;
    let active_convex = mu.iter().zip(convex).any(|(m, c)| *c && *m != 0.0);
    let block = if active_convex {
        let (mut rest, mut kept) = (mu.to_vec(), mu.to_vec());
        for (p, c) in convex.iter().enumerate() {
            if *c {
                rest[p] = 0.0;
            } else {
                kept[p] = 0.0;
            }
        }
        differenced(t, &point, half, nu_defect, &rest)
            + differenced(t, &point, half, &vec![0.0; nx], &kept) / settings.curvature_weight
    } else {
        differenced(t, &point, half, nu_defect, mu)
    };
    let symmetric = 0.5 * (&block + block.transpose());
    let eigen = SymmetricEigen::new(symmetric);
    let clipped = eigen
        .eigenvalues
        .map(|v| settings.curvature_weight * v.max(0.0));
    let psd =
        &eigen.eigenvectors * DMatrix::from_diagonal(&clipped) * eigen.eigenvectors.transpose();
    let index = |a: usize| {
        if a < nx {
            t.x_index(s, a)
        } else {
            t.u_index(c, a - nx)
        }
    };
    for a in 0..b {
        for bb in 0..b {
            let (ra, cb) = (index(a), index(bb));
            if ra < cb {
                h.push((ra, cb, psd[(a, bb)]));
            } else if ra == cb {
                diagonal[ra] += psd[(a, a)];
            }
        }
    }
}

/// The Hessian of node `point`'s share of the Lagrangian with defect multipliers `nu` and path
/// multipliers `mu`: central differences of its analytic gradient, one column per variable.
fn differenced<P: OptimalControlProblem>(
    t: &Transcription<P>,
    point: &[f64],
    half: f64,
    nu: &[f64],
    mu: &[f64],
) -> DMatrix<f64> {
    let (nx, b) = (t.nx, point.len());
    let (mut plus, mut minus) = (vec![0.0; b], vec![0.0; b]);
    let mut block = DMatrix::<f64>::zeros(b, b);
    let mut p = point.to_vec();
    for a in 0..b {
        let step = DIFFERENCE_STEP * (1.0 + point[a].abs());
        p[a] = point[a] + step;
        t.node_lagrangian_gradient(&p[..nx], &p[nx..], half, nu, mu, &mut plus);
        // As `point[a] + step - 2 step`, not `point[a] - step`: the same rounding as the
        // plans recorded in fixtures/regression.
        p[a] -= 2.0 * step;
        t.node_lagrangian_gradient(&p[..nx], &p[nx..], half, nu, mu, &mut minus);
        p[a] = point[a];
        for r in 0..b {
            block[(r, a)] = (plus[r] - minus[r]) / (2.0 * step);
        }
    }
    block
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::ProblemBounds;
    use crate::settings::Mesh;
    use crate::test_problems::DoubleIntegrator;

    /// The double integrator with the convex path row `v^2 - 1 <= 0`, flagged convex or not.
    struct SquaredSpeed {
        base: DoubleIntegrator,
        convex: bool,
    }

    impl OptimalControlProblem for SquaredSpeed {
        fn state_dim(&self) -> usize {
            self.base.state_dim()
        }
        fn control_dim(&self) -> usize {
            self.base.control_dim()
        }
        fn dynamics(&self, x: &[f64], u: &[f64], f: &mut [f64]) {
            self.base.dynamics(x, u, f);
        }
        fn dynamics_jacobian(&self, x: &[f64], u: &[f64], fx: &mut [f64], fu: &mut [f64]) {
            self.base.dynamics_jacobian(x, u, fx, fu);
        }
        fn path_count(&self) -> usize {
            1
        }
        fn path(&self, x: &[f64], _u: &[f64], g: &mut [f64]) {
            g[0] = x[1] * x[1] - 1.0;
        }
        fn path_jacobian(&self, x: &[f64], _u: &[f64], gx: &mut [f64], gu: &mut [f64]) {
            gx.copy_from_slice(&[0.0, 2.0 * x[1]]);
            gu[0] = 0.0;
        }
        fn path_row_is_convex(&self, _p: usize) -> bool {
            self.convex
        }
        fn bounds(&self) -> ProblemBounds {
            self.base.bounds()
        }
    }

    /// The speed's diagonal entry at node 1 with that node's path multiplier 2: the row's
    /// curvature is `2 mu = 4`.
    fn speed_curvature(convex: bool) -> f64 {
        let problem = SquaredSpeed {
            base: DoubleIntegrator::rest_to_rest(1.0),
            convex,
        };
        let t = Transcription::new(&problem, &Mesh::uniform(1, 4), false, 0);
        let z: Vec<f64> = (0..t.variables()).map(|i| 0.1 + 0.01 * i as f64).collect();
        let mut multipliers = vec![0.0; t.equality_rows + t.inequality_rows];
        multipliers[t.equality_rows + 1] = 2.0;
        let settings = SqpSettings::default();
        let v = t.x_index(t.state_node(0, 1), 1);
        hessian(&t, &z, &multipliers, &settings, 0.0, &[])
            .iter()
            .filter(|(r, c, _)| *r == v && *c == v)
            .map(|(_, _, x)| x)
            .sum::<f64>()
            - settings.hessian_floor
    }

    #[test]
    fn a_convex_path_row_keeps_its_full_curvature() {
        let weight = SqpSettings::default().curvature_weight;
        // Tolerance: central differences of an exactly quadratic row, rounding only.
        assert!((speed_curvature(true) - 4.0).abs() < 1e-6);
        assert!((speed_curvature(false) - weight * 4.0).abs() < 1e-6);
    }
}
