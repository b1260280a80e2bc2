//! Path rows between the nodes: a keep-out disc that a coarse mesh can pass between two
//! nodes, and does, unless the disc's row holds between them too.

use slew_lgl::{
    solve, InitialGuess, Mesh, OcpSolution, OptimalControlProblem, ProblemBounds, SqpSettings,
    SqpStatus,
};

/// A point in the plane, `x'' = u` with `|u_x| <= 1` and `|u_y| <= 0.3`, from rest at the
/// origin to rest at `(4, 0)`, kept out of the disc of radius `R` about `(2, 0.1)`:
/// `R^2 - (x - 2)^2 - (y - 0.1)^2 <= 0`, a row of the state alone. The way round the disc
/// costs time: in the 4 time units of the straight slew the point can move 0.3 aside and
/// back, less than the disc's 0.5 below the axis.
struct Disc;

const R: f64 = 0.6;
const CENTRE: (f64, f64) = (2.0, 0.1);

impl OptimalControlProblem for Disc {
    fn state_dim(&self) -> usize {
        4
    }
    fn control_dim(&self) -> usize {
        2
    }
    fn dynamics(&self, x: &[f64], u: &[f64], f: &mut [f64]) {
        f.copy_from_slice(&[x[2], x[3], u[0], u[1]]);
    }
    fn dynamics_jacobian(&self, _x: &[f64], _u: &[f64], fx: &mut [f64], fu: &mut [f64]) {
        fx.fill(0.0);
        fx[2] = 1.0;
        fx[4 + 3] = 1.0;
        fu.fill(0.0);
        fu[2 * 2] = 1.0;
        fu[3 * 2 + 1] = 1.0;
    }
    fn path_count(&self) -> usize {
        1
    }
    fn path(&self, x: &[f64], _u: &[f64], g: &mut [f64]) {
        g[0] = R * R - (x[0] - CENTRE.0).powi(2) - (x[1] - CENTRE.1).powi(2);
    }
    fn path_jacobian(&self, x: &[f64], _u: &[f64], gx: &mut [f64], gu: &mut [f64]) {
        gx.copy_from_slice(&[-2.0 * (x[0] - CENTRE.0), -2.0 * (x[1] - CENTRE.1), 0.0, 0.0]);
        gu.fill(0.0);
    }
    fn path_rows_between_nodes(&self) -> Vec<usize> {
        vec![0]
    }
    fn bounds(&self) -> ProblemBounds {
        ProblemBounds {
            state_lower: vec![-10.0; 4],
            state_upper: vec![10.0; 4],
            control_lower: vec![-1.0, -0.3],
            control_upper: vec![1.0, 0.3],
            initial_state: vec![Some(0.0); 4],
            final_state: vec![Some(4.0), Some(0.0), Some(0.0), Some(0.0)],
            final_state_lower: Vec::new(),
            final_state_upper: Vec::new(),
            final_linear: Vec::new(),
            final_time: (0.1, 20.0),
        }
    }
}

/// Solved on two segments of 5 nodes from a path that bows below the disc, with the disc's
/// row at `points` points a gap between the nodes too.
fn solved(points: usize) -> OcpSolution {
    let settings = SqpSettings {
        path_points_between_nodes: points,
        ..SqpSettings::default()
    };
    let at = |s: f64| {
        let bow = -(std::f64::consts::PI * s).sin();
        (vec![4.0 * s, bow, 0.0, 0.0], vec![0.0, 0.0])
    };
    let guess = InitialGuess { tf: 5.0, at: &at };
    let out = solve(&Disc, &Mesh::uniform(2, 5), &guess, &settings, &mut ()).expect("valid");
    assert_eq!(out.solution.status, SqpStatus::Converged, "points {points}");
    out.solution
}

/// The deepest the interpolated path enters the disc, on 2001 points over the slew: the
/// largest `R - distance from the centre`.
fn deepest_entry(s: &OcpSolution) -> f64 {
    (0..=2000)
        .map(|i| {
            let (x, _) = s.sample(s.tf * i as f64 / 2000.0);
            R - (x[0] - CENTRE.0).hypot(x[1] - CENTRE.1)
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn rows_between_nodes_keep_the_interpolated_path_out_of_the_disc() {
    let (at_nodes, between) = (solved(0), solved(2));
    let (cut, kept) = (deepest_entry(&at_nodes), deepest_entry(&between));
    println!(
        "tf {} -> {}, deepest entry {cut:e} -> {kept:e}",
        at_nodes.tf, between.tf
    );
    // With rows at the nodes alone, the coarse mesh passes the disc between two nodes.
    assert!(cut > 0.05, "deepest entry at the nodes alone {cut}");
    // With two points a gap, the polynomial is held out at every third of a gap: what it
    // can still enter between those points is far less.
    assert!(kept < 0.2 * cut, "{cut} -> {kept}");
    // The extra rows cannot make the plan faster.
    assert!(between.tf >= at_nodes.tf - 1e-9);
}
