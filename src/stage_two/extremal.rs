//! The optimised switch times as a solution on LGL nodes: the states by integrating the
//! bang-bang plan forward, the costates by integrating the adjoint equations backward from
//! the end conditions' multipliers, `lambda(tf) = (dr/dx)^T mu` (Bryson & Ho, *Applied
//! Optimal Control*, eq. 2.7.6 with `Phi = tf`), and Pontryagin's condition checked along the
//! whole path: every torque `u_j = -M_j sign(lambda_w,j / I_j)`, the switching function
//! changing sign only at that axis's switches. A solution built so has `H = lambda . f = -1`
//! (the free-tf transversality condition, which the switch-time stationarity in tf is) at
//! every instant, to the integration's accuracy.

use slew_lgl::{LglRule, OcpSolution, SqpStatus};

use crate::domain::attitude::{state_derivative, Vector3};
use crate::domain::units::NormalisedSlew;
use crate::stage_two::fixed_step::{costate_rate, end_error_adjoint, rk4_step, STEPS_PER_ARC};
use crate::stage_two::switch_time::Optimised;

/// The switching function of an axis may have the torque's sign (against Pontryagin's
/// condition) by at most this share of its largest magnitude: where it crosses zero at a
/// switch, the samples next to it are at rounding level.
const SIGN_TOLERANCE: f64 = 1e-6;

