//! The optimal-control problem the engine solves: minimum final time subject to dynamics
//! `x' = f(x, u)`, path constraints `g(x, u) <= 0`, box bounds on states and controls, fixed
//! initial and final state components, linear conditions `a . x(tf) = b` on the final state
//! (a target manifold: the transversality conditions on the costates then come with their
//! multipliers) and bounds on the final time.

/// A minimum-time optimal-control problem. Jacobians are dense, row-major.
pub trait OptimalControlProblem: Sync {
    /// Number of states.
    fn state_dim(&self) -> usize;
    /// Number of controls.
    fn control_dim(&self) -> usize;
    /// `f(x, u)` into `f`.
    fn dynamics(&self, x: &[f64], u: &[f64], f: &mut [f64]);
    /// `df/dx` (`nx x nx`) into `fx` and `df/du` (`nx x nu`) into `fu`.
    fn dynamics_jacobian(&self, x: &[f64], u: &[f64], fx: &mut [f64], fu: &mut [f64]);
    /// Number of path constraints per node.
    fn path_count(&self) -> usize {
        0
    }
    /// `g(x, u) <= 0` into `g`.
    fn path(&self, _x: &[f64], _u: &[f64], _g: &mut [f64]) {}
    /// `dg/dx` (`np x nx`) and `dg/du` (`np x nu`).
    fn path_jacobian(&self, _x: &[f64], _u: &[f64], _gx: &mut [f64], _gu: &mut [f64]) {}
    /// Whether path row `p` is convex in `(x, u)` (a norm bound, say). A convex row's
    /// curvature enters the SQP's Hessian at full weight, not scaled by
    /// `SqpSettings::curvature_weight`: clipping drops nothing from it, so nothing is
    /// overcharged, and scaled down it lets each QP step across the curved boundary and back
    /// (`sqp::hessian`). Default: no row is.
    fn path_row_is_convex(&self, _p: usize) -> bool {
        false
    }
    /// The path rows that read the state alone and are to hold between the nodes too: with
    /// `SqpSettings::path_points_between_nodes` set, each is also a row at that many points
    /// in every gap between consecutive nodes of a segment, evaluated on the state the
    /// segment's polynomial interpolates there. A row at a node holds only at that instant,
    /// and the optimiser can place nodes on either side of a keep-out region and cut through
    /// it between them; these rows take that freedom away. The control passed at such a
    /// point is the interpolated control, and the row's control Jacobian is not read there
    /// (a bang-bang control is not its polynomial). Default: none.
    fn path_rows_between_nodes(&self) -> Vec<usize> {
        Vec::new()
    }
    /// The state components the rows between nodes read: only their columns are written in
    /// those rows' Jacobian (each row there reads every node of its segment, so a component it
    /// does not read would be a column of zeros per node, which the QP would still carry).
    /// Default: every component.
    fn between_nodes_state_components(&self) -> Vec<usize> {
        (0..self.state_dim()).collect()
    }
    /// Bounds and boundary conditions.
    fn bounds(&self) -> ProblemBounds;
}

/// Bounds and boundary conditions of a problem.
#[derive(Debug, Clone, PartialEq)]
pub struct ProblemBounds {
    /// Lower bound of each state (may be `-inf`).
    pub state_lower: Vec<f64>,
    /// Upper bound of each state (may be `inf`).
    pub state_upper: Vec<f64>,
    /// Lower bound of each control.
    pub control_lower: Vec<f64>,
    /// Upper bound of each control.
    pub control_upper: Vec<f64>,
    /// Initial state components that are fixed.
    pub initial_state: Vec<Option<f64>>,
    /// Final state components that are fixed.
    pub final_state: Vec<Option<f64>>,
    /// Bounds on the final state alone, beside `state_lower` and `state_upper`: one per state,
    /// or empty for none. A sign, say: a unit quaternion fixed at the end on three components
    /// has its fourth implied only up to sign, and the other sign is another attitude.
    pub final_state_lower: Vec<f64>,
    /// Upper bounds on the final state alone (as `final_state_lower`).
    pub final_state_upper: Vec<f64>,
    /// Linear conditions on the final state, beside the fixed components: each row
    /// `coefficients . x(tf) = value`, with `state_dim` coefficients.
    pub final_linear: Vec<LinearCondition>,
    /// Bounds on the final time (`0 < min < max`).
    pub final_time: (f64, f64),
}

/// One linear condition `coefficients . x(tf) = value` on the final state.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearCondition {
    /// One coefficient per state.
    pub coefficients: Vec<f64>,
    /// The right-hand side.
    pub value: f64,
}
