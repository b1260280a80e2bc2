//! The LGL transcription: variables, constraints and their Jacobian for a mesh of segments.
//!
//! Variables `z = [X, U, T]`: states at the state nodes (segments share their joint node, so
//! states are continuous), controls at every node of every segment (a control may jump at a
//! joint, which is where a bang-bang switch belongs), and each segment's duration `T_k`
//! (`tf = sum T_k`). Defects at node i of segment k: `sum_l D_il X_l - (T_k / 2) f(X_i, U_i)`.
//!
//! The Jacobian's pattern is built once by the same routine that later fills its values, so
//! the two can never disagree; values are written in place into a fixed triplet list.

use crate::nodes::LglRule;
use crate::problem::{OptimalControlProblem, ProblemBounds};
use crate::settings::{Mesh, SegmentLengths};

/// One Jacobian entry's position.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Entry {
    /// Constraint row.
    pub row: usize,
    /// Variable column.
    pub col: usize,
}

/// The transcribed NLP of one problem on one mesh.
pub struct Transcription<'a, P: OptimalControlProblem> {
    pub(crate) problem: &'a P,
    pub(crate) nx: usize,
    pub(crate) nu: usize,
    pub(crate) np: usize,
    /// Which path rows the problem says are convex (asked once: the Hessian weights them apart).
    pub(crate) convex_path_rows: Vec<bool>,
    pub(crate) rules: Vec<LglRule>,
    /// First state node and first control node of each segment.
    pub(crate) state_offset: Vec<usize>,
    pub(crate) control_offset: Vec<usize>,
    pub(crate) state_nodes: usize,
    pub(crate) control_nodes: usize,
    pub(crate) mesh: Mesh,
    pub(crate) bounds: ProblemBounds,
    /// Equality rows: defects, fixed fractions, boundary conditions (fixed components, then
    /// the linear final conditions).
    pub(crate) equality_rows: usize,
    /// Rows of path constraints (the first inequality rows).
    pub(crate) path_rows: usize,
    /// All inequality rows: path, final-time bounds, segment minimum lengths, variable bounds.
    pub(crate) inequality_rows: usize,
    pub(crate) entries: Vec<Entry>,
    /// Lower and upper bound of every variable.
    pub(crate) lower: Vec<f64>,
    pub(crate) upper: Vec<f64>,
    fixed_boundary: Vec<(usize, f64)>,
    bounded: Vec<(usize, f64, bool)>,
}

/// Constraint values and Jacobian values at one point.
#[derive(Debug, Clone, Default)]
pub struct Evaluation {
    /// Equality constraint values (zero when satisfied).
    pub equality: Vec<f64>,
    /// Inequality constraint values (`<= 0` when satisfied).
    pub inequality: Vec<f64>,
    /// Jacobian values, in the order of [`Transcription::entries`].
    pub jacobian: Vec<f64>,
}

impl<'a, P: OptimalControlProblem> Transcription<'a, P> {
    /// Transcribes `problem` on `mesh` (which must be valid).
    pub fn new(problem: &'a P, mesh: &Mesh) -> Self {
        let (nx, nu, np) = (
            problem.state_dim(),
            problem.control_dim(),
            problem.path_count(),
        );
        let rules: Vec<LglRule> = mesh.degrees.iter().map(|&n| LglRule::new(n)).collect();
        let mut state_offset = Vec::new();
        let mut control_offset = Vec::new();
        let (mut s, mut c) = (0, 0);
        for &n in &mesh.degrees {
            state_offset.push(s);
            control_offset.push(c);
            s += n;
            c += n + 1;
        }
        let bounds = problem.bounds();
        let mut t = Self {
            problem,
            nx,
            nu,
            np,
            convex_path_rows: (0..np).map(|p| problem.path_row_is_convex(p)).collect(),
            rules,
            state_offset,
            control_offset,
            state_nodes: s + 1,
            control_nodes: c,
            mesh: mesh.clone(),
            bounds,
            equality_rows: 0,
            path_rows: 0,
            inequality_rows: 0,
            entries: Vec::new(),
            lower: Vec::new(),
            upper: Vec::new(),
            fixed_boundary: Vec::new(),
            bounded: Vec::new(),
        };
        t.set_variable_bounds();
        let mut entries = Vec::new();
        let z = t.midpoint();
        let mut eval = Evaluation::default();
        t.assemble(&z, &mut eval, &mut |e| entries.push(e));
        t.entries = entries;
        t.equality_rows = eval.equality.len();
        t.inequality_rows = eval.inequality.len();
        t.path_rows = np * t.control_nodes;
        t
    }