/// One RK4 step of the state and costate together, under constant torque `u`.
fn rk4_pair(inertia: &Vector3, y: &[f64; 14], u: &Vector3, h: f64) -> [f64; 14] {
    let rhs = |y: &[f64; 14]| -> [f64; 14] {
        let x: [f64; 7] = std::array::from_fn(|i| y[i]);
        let l: [f64; 7] = std::array::from_fn(|i| y[7 + i]);
        let (f, g) = (
            state_derivative(inertia, &x, u),
            costate_rate(inertia, &x, &l),
        );
        std::array::from_fn(|i| if i < 7 { f[i] } else { g[i - 7] })
    };
    let along = |y: &[f64; 14], k: &[f64; 14], a: f64| std::array::from_fn(|i| y[i] + a * k[i]);
    let k1 = rhs(y);
    let k2 = rhs(&along(y, &k1, 0.5 * h));
    let k3 = rhs(&along(y, &k2, 0.5 * h));
    let k4 = rhs(&along(y, &k3, h));
    std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// The arcs of the plan: `(begin, end, torque)`, in order, none empty.
fn arcs(o: &Optimised) -> Vec<(f64, f64, Vector3)> {
    let mut edges = o.torque.breakpoints();
    edges.retain(|&t| t > 0.0 && t < o.tf);
    edges.insert(0, 0.0);
    edges.push(o.tf);
    edges
        .windows(2)
        .filter(|w| w[1] > w[0])
        .map(|w| (w[0], w[1], o.torque.at(0.5 * (w[0] + w[1]))))
        .collect()
}

/// The state at the end of the plan, integrated forward as the optimisation did.
fn end_state(slew: &NormalisedSlew, arcs: &[(f64, f64, Vector3)]) -> [f64; 7] {
    let (w, q) = (slew.initial_rates, slew.initial);
    let mut x = [w[0], w[1], w[2], q[0], q[1], q[2], q[3]];
    for &(a, b, u) in arcs {
        let h = (b - a) / STEPS_PER_ARC as f64;
        for _ in 0..STEPS_PER_ARC {
            x = rk4_step(&slew.inertia, &x, &u, h);
        }
    }
    x
}

/// Where an axis's switching function has its torque's sign, against Pontryagin's condition:
/// `(axis, begin, end)` in normalised time. On such an interval the torque should take the
/// other sign, so two switches are missing there (one at either end of the slew).
pub(super) type WrongSign = Vec<(usize, f64, f64)>;

/// One node of the solution: time, segment, state, control, costate, H.
type Node = (f64, usize, Vec<f64>, Vec<f64>, Vec<f64>, f64);

/// The optimised plan as a solution on `nodes` LGL nodes per arc (the arcs are the segments,
/// with `path_constraints` zero multipliers per node), status converged, with its first-order
/// gain: `2 sum_j int max(0, S_j u_j) dt` over the slew (normalised time), the decrease of
/// `int lambda . f dt` if every torque took Pontryagin's sign on the intervals where it does
/// not, which with `H = -1` is the final time that would save to first order (Bryson & Ho,
/// sec. 2.8, the first variation); 0 for an extremal. Where Pontryagin's condition fails and
/// the gain exceeds `accept_gain` (0: the condition must hold), the intervals where it fails.
pub(super) fn extremal(
    slew: &NormalisedSlew,
    o: &Optimised,
    nodes: usize,
    path_constraints: usize,
    accept_gain: f64,
) -> Result<(OcpSolution, f64), WrongSign> {
    let arcs = arcs(o);
    let rule = LglRule::new(nodes - 1);
    let x_end = end_state(slew, &arcs);
    // lambda(tf) = (dr/dx)^T mu.
    let l_end = end_error_adjoint(slew, &x_end, &o.multipliers);
    let mut y: [f64; 14] = std::array::from_fn(|i| if i < 7 { x_end[i] } else { l_end[i - 7] });
    // Backward, arc by arc, the nodes of each arc from its last to its first: between nodes
    // the steps are the arc's RK4 step or shorter, so no node costs accuracy.
    let mut by_arc: Vec<Vec<[f64; 14]>> = Vec::with_capacity(arcs.len());
    let mut largest = [0.0f64; 3];
    // (t, S_j sign(u_j)) at every step, latest first.
    let mut samples: [Vec<(f64, f64)>; 3] = Default::default();
    let mut gain = 0.0;
    for &(a, b, u) in arcs.iter().rev() {
        let length = b - a;
        let step = length / STEPS_PER_ARC as f64;
        let mut at_nodes = vec![[0.0; 14]; nodes];
        let mut t = b;
        for (i, tau) in rule.nodes.iter().enumerate().rev() {
            let node_t = a + 0.5 * length * (tau + 1.0);
            let span = t - node_t;
            let count = (span / step).ceil().max(1.0) as usize;
            for step in 1..=count {
                y = rk4_pair(&slew.inertia, &y, &u, -span / count as f64);
                let at = t - span * step as f64 / count as f64;
                for j in 0..3 {
                    let s = y[7 + j] / slew.inertia[j];
                    largest[j] = largest[j].max(s.abs());
                    samples[j].push((at, s * u[j].signum()));
                    gain += 2.0 * (s * u[j]).max(0.0) * span / count as f64;
                }
            }
            t = node_t;
            at_nodes[i] = y;
        }
        by_arc.push(at_nodes);
    }
    by_arc.reverse();
    let mut wrong = WrongSign::new();
    for j in 0..3 {
        let mut run: Option<(f64, f64)> = None;
        for &(t, v) in samples[j].iter().rev() {
            if v > SIGN_TOLERANCE * largest[j] {
                run = Some(run.map_or((t, t), |(a, _)| (a, t)));
            } else if let Some((a, b)) = run.take() {
                wrong.push((j, a, b));
            }
        }
        if let Some((a, b)) = run {
            wrong.push((j, a, b));
        }
    }
    if wrong.is_empty() {
        gain = 0.0;
    } else if gain > accept_gain {
        return Err(wrong);
    }
    let mut at: Vec<Node> = Vec::new();
    for (k, (&(a, b, u), at_nodes)) in arcs.iter().zip(&by_arc).enumerate() {
        for (tau, y) in rule.nodes.iter().zip(at_nodes) {
            let x: [f64; 7] = std::array::from_fn(|i| y[i]);
            let f = state_derivative(&slew.inertia, &x, &u);
            let h: f64 = y[7..].iter().zip(&f).map(|(a, b)| a * b).sum();
            let t = a + 0.5 * (b - a) * (tau + 1.0);
            at.push((t, k, x.to_vec(), u.to_vec(), y[7..].to_vec(), h));
        }
    }
    let costates: Vec<Vec<f64>> = at.iter().map(|n| n.4.clone()).collect();
    let hamiltonian: Vec<f64> = at.iter().map(|n| n.5).collect();
    // The costates are exact ones here, so the raw and the fitted are the same.
    let solution = OcpSolution {
        status: SqpStatus::Converged,
        tf: o.tf,
        durations: arcs.iter().map(|(a, b, _)| b - a).collect(),
        times: at.iter().map(|n| n.0).collect(),
        segment: at.iter().map(|n| n.1).collect(),
        states: at.iter().map(|n| n.2.clone()).collect(),
        controls: at.iter().map(|n| n.3.clone()).collect(),
        costates_fitted: costates.clone(),
        costates,
        hamiltonian_fitted: hamiltonian.clone(),
        hamiltonian,
        path_multipliers: vec![vec![0.0; path_constraints]; at.len()],
        mesh: slew_lgl::Mesh {
            degrees: vec![nodes - 1; arcs.len()],
            lengths: slew_lgl::SegmentLengths::Fixed(
                arcs.iter().map(|(a, b, _)| (b - a) / o.tf).collect(),
            ),
        },
    };
    Ok((solution, gain))
}
