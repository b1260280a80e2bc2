//! The LGL transcription: variables, constraints and their Jacobian for a mesh of segments.
//!
//! Variables `z = [X, U, T]`: states at the state nodes (segments share their joint node, so
//! states are continuous), controls at every node of every segment (a control may jump at a
//! joint, which is where a bang-bang switch belongs), and each segment's duration `T_k`
//! (`tf = sum T_k`). Defects at node i of segment k: `sum_l D_il X_l - (T_k / 2) f(X_i, U_i)`;
//! with recombined defects (`SqpSettings::recombined_defects`), at one node of each segment,
//! the pivot, the row is replaced by the recombined defect `-sum_i v_i f(X_i, U_i)`, with `v`
//! the left null vector of `D`.
//!
//! Why the recombined defect: `v' D = 0`, so `v'` times the segment's defects of one state
//! component is `-(T_k / 2) v' f`, of order `T_k` where every row is of order 1 to `N^2`: the
//! defects of a short segment are nearly dependent. On a switch mesh some arcs are short and
//! the equality rows' smallest singular value falls to 4e-7 of their largest (corpus slew 95's
//! first switch mesh, 11 segments; 4e-4 on its uniform first mesh). Clarabel's static
//! regularisation (1e-8) then bounds how well a QP meets the rows: its primal residual stalls
//! near 5e-9 while the rest converges, and it creeps for 40 to 200 interior-point iterations
//! to end `AlmostSolved` at a step that violates the linearised rows by 2e-8 to 2e-7 in exactly
//! those directions. Dividing the combination by `T_k / 2` gives a row of order 1 whatever
//! the segment's length, and the set of rows is equivalent (the pivot's `v_p` is the largest
//! entry of `v`, so the change of rows is invertible; `T_k > 0`). The multipliers of these
//! rows are mapped to those of the plain defects, which the costates and the Hessian read
//! ([`Transcription::defect_multipliers`]).
//!
//! The Jacobian's pattern is built once by the same routine that later fills its values, so
//! the two can never disagree; values are written in place into a fixed triplet list.

