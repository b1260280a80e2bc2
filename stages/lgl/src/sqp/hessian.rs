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
/// `curvature_weight`; every variable, the durations included, gets the larger of
/// `hessian_floor` and the proximal term added on the diagonal.
pub(crate) fn hessian<P: OptimalControlProblem>(
    t: &Transcription<P>,
    z: &[f64],
    multipliers: &[f64],
    settings: &SqpSettings,
    proximal: f64,
) -> Triplets {
    let mut h: Triplets = Vec::new();
    let mut diagonal = vec![settings.hessian_floor.max(proximal); t.variables()];
    if settings.hessian == HessianKind::Exact {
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
    let (mut plus, mut minus) = (vec![0.0; b], vec![0.0; b]);
    let mut block = DMatrix::<f64>::zeros(b, b);
    for a in 0..b {
        let step = DIFFERENCE_STEP * (1.0 + point[a].abs());
        let mut p = point.clone();
        p[a] += step;
        t.node_lagrangian_gradient(&p[..nx], &p[nx..], half, nu_defect, mu, &mut plus);
        p[a] -= 2.0 * step;
        t.node_lagrangian_gradient(&p[..nx], &p[nx..], half, nu_defect, mu, &mut minus);
        for r in 0..b {
            block[(r, a)] = (plus[r] - minus[r]) / (2.0 * step);
        }
    }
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
