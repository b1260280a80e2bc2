//! Costates from the NLP's multipliers: the covector mapping (`lambda = -nu / w`, Fahroo & Ross
//! 2001; docs/method.md, section 4) and a fitted estimate free of the LGL zig-zag.
//!
//! The KKT conditions make the raw estimate satisfy the collocated adjoint equation
//! `D lambda + (T/2) f_x' lambda + g_x' mu / w = 0` (with the path rows between nodes, their
//! share of `g_x' mu` at each node: `Transcription::between_node_forces`) at the interior nodes of each segment only.
//! That leaves a spurious mode per segment and component: a degree-N polynomial whose
//! derivative vanishes at every interior node, `P_N(tau)`, which alternates in sign from node
//! to node and is largest at the ends: the zig-zag seen on bang-bang problems. The fitted
//! estimate imposes the adjoint equation at every node (the "closure conditions" of Ross &
//! Fahroo) and continuity at the joints (but for a jump along `g_x` where a path row is active
//! at a joint: [`joint_jumps`]), and among those solutions takes the one closest to the raw
//! estimate in least squares: it removes the mode and keeps the rest. Nothing in the fit
//! imposes `H = -1`, so the flatness of `H` computed from it is a genuine check.

use nalgebra::{DMatrix, DVector};

use crate::problem::OptimalControlProblem;
use crate::transcription::Transcription;

/// Weight of the raw estimate against the adjoint equations: small, so the equations hold to
/// about its square and the raw data only pick the member of the solution family.
const DATA_WEIGHT: f64 = 1e-4;

/// The raw estimate `-nu / w` at every (segment, node).
pub(crate) fn raw_costates<P: OptimalControlProblem>(
    t: &Transcription<P>,
    multipliers: &[f64],
) -> Vec<Vec<f64>> {
    let nx = t.nx;
    let mut out = Vec::with_capacity(t.control_nodes);
    let mut row = 0;
    for rule in &t.rules {
        for w in &rule.weights {
            out.push((0..nx).map(|j| -multipliers[row * nx + j] / w).collect());
            row += 1;
        }
    }
    out
}

/// A path row may jump the costate at a joint where it is active there, `g >= -ACTIVE_ROW` at
/// the joint's state (the SQP holds an active row to its feasibility tolerance, 1e-7 by
/// default; a keep-out cone's row off by 1e-6 in the cosine is 1e-4 to 7e-4 deg off an edge
/// of 45 to 5 deg)...
const ACTIVE_ROW: f64 = 1e-6;
/// ...and its multipliers at the joint's two nodes sum to at least this share of the largest
/// defect multiplier: an impulse the costates feel. Interior-point duals of rows that are not
/// active are at rounding level (corpus slew 70, no cone active: 2e-12 at every node, where a
/// share alone of the largest row dual had let a free jump take up the fit's misfit at every
/// joint, and max |H + 1| went from 0.03 to 48; corpus slew 44's touch: 2.7 at each of the
/// joint's nodes, as large as the largest defect multiplier).
const IMPULSE_SHARE: f64 = 1e-6;

/// The two control nodes at joint `k`: the last of segment `k` and the first of `k + 1`.
fn joint_nodes<P: OptimalControlProblem>(t: &Transcription<P>, k: usize) -> (usize, usize) {
    (
        t.control_node(k, t.rules[k].len() - 1),
        t.control_node(k + 1, 0),
    )
}

/// The path rows active at each joint (`ACTIVE_ROW`, `IMPULSE_SHARE`), each with `g_x` at
/// the joint's state: where the costate may jump, and in which direction.
fn joint_jumps<P: OptimalControlProblem>(
    t: &Transcription<P>,
    z: &[f64],
    multipliers: &[f64],
) -> Vec<Vec<(usize, Vec<f64>)>> {
    let (nx, nu, np) = (t.nx, t.nu, t.np);
    let joints = t.segments().saturating_sub(1);
    if np == 0 {
        return vec![Vec::new(); joints];
    }
    let mu = |c: usize| &multipliers[t.equality_rows + c * np..t.equality_rows + (c + 1) * np];
    let largest = multipliers[..t.equality_rows]
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let (mut g, mut gx, mut gu) = (vec![0.0; np], vec![0.0; np * nx], vec![0.0; np * nu]);
    (0..joints)
        .map(|k| {
            let (end, start) = joint_nodes(t, k);
            let s = t.state_node(k, t.rules[k].len() - 1);
            let x = &z[t.x_index(s, 0)..t.x_index(s, 0) + nx];
            let u = &z[t.u_index(end, 0)..t.u_index(end, 0) + nu];
            t.problem.path(x, u, &mut g);
            t.problem.path_jacobian(x, u, &mut gx, &mut gu);
            (0..np)
                .filter(|&p| {
                    g[p] >= -ACTIVE_ROW && mu(end)[p] + mu(start)[p] >= IMPULSE_SHARE * largest
                })
                .map(|p| (p, gx[p * nx..(p + 1) * nx].to_vec()))
                .collect()
        })
        .collect()
}