    /// Number of variables.
    pub fn variables(&self) -> usize {
        self.nx * self.state_nodes + self.nu * self.control_nodes + self.segments()
    }

    /// Number of segments.
    pub fn segments(&self) -> usize {
        self.rules.len()
    }

    /// Index of state component `j` at state node `s`.
    pub fn x_index(&self, s: usize, j: usize) -> usize {
        s * self.nx + j
    }

    /// Index of control component `j` at control node `c`.
    pub fn u_index(&self, c: usize, j: usize) -> usize {
        self.nx * self.state_nodes + c * self.nu + j
    }

    /// Index of segment `k`'s duration.
    pub fn t_index(&self, k: usize) -> usize {
        self.nx * self.state_nodes + self.nu * self.control_nodes + k
    }

    /// The state node of node `i` of segment `k`.
    pub fn state_node(&self, k: usize, i: usize) -> usize {
        self.state_offset[k] + i
    }

    /// The control node of node `i` of segment `k`.
    pub fn control_node(&self, k: usize, i: usize) -> usize {
        self.control_offset[k] + i
    }

    /// Final time of `z`.
    pub fn final_time(&self, z: &[f64]) -> f64 {
        (0..self.segments()).map(|k| z[self.t_index(k)]).sum()
    }

    fn minimum_duration(&self) -> Option<f64> {
        match &self.mesh.lengths {
            SegmentLengths::Free { min_fraction, .. } => {
                Some(min_fraction * self.bounds.final_time.0)
            }
            SegmentLengths::Fixed(_) => None,
        }
    }

    fn set_variable_bounds(&mut self) {
        let n = self.variables();
        self.lower = vec![f64::NEG_INFINITY; n];
        self.upper = vec![f64::INFINITY; n];
        for s in 0..self.state_nodes {
            for j in 0..self.nx {
                let i = self.x_index(s, j);
                self.lower[i] = self.bounds.state_lower[j];
                self.upper[i] = self.bounds.state_upper[j];
            }
        }
        for c in 0..self.control_nodes {
            for j in 0..self.nu {
                let i = self.u_index(c, j);
                self.lower[i] = self.bounds.control_lower[j];
                self.upper[i] = self.bounds.control_upper[j];
            }
        }
        let last = self.state_nodes - 1;
        for j in 0..self.nx {
            let i = self.x_index(last, j);
            if let Some(&b) = self.bounds.final_state_lower.get(j) {
                self.lower[i] = self.lower[i].max(b);
            }
            if let Some(&b) = self.bounds.final_state_upper.get(j) {
                self.upper[i] = self.upper[i].min(b);
            }
        }
        self.fixed_boundary = Vec::new();
        for j in 0..self.nx {
            if let Some(v) = self.bounds.initial_state[j] {
                self.fixed_boundary.push((self.x_index(0, j), v));
            }
            if let Some(v) = self.bounds.final_state[j] {
                self.fixed_boundary.push((self.x_index(last, j), v));
            }
        }
        self.bounded = Vec::new();
        for i in 0..n {
            if self.upper[i].is_finite() {
                self.bounded.push((i, self.upper[i], true));
            }
            if self.lower[i].is_finite() {
                self.bounded.push((i, self.lower[i], false));
            }
        }
        let tmin = self.minimum_duration().unwrap_or(0.0);
        for k in 0..self.segments() {
            let i = self.t_index(k);
            self.lower[i] = tmin;
        }
    }

    /// A point inside the bounds (for building the pattern).
    fn midpoint(&self) -> Vec<f64> {
        (0..self.variables())
            .map(
                |i| match (self.lower[i].is_finite(), self.upper[i].is_finite()) {
                    (true, true) => 0.5 * (self.lower[i] + self.upper[i]),
                    (true, false) => self.lower[i] + 1.0,
                    (false, true) => self.upper[i] - 1.0,
                    _ => 0.5,
                },
            )
            .collect()
    }