use std::borrow::Cow;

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
    /// With recombined defects, each segment's pivot node (the largest entry of `v`) and `v`,
    /// its rule's unit left null vector (`LglRule::left_null_vector`); none with plain defects
    /// (module docs).
    recombined: Option<Vec<(usize, Vec<f64>)>>,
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
    /// Rows of path constraints (the first inequality rows): those at the nodes, then those
    /// between them.
    pub(crate) path_rows: usize,
    /// Rows of path constraints at the nodes: `np` a control node, in node order.
    pub(crate) node_path_rows: usize,
    /// The problem's path rows that also hold between the nodes
    /// (`OptimalControlProblem::path_rows_between_nodes`), and per segment the Lagrange basis
    /// over its nodes at each point between them: empty without.
    pub(crate) between_rows: Vec<usize>,
    /// The state components those rows read (`between_nodes_state_components`).
    between_components: Vec<usize>,
    pub(crate) between: Vec<Vec<Vec<f64>>>,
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
    /// Transcribes `problem` on `mesh` (which must be valid), with one recombined defect per
    /// segment and state component where `recombined` (module docs), else every defect plain,
    /// and the problem's path rows between nodes at `points_between` points a gap.
    pub fn new(problem: &'a P, mesh: &Mesh, recombined: bool, points_between: usize) -> Self {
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
        let recombined = recombined.then(|| {
            rules
                .iter()
                .map(|rule| {
                    let v = rule.left_null_vector();
                    let pivot = (0..v.len())
                        .max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()))
                        .unwrap_or(0);
                    (pivot, v)
                })
                .collect()
        });
        let between_rows = if points_between > 0 {
            problem.path_rows_between_nodes()
        } else {
            Vec::new()
        };
        let between = if between_rows.is_empty() {
            Vec::new()
        } else {
            rules
                .iter()
                .map(|rule| points_between_nodes(rule, points_between))
                .collect()
        };
        let bounds = problem.bounds();
        let mut t = Self {
            problem,
            nx,
            nu,
            np,
            convex_path_rows: (0..np).map(|p| problem.path_row_is_convex(p)).collect(),
            rules,
            recombined,
            state_offset,
            control_offset,
            state_nodes: s + 1,
            control_nodes: c,
            mesh: mesh.clone(),
            bounds,
            equality_rows: 0,
            path_rows: 0,
            node_path_rows: 0,
            between_rows,
            between_components: problem.between_nodes_state_components(),
            between,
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
        t.node_path_rows = np * t.control_nodes;
        t.path_rows =
            t.node_path_rows + t.between_rows.len() * t.between.iter().map(Vec::len).sum::<usize>();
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
        debug_assert!(path_rows >= self.np * self.control_nodes);
        debug_assert!(equality_rows == rows.eval.equality.len());
    }

    /// Defects at every node of every segment: `sum_l D_il X_l - (T_k / 2) f(X_i, U_i)`, and
    /// at each segment's pivot node the recombined defect `-sum_l v_l f(X_l, U_l)` (module docs).
    fn defects(&self, z: &[f64], rows: &mut Rows) {
        let (nx, nu) = (self.nx, self.nu);
        let (mut f, mut fx, mut fu) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..self.segments() {
            let rule = &self.rules[k];
            let n = rule.len();
            let half = 0.5 * z[self.t_index(k)];
            // The dynamics and their Jacobians at every node of the segment, which the pivot's
            // row needs all of.
            f.resize(n * nx, 0.0);
            fx.resize(n * nx * nx, 0.0);
            fu.resize(n * nx * nu, 0.0);
            for i in 0..n {
                let s = self.state_node(k, i);
                let c = self.control_node(k, i);
                let x = &z[self.x_index(s, 0)..self.x_index(s, 0) + nx];
                let u = &z[self.u_index(c, 0)..self.u_index(c, 0) + nu];
                self.problem.dynamics(x, u, &mut f[i * nx..(i + 1) * nx]);
                self.problem.dynamics_jacobian(
                    x,
                    u,
                    &mut fx[i * nx * nx..(i + 1) * nx * nx],
                    &mut fu[i * nx * nu..(i + 1) * nx * nu],
                );
            }
            let recombined = self.recombined.as_ref().map(|r| (r[k].0, &r[k].1[..]));
            for i in 0..n {
                let s = self.state_node(k, i);
                let c = self.control_node(k, i);
                let (fi, fxi, fui) = (
                    &f[i * nx..(i + 1) * nx],
                    &fx[i * nx * nx..(i + 1) * nx * nx],
                    &fu[i * nx * nu..(i + 1) * nx * nu],
                );
                for j in 0..nx {
                    if let Some((_, v)) = recombined.filter(|&(pivot, _)| pivot == i) {
                        let mut value = 0.0;
                        for l in 0..n {
                            value -= v[l] * f[l * nx + j];
                            let (sl, cl) = (self.state_node(k, l), self.control_node(k, l));
                            for m in 0..nx {
                                rows.emit(self.x_index(sl, m), -v[l] * fx[(l * nx + j) * nx + m]);
                            }
                            for m in 0..nu {
                                rows.emit(self.u_index(cl, m), -v[l] * fu[(l * nx + j) * nu + m]);
                            }
                        }
                        rows.equality(value);
                        continue;
                    }
                    let mut value = -half * fi[j];
                    for l in 0..n {
                        let d = rule.d(i, l);
                        value += d * z[self.x_index(self.state_node(k, l), j)];
                        let extra = if l == i { -half * fxi[j * nx + j] } else { 0.0 };
                        rows.emit(self.x_index(self.state_node(k, l), j), d + extra);
                    }
                    for m in 0..nx {
                        if m != j {
                            rows.emit(self.x_index(s, m), -half * fxi[j * nx + m]);
                        }
                    }
                    for m in 0..nu {
                        rows.emit(self.u_index(c, m), -half * fui[j * nu + m]);
                    }
                    rows.emit(self.t_index(k), -0.5 * fi[j]);
                    rows.equality(value);
                }
            }
        }
    }

    /// The multipliers `y` of the rows as transcribed, with those of the defects mapped to the
    /// plain defects' (every node's `sum_l D_il X_l - (T_k / 2) f`), which the covector mapping
    /// and the Hessian's per-node blocks read. The recombined row is `(2 / T_k) v'` times the
    /// plain defects, so its multiplier `y_p` adds `(2 / T_k) v_i y_p` to node `i`'s (the
    /// pivot's own plain defect is not a row, so it gets that alone). The Lagrangian is the
    /// same either way.
    pub(crate) fn defect_multipliers<'y>(&self, z: &[f64], y: &'y [f64]) -> Cow<'y, [f64]> {
        let Some(recombined) = &self.recombined else {
            return Cow::Borrowed(y);
        };
        let nx = self.nx;
        let mut out = y.to_vec();
        for k in 0..self.segments() {
            let factor = 2.0 / z[self.t_index(k)];
            let (pivot, v) = &recombined[k];
            let row = |i: usize, j: usize| self.control_node(k, i) * nx + j;
            for j in 0..nx {
                let at_pivot = y[row(*pivot, j)];
                out[row(*pivot, j)] = 0.0;
                for (i, vi) in v.iter().enumerate() {
                    out[row(i, j)] += factor * vi * at_pivot;
                }
            }
        }
        Cow::Owned(out)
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
        let (mut x, mut u) = (vec![0.0; nx], vec![0.0; nu]);
        for (k, points) in self.between.iter().enumerate() {
            for basis in points {
                self.interpolate_point(z, k, basis, &mut x, &mut u);
                self.problem.path(&x, &u, &mut g);
                self.problem.path_jacobian(&x, &u, &mut gx, &mut gu);
                for &p in &self.between_rows {
                    for (l, b) in basis.iter().enumerate() {
                        let s = self.state_node(k, l);
                        for &m in &self.between_components {
                            rows.emit(self.x_index(s, m), b * gx[p * nx + m]);
                        }
                    }
                    rows.inequality(g[p]);
                }
            }
        }
    }

    /// The state and control segment `k`'s polynomials give at a point between its nodes
    /// (`basis`, the Lagrange basis there), into `x` and `u`.
    fn interpolate_point(&self, z: &[f64], k: usize, basis: &[f64], x: &mut [f64], u: &mut [f64]) {
        x.fill(0.0);
        u.fill(0.0);
        for (l, b) in basis.iter().enumerate() {
            let s = self.x_index(self.state_node(k, l), 0);
            let c = self.u_index(self.control_node(k, l), 0);
            for (m, v) in x.iter_mut().enumerate() {
                *v += b * z[s + m];
            }
            for (m, v) in u.iter_mut().enumerate() {
                *v += b * z[c + m];
            }
        }
    }

    /// The multipliers of the path rows between nodes, as the force each puts on the adjoint
    /// equation of each node: per control node, `sum_q l_i(tau_q) gx(x_q)' mu_q` over the
    /// points `q` of its segment (the KKT condition of node `i`'s state reads it where a node
    /// row's `gx' mu` stands), `nx` entries each. Zero without such rows.
    pub(crate) fn between_node_forces(&self, z: &[f64], multipliers: &[f64]) -> Vec<f64> {
        let (nx, nu, np) = (self.nx, self.nu, self.np);
        let mut out = vec![0.0; self.control_nodes * nx];
        let (mut x, mut u) = (vec![0.0; nx], vec![0.0; nu]);
        let (mut gx, mut gu) = (vec![0.0; np * nx], vec![0.0; np * nu]);
        let mut row = self.equality_rows + self.node_path_rows;
        for (k, points) in self.between.iter().enumerate() {
            for basis in points {
                let mu = &multipliers[row..row + self.between_rows.len()];
                row += self.between_rows.len();
                if mu.iter().all(|m| *m == 0.0) {
                    continue;
                }
                self.interpolate_point(z, k, basis, &mut x, &mut u);
                self.problem.path_jacobian(&x, &u, &mut gx, &mut gu);
                for (l, b) in basis.iter().enumerate() {
                    let c = self.control_node(k, l);
                    for (r, &p) in self.between_rows.iter().enumerate() {
                        for &m in &self.between_components {
                            out[c * nx + m] += b * gx[p * nx + m] * mu[r];
                        }
                    }
                }
            }
        }
        out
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

/// Per gap between consecutive nodes of `rule`, `count` evenly spaced points strictly inside
/// it, each as the Lagrange basis at the point.
fn points_between_nodes(rule: &LglRule, count: usize) -> Vec<Vec<f64>> {
    let mut out = Vec::with_capacity((rule.len() - 1) * count);
    for pair in rule.nodes.windows(2) {
        for j in 1..=count {
            let share = j as f64 / (count + 1) as f64;
            out.push(rule.basis(pair[0] + share * (pair[1] - pair[0])));
        }
    }
    out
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

#[cfg(test)]
mod tests {
    use nalgebra::DMatrix;

    use super::*;
    use crate::problem::ProblemBounds;
    use crate::test_problems::DoubleIntegrator;

    /// A pendulum with a torque, `theta'' = -sin(theta) + u theta'`: nonlinear in the state
    /// and in the control, so every Jacobian entry of the defects moves with the point. Two
    /// path rows: `sin(theta) theta' - 0.5 <= 0`, nonlinear in the state and held between the
    /// nodes too, and `u theta' - 2 <= 0` at the nodes alone.
    struct Pendulum;

    impl OptimalControlProblem for Pendulum {
        fn state_dim(&self) -> usize {
            2
        }
        fn control_dim(&self) -> usize {
            1
        }
        fn dynamics(&self, x: &[f64], u: &[f64], f: &mut [f64]) {
            f[0] = x[1];
            f[1] = -x[0].sin() + u[0] * x[1];
        }
        fn dynamics_jacobian(&self, x: &[f64], u: &[f64], fx: &mut [f64], fu: &mut [f64]) {
            fx.copy_from_slice(&[0.0, 1.0, -x[0].cos(), u[0]]);
            fu.copy_from_slice(&[0.0, x[1]]);
        }
        fn path_count(&self) -> usize {
            2
        }
        fn path(&self, x: &[f64], u: &[f64], g: &mut [f64]) {
            g[0] = x[0].sin() * x[1] - 0.5;
            g[1] = u[0] * x[1] - 2.0;
        }
        fn path_jacobian(&self, x: &[f64], u: &[f64], gx: &mut [f64], gu: &mut [f64]) {
            gx.copy_from_slice(&[x[0].cos() * x[1], x[0].sin(), 0.0, u[0]]);
            gu.copy_from_slice(&[0.0, x[1]]);
        }
        fn path_rows_between_nodes(&self) -> Vec<usize> {
            vec![0]
        }
        /// The double integrator's box and ends: rest to rest over 1.
        fn bounds(&self) -> ProblemBounds {
            DoubleIntegrator::rest_to_rest(1.0).bounds()
        }
    }

    /// Three segments over 2.5 time units, the first `share` of it, at a point where nothing
    /// is zero, transcribed with recombined defects and the first path row at two points
    /// between nodes, and evaluated there.
    fn short_first_segment(share: f64) -> (Transcription<'static, Pendulum>, Vec<f64>, Evaluation) {
        let fractions = [share, 0.5 * (1.0 - share), 0.5 * (1.0 - share)];
        let mesh = Mesh {
            degrees: vec![5, 4, 6],
            lengths: SegmentLengths::Free {
                min_fraction: 1e-7,
                initial: fractions.to_vec(),
            },
        };
        let t = Transcription::new(&Pendulum, &mesh, true, 2);
        let mut z: Vec<f64> = (0..t.variables())
            .map(|i| 0.3 + 0.5 * ((i as f64) * 0.37).sin())
            .collect();
        for (k, fraction) in fractions.iter().enumerate() {
            z[t.t_index(k)] = 2.5 * fraction;
        }
        let mut eval = Evaluation::default();
        t.assemble(&z, &mut eval, &mut |_| {});
        (t, z, eval)
    }

    fn dense(t: &Transcription<Pendulum>, jacobian: &[f64], rows: usize) -> DMatrix<f64> {
        let mut a = DMatrix::zeros(rows, t.variables());
        for (e, &v) in t.entries.iter().zip(jacobian) {
            if e.row < rows {
                a[(e.row, e.col)] += v;
            }
        }
        a
    }

    /// Every Jacobian entry, the recombined defects' included, against central differences
    /// of the constraint values. Tolerance: the differences' error, `h^2` times third
    /// derivatives of order 1 plus rounding `1e-16 / h`, with `h = 1e-6`: below 1e-8.
    #[test]
    fn the_jacobian_matches_central_differences() {
        let (t, z, eval) = short_first_segment(0.002);
        let rows = t.equality_rows + t.inequality_rows;
        let analytic = dense(&t, &eval.jacobian, rows);
        let values = |z: &[f64]| {
            let mut e = Evaluation::default();
            t.assemble(z, &mut e, &mut |_| {});
            [e.equality, e.inequality].concat()
        };
        let h = 1e-6;
        let mut worst = 0.0f64;
        for col in 0..t.variables() {
            let (mut up, mut down) = (z.clone(), z.clone());
            up[col] += h;
            down[col] -= h;
            let (fu, fd) = (values(&up), values(&down));
            for row in 0..rows {
                let numeric = (fu[row] - fd[row]) / (2.0 * h);
                worst = worst.max((numeric - analytic[(row, col)]).abs());
            }
        }
        assert!(worst < 1e-8, "largest difference {worst:e}");
    }

    /// The rows between nodes: two a gap (the gaps of degrees 5, 4 and 6: 15), each the path
    /// row on the state the segment's polynomial gives there, after the node rows.
    #[test]
    fn the_rows_between_nodes_hold_the_path_row_on_the_interpolated_state() {
        let (t, z, eval) = short_first_segment(0.3);
        assert_eq!(t.node_path_rows, 2 * t.control_nodes);
        assert_eq!(t.path_rows, t.node_path_rows + 2 * 15);
        let k = 1;
        let rule = &t.rules[k];
        let column = |j: usize| -> Vec<f64> {
            (0..rule.len())
                .map(|l| z[t.x_index(t.state_node(k, l), j)])
                .collect()
        };
        // Segment 1's first gap, at its second point (a third of the way from its end).
        let tau = rule.nodes[0] + 2.0 / 3.0 * (rule.nodes[1] - rule.nodes[0]);
        let (theta, rate) = (
            rule.interpolate(&column(0), tau),
            rule.interpolate(&column(1), tau),
        );
        let row = t.node_path_rows + 2 * 5 + 1;
        // Round-off of an interpolation over 5 nodes of values of order 1.
        assert!((eval.inequality[row] - (theta.sin() * rate - 0.5)).abs() < 1e-13);
    }

    /// The smallest singular value of the first segment's defect rows, plain (every node's
    /// `D X - (T / 2) f`, the plain transcription at the same point) or as transcribed (the
    /// pivot's rows recombined).
    fn first_segment_smallest_singular_value(share: f64, recombined: bool) -> f64 {
        let (t, z, mut eval) = short_first_segment(share);
        let plain = Transcription::new(&Pendulum, &t.mesh, false, 0);
        if !recombined {
            plain.assemble(&z, &mut eval, &mut |_| {});
        }
        let rows = t.rules[0].len() * t.nx;
        let t = if recombined { &t } else { &plain };
        dense(t, &eval.jacobian, rows).singular_values().min()
    }

    /// A short segment's plain defects are nearly dependent, their smallest singular value
    /// proportional to its duration; recombined, it does not fall with the duration.
    /// Durations 5e-3 and 5e-5: the plain value falls by about 100, the recombined one by
    /// less than 2.
    #[test]
    fn the_recombined_defects_keep_a_short_segments_rows_independent() {
        let plain = [0.002, 0.00002].map(|s| first_segment_smallest_singular_value(s, false));
        let recombined = [0.002, 0.00002].map(|s| first_segment_smallest_singular_value(s, true));
        assert!(plain[0] / plain[1] > 50.0, "plain {plain:?}");
        assert!(
            recombined[0] / recombined[1] < 2.0,
            "recombined {recombined:?}"
        );
        assert!(
            recombined[1] > 100.0 * plain[1],
            "{plain:?} -> {recombined:?}"
        );
    }

    /// The map of multipliers keeps the Lagrangian: `y' c(z)` over the rows as transcribed
    /// equals the mapped multipliers times the plain defects, at any point and for any `y`.
    #[test]
    fn the_mapped_multipliers_give_the_same_lagrangian() {
        let (t, z, eval) = short_first_segment(0.002);
        let y: Vec<f64> = (0..t.equality_rows)
            .map(|i| ((i as f64) * 1.3).cos())
            .collect();
        let mapped = t.defect_multipliers(&z, &y);
        let transcribed: f64 = y.iter().zip(&eval.equality).map(|(a, b)| a * b).sum();
        // The plain defects at every node (the plain transcription at the same point, whose
        // other equality rows are the same rows).
        let plain = Transcription::new(&Pendulum, &t.mesh, false, 0);
        let mut plain_eval = Evaluation::default();
        plain.assemble(&z, &mut plain_eval, &mut |_| {});
        let plain_sum: f64 = mapped
            .iter()
            .zip(&plain_eval.equality)
            .map(|(a, b)| a * b)
            .sum();
        // Tolerance: rounding of sums of some 100 terms of order 1 to 10 (v' D is zero to
        // 1e-14 relative, and the short segment's factor 2 / T_1 is 400).
        assert!(
            (transcribed - plain_sum).abs() < 1e-9 * (1.0 + transcribed.abs()),
            "{transcribed} against {plain_sum}"
        );
    }
}