/// The fitted estimate (see the module docs).
pub(crate) fn fitted_costates<P: OptimalControlProblem>(
    t: &Transcription<P>,
    z: &[f64],
    multipliers: &[f64],
    raw: &[Vec<f64>],
) -> Vec<Vec<f64>> {
    let (nx, nu, np) = (t.nx, t.nu, t.np);
    let joints = t.segments() - 1;
    // Where a path row is active at a joint (a touch of a state constraint, or the entry or
    // exit of an arc along it) the costate jumps there along `g_x`: `lambda(tau-) =
    // lambda(tau+) + eta g_x` (Hartl, Sethi and Vickson 1995, SIAM Review 37(2), the jump
    // condition). The node multipliers at the joint are that impulse; a polynomial cannot
    // follow it inside a segment, so it is moved to the joint as an unknown `eta`, and `H`
    // stays continuous there, since `g_x . f = dg/dt = 0` where the path meets the edge
    // tangentially.
    let jumps = joint_jumps(t, z, multipliers);
    let etas: usize = jumps.iter().map(Vec::len).sum();
    let states = t.control_nodes * nx;
    let unknowns = states + etas;
    let rows = states + joints * nx;
    let mut a = DMatrix::<f64>::zeros(rows, unknowns);
    let mut rhs = DVector::<f64>::zeros(rows);
    let mut fx = vec![0.0; nx * nx];
    let mut fu = vec![0.0; nx * nu];
    let mut gx = vec![0.0; np * nx];
    let mut gu = vec![0.0; np * nu];
    let col = |c: usize, j: usize| c * nx + j;
    // The rows whose impulse at a control node is carried by a jump instead.
    let mut jumped = vec![Vec::new(); t.control_nodes];
    for (k, rows_here) in jumps.iter().enumerate() {
        let (end, start) = joint_nodes(t, k);
        for (p, _) in rows_here {
            jumped[end].push(*p);
            jumped[start].push(*p);
        }
    }
    // Path rows between nodes push on the adjoint equations of their segment's nodes.
    let between = t.between_node_forces(z, multipliers);
    let mut row = 0;
    for k in 0..t.segments() {
        let rule = &t.rules[k];
        let half = 0.5 * z[t.t_index(k)];
        for i in 0..rule.len() {
            let s = t.state_node(k, i);
            let c = t.control_node(k, i);
            let x = &z[t.x_index(s, 0)..t.x_index(s, 0) + nx];
            let u = &z[t.u_index(c, 0)..t.u_index(c, 0) + nu];
            t.problem.dynamics_jacobian(x, u, &mut fx, &mut fu);
            if np > 0 {
                t.problem.path_jacobian(x, u, &mut gx, &mut gu);
            }
            let mu = &multipliers[t.equality_rows + c * np..t.equality_rows + (c + 1) * np];
            for j in 0..nx {
                for l in 0..rule.len() {
                    a[(row, col(t.control_node(k, l), j))] += rule.d(i, l);
                }
                for m in 0..nx {
                    a[(row, col(c, m))] += half * fx[m * nx + j];
                }
                let path: f64 = (0..np)
                    .filter(|p| !jumped[c].contains(p))
                    .map(|p| gx[p * nx + j] * mu[p])
                    .sum::<f64>()
                    + between[col(c, j)];
                rhs[row] = -path / rule.weights[i];
                row += 1;
            }
        }
    }
    let mut eta = states;
    for (k, rows_here) in jumps.iter().enumerate() {
        let (end, start) = joint_nodes(t, k);
        for j in 0..nx {
            a[(row + j, col(end, j))] = 1.0;
            a[(row + j, col(start, j))] = -1.0;
        }
        for (_, g) in rows_here {
            for j in 0..nx {
                a[(row + j, eta)] = -g[j];
            }
            eta += 1;
        }
        row += nx;
    }
    // Scale the data weight to the equations' size so it stays small for any N and T.
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1.0);
    let eps = DATA_WEIGHT * scale;
    let mut normal = a.transpose() * &a;
    let mut b = a.transpose() * rhs;
    // The data term is weighted by the quadrature weights (times the segment's half
    // duration): in that inner product P_N is orthogonal to every polynomial of lower degree,
    // so the spurious mode does not pull the fit.
    for k in 0..t.segments() {
        let half = 0.5 * z[t.t_index(k)];
        for (i, w) in t.rules[k].weights.iter().enumerate() {
            let c = t.control_node(k, i);
            for j in 0..nx {
                let index = col(c, j);
                let weight = eps * eps * w * half;
                normal[(index, index)] += weight;
                b[index] += weight * raw[c][j];
            }
        }
    }
    let Some(cholesky) = normal.cholesky() else {
        return raw.to_vec();
    };
    let solution = cholesky.solve(&b);
    (0..t.control_nodes)
        .map(|c| (0..nx).map(|j| solution[col(c, j)]).collect())
        .collect()
}