    /// Evaluates every constraint and Jacobian entry at `z` into `eval`; `pattern` is called
    /// with every entry's position, in the same order as the values. Rows: the defects, the
    /// fixed fractions and the boundary conditions (equalities), then the path constraints,
    /// the final-time bounds, the segments' minimum durations and the variable bounds.
    pub(crate) fn assemble(
        &self,
        z: &[f64],
        eval: &mut Evaluation,
        pattern: &mut dyn FnMut(Entry),
    ) {
        eval.equality.clear();
        eval.inequality.clear();
        eval.jacobian.clear();
        let mut rows = Rows {
            eval,
            pattern,
            row: 0,
        };
        self.defects(z, &mut rows);
        self.fixed_fractions(z, &mut rows);
        for &(i, v) in &self.fixed_boundary {
            rows.emit(i, 1.0);
            rows.equality(z[i] - v);
        }
        let last = self.x_index(self.state_nodes - 1, 0);
        for condition in &self.bounds.final_linear {
            let mut value = -condition.value;
            for (j, a) in condition.coefficients.iter().enumerate() {
                rows.emit(last + j, *a);
                value += a * z[last + j];
            }
            rows.equality(value);
        }
        let equality_rows = rows.row;
        self.path_constraints(z, &mut rows);
        let path_rows = rows.row - equality_rows;
        self.time_and_bounds(z, &mut rows);
        debug_assert_eq!(path_rows, self.np * self.control_nodes);
        debug_assert!(equality_rows == rows.eval.equality.len());
    }

    /// Defects at every node of every segment: `sum_l D_il X_l - (T_k / 2) f(X_i, U_i)`.
    fn defects(&self, z: &[f64], rows: &mut Rows) {
        let (nx, nu) = (self.nx, self.nu);
        let mut f = vec![0.0; nx];
        let mut fx = vec![0.0; nx * nx];
        let mut fu = vec![0.0; nx * nu];
        for k in 0..self.segments() {
            let rule = &self.rules[k];
            let n = rule.len();
            let half = 0.5 * z[self.t_index(k)];
            for i in 0..n {
                let s = self.state_node(k, i);
                let c = self.control_node(k, i);
                let x = &z[self.x_index(s, 0)..self.x_index(s, 0) + nx];
                let u = &z[self.u_index(c, 0)..self.u_index(c, 0) + nu];
                self.problem.dynamics(x, u, &mut f);
                self.problem.dynamics_jacobian(x, u, &mut fx, &mut fu);
                for j in 0..nx {
                    let mut value = -half * f[j];
                    for l in 0..n {
                        let d = rule.d(i, l);
                        value += d * z[self.x_index(self.state_node(k, l), j)];
                        let extra = if l == i { -half * fx[j * nx + j] } else { 0.0 };
                        rows.emit(self.x_index(self.state_node(k, l), j), d + extra);
                    }
                    for m in 0..nx {
                        if m != j {
                            rows.emit(self.x_index(s, m), -half * fx[j * nx + m]);
                        }
                    }
                    for m in 0..nu {
                        rows.emit(self.u_index(c, m), -half * fu[j * nu + m]);
                    }
                    rows.emit(self.t_index(k), -0.5 * f[j]);
                    rows.equality(value);
                }
            }
        }
    }

    /// Fixed fractions: `T_k - h_k sum T = 0` for all but the last segment.
    fn fixed_fractions(&self, z: &[f64], rows: &mut Rows) {
        if let SegmentLengths::Fixed(fractions) = &self.mesh.lengths {
            let tf = self.final_time(z);
            for (k, h) in fractions.iter().enumerate().take(self.segments() - 1) {
                for m in 0..self.segments() {
                    let coefficient = if m == k { 1.0 - h } else { -h };
                    rows.emit(self.t_index(m), coefficient);
                }
                rows.equality(z[self.t_index(k)] - h * tf);
            }
        }
    }

    /// The problem's path constraints `g(x, u) <= 0` at every node.
    fn path_constraints(&self, z: &[f64], rows: &mut Rows) {
        let (nx, nu, np) = (self.nx, self.nu, self.np);
        if np == 0 {
            return;
        }
        let mut g = vec![0.0; np];
        let mut gx = vec![0.0; np * nx];
        let mut gu = vec![0.0; np * nu];
        for k in 0..self.segments() {
            for i in 0..self.rules[k].len() {
                let s = self.state_node(k, i);
                let c = self.control_node(k, i);
                let x = &z[self.x_index(s, 0)..self.x_index(s, 0) + nx];
                let u = &z[self.u_index(c, 0)..self.u_index(c, 0) + nu];
                self.problem.path(x, u, &mut g);
                self.problem.path_jacobian(x, u, &mut gx, &mut gu);
                for p in 0..np {
                    for m in 0..nx {
                        rows.emit(self.x_index(s, m), gx[p * nx + m]);
                    }
                    for m in 0..nu {
                        rows.emit(self.u_index(c, m), gu[p * nu + m]);
                    }
                    rows.inequality(g[p]);
                }
            }
        }
    }

    /// The final-time bounds, the segments' minimum durations and the variable bounds.
    fn time_and_bounds(&self, z: &[f64], rows: &mut Rows) {
        let tf = self.final_time(z);
        let (tf_lo, tf_hi) = self.bounds.final_time;
        for (sign, value) in [(1.0, tf - tf_hi), (-1.0, tf_lo - tf)] {
            for m in 0..self.segments() {
                rows.emit(self.t_index(m), sign);
            }
            rows.inequality(value);
        }
        if let Some(tmin) = self.minimum_duration() {
            for k in 0..self.segments() {
                rows.emit(self.t_index(k), -1.0);
                rows.inequality(tmin - z[self.t_index(k)]);
            }
        }
        for &(i, b, upper) in &self.bounded {
            let (sign, value) = if upper {
                (1.0, z[i] - b)
            } else {
                (-1.0, b - z[i])
            };
            rows.emit(i, sign);
            rows.inequality(value);
        }
    }

    /// Clamps `z` into the variable bounds.
    pub fn project(&self, z: &mut [f64]) {
        for (i, v) in z.iter_mut().enumerate() {
            *v = v.clamp(self.lower[i], self.upper[i]);
        }
    }

    /// The gradient with respect to `(x, u)` at one node of `-(T/2) nu . f(x, u) + mu . g(x, u)`
    /// (the node's part of the Lagrangian), for the Hessian by differences.
    pub(crate) fn node_lagrangian_gradient(
        &self,
        x: &[f64],
        u: &[f64],
        half_duration: f64,
        defect_multipliers: &[f64],
        path_multipliers: &[f64],
        out: &mut [f64],
    ) {
        let (nx, nu, np) = (self.nx, self.nu, self.np);
        let mut fx = vec![0.0; nx * nx];
        let mut fu = vec![0.0; nx * nu];
        self.problem.dynamics_jacobian(x, u, &mut fx, &mut fu);
        out.fill(0.0);
        for j in 0..nx {
            let w = -half_duration * defect_multipliers[j];
            for m in 0..nx {
                out[m] += w * fx[j * nx + m];
            }
            for m in 0..nu {
                out[nx + m] += w * fu[j * nu + m];
            }
        }
        if np > 0 {
            let mut gx = vec![0.0; np * nx];
            let mut gu = vec![0.0; np * nu];
            self.problem.path_jacobian(x, u, &mut gx, &mut gu);
            for p in 0..np {
                for m in 0..nx {
                    out[m] += path_multipliers[p] * gx[p * nx + m];
                }
                for m in 0..nu {
                    out[nx + m] += path_multipliers[p] * gu[p * nu + m];
                }
            }
        }
    }
}

/// The rows being assembled: values into `eval`, every Jacobian entry's position to `pattern`.
struct Rows<'e, 'p> {
    eval: &'e mut Evaluation,
    pattern: &'p mut dyn FnMut(Entry),
    /// The row being filled.
    row: usize,
}

impl Rows<'_, '_> {
    /// A Jacobian entry of the current row.
    fn emit(&mut self, col: usize, value: f64) {
        (self.pattern)(Entry { row: self.row, col });
        self.eval.jacobian.push(value);
    }

    /// Closes the current row as an equality of value `value`.
    fn equality(&mut self, value: f64) {
        self.eval.equality.push(value);
        self.row += 1;
    }

    /// Closes the current row as an inequality `value <= 0`.
    fn inequality(&mut self, value: f64) {
        self.eval.inequality.push(value);
        self.row += 1;
    }
}
