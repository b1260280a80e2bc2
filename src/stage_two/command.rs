//! The command table: the executed torque as a list any controller or simulator can fly
//! without this program. Breakpoints `t` with a torque at each; between consecutive
//! breakpoints the torque is linear; a time written twice marks a jump (the first row the
//! value before it, the second the value after). A bang-bang plan's table is its switch list,
//! two rows at every switch; an interpolated arc is sampled finely enough that the table,
//! integrated, reaches the target as the plan does ([`tabulate`]).

use serde::{Deserialize, Serialize};

use crate::domain::attitude::Vector3;
use crate::domain::error::Result;
use crate::domain::units::{NormalisedSlew, Scaling};
use crate::domain::verify::{verify, Verification};

/// The table must fly: integrated, it reaches the target within this (degrees)...
pub const COMMAND_TARGET_DEG: f64 = 0.01;
/// ...and this in rate (normalised units, rad per `sqrt(I/M)`).
pub const COMMAND_RATE_TOLERANCE: f64 = 1e-4;

/// The loosest linear-interpolation error tried, as a fraction of each axis's limit; each
/// retry is ten times tighter, down to [`FINEST_SAMPLING`].
const COARSEST_SAMPLING: f64 = 1e-3;
/// The tightest.
const FINEST_SAMPLING: f64 = 1e-8;

/// Breakpoints and torques, in the scenario's units (normalised inside the solver).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandTable {
    /// Breakpoint times, from 0 to tf, non-decreasing; a time written twice is a jump.
    pub t: Vec<f64>,
    /// The torque at each breakpoint.
    pub torque: Vec<Vector3>,
}

impl CommandTable {
    /// The torque at `t`: linear between the breakpoints around it, after a jump at a repeated
    /// time (right-continuous), the last row's past the end.
    pub fn at(&self, t: f64) -> Vector3 {
        let n = self.t.len();
        if n == 0 {
            return [0.0; 3];
        }
        // The last row at or before t: its interval runs to the next row.
        let k = self.t.partition_point(|&s| s <= t);
        if k == 0 {
            return self.torque[0];
        }
        if k >= n {
            return self.torque[n - 1];
        }
        let (a, b) = (self.t[k - 1], self.t[k]);
        let w = if b > a { (t - a) / (b - a) } else { 0.0 };
        let (ua, ub) = (self.torque[k - 1], self.torque[k]);
        [0, 1, 2].map(|j| ua[j] + w * (ub[j] - ua[j]))
    }

    /// The distinct breakpoint times, where an integrator must not step across.
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut out = self.t.clone();
        out.dedup();
        out
    }

    /// Times and torques converted with `time` and `torque`.
    fn mapped(&self, time: impl Fn(f64) -> f64, torque: impl Fn(&Vector3) -> Vector3) -> Self {
        Self {
            t: self.t.iter().map(|&t| time(t)).collect(),
            torque: self.torque.iter().map(torque).collect(),
        }
    }

    /// From normalised units to the scenario's.
    pub fn to_scenario(&self, scaling: &Scaling) -> Self {
        self.mapped(|t| scaling.to_time(t), |u| scaling.to_torque(u))
    }

    /// From the scenario's units to normalised ones.
    pub fn to_normalised(&self, scaling: &Scaling) -> Self {
        self.mapped(|t| scaling.from_time(t), |u| scaling.from_torque(u))
    }

    /// The integral of the torque from `a` to `b` (the table is linear between its rows, so
    /// the trapezoid rule on the rows in between is exact).
    pub fn integral(&self, a: f64, b: f64) -> Vector3 {
        let mut times: Vec<f64> = std::iter::once(a)
            .chain(self.t.iter().copied().filter(|&t| t > a && t < b))
            .chain(std::iter::once(b))
            .collect();
        times.dedup();
        let mut sum = [0.0; 3];
        for w in times.windows(2) {
            // One-sided values inside the piece: a jump at either end does not belong to it.
            let h = w[1] - w[0];
            let (ua, ub) = (self.at(w[0] + 1e-12 * h), self.at(w[1] - 1e-12 * h));
            for j in 0..3 {
                sum[j] += 0.5 * h * (ua[j] + ub[j]);
            }
        }
        sum
    }

    /// This table held constant over steps of `step` from 0 to its end (the last step cut
    /// at the end), each step's value the table's mean over it: a controller's zero-order
    /// hold that changes each step's momentum exactly as the table does, so what resampling
    /// costs at the target is second order in the step. Every value is within the limits,
    /// as a mean of values within them.
    pub fn zero_order_hold(&self, step: f64) -> Self {
        let end = self.t.last().copied().unwrap_or(0.0);
        let mut held = Self::default();
        let mut k = 0u64;
        loop {
            let a = k as f64 * step;
            if a >= end {
                break;
            }
            let b = ((k + 1) as f64 * step).min(end);
            let mean = self.integral(a, b).map(|v| v / (b - a));
            held.t.extend([a, b]);
            held.torque.extend([mean, mean]);
            k += 1;
        }
        held
    }

    /// Integrates exactly this table (normalised) over `[0, tf]`, stopping at every
    /// breakpoint, and compares the end with the target.
    pub fn verify(&self, slew: &NormalisedSlew, tf: f64, tolerance: f64) -> Result<Verification> {
        verify(slew, tf, &|t| self.at(t), &self.breakpoints(), tolerance)
    }
}

/// Whether a table's integration meets [`COMMAND_TARGET_DEG`] and [`COMMAND_RATE_TOLERANCE`].
pub fn flies(v: &Verification, scaling: &Scaling) -> bool {
    v.final_attitude_error_deg <= COMMAND_TARGET_DEG
        && v.final_rate_error * scaling.time <= COMMAND_RATE_TOLERANCE
}

/// `torque` (normalised, right-continuous, continuous between `breaks`) over `[0, tf]` as a
/// table whose linear interpolation is within `tolerance` times each axis's `limit` of it at
/// the middle of every piece: each arc between breakpoints starts as `FIRST_PIECES` equal
/// pieces (one, if the torque is the same at all their ends: a bang arc), and a piece is
/// halved where its middle misses, at most `MAX_DEPTH` times, so the rows gather where the
/// torque bends (a clipped corner, a fast ramp).
pub fn sample(
    torque: &dyn Fn(f64) -> Vector3,
    breaks: &[f64],
    tf: f64,
    limit: &Vector3,
    tolerance: f64,
) -> CommandTable {
    let mut edges: Vec<f64> = std::iter::once(0.0)
        .chain(breaks.iter().copied().filter(|&t| t > 0.0 && t < tf))
        .chain(std::iter::once(tf))
        .collect();
    edges.sort_by(f64::total_cmp);
    edges.dedup();
    let mut table = CommandTable::default();
    for w in edges.windows(2) {
        let (a, b) = (w[0], w[1]);
        // The value just before b, on this arc (the torque is right-continuous).
        let before_b = b - (b - a) * 1e-12;
        let at = |s: f64| if s >= b { torque(before_b) } else { torque(s) };
        let first: Vec<(f64, Vector3)> = (0..=FIRST_PIECES)
            .map(|i| {
                let s = if i == FIRST_PIECES {
                    b
                } else {
                    a + (b - a) * i as f64 / FIRST_PIECES as f64
                };
                (s, at(s))
            })
            .collect();
        // A row at the arc's start: a jump where the previous arc ended elsewhere.
        push(&mut table, first[0]);
        if first.iter().all(|p| p.1 == first[0].1) {
            push(&mut table, (b, first[0].1));
            continue;
        }
        let misses = |p: (f64, Vector3), q: (f64, Vector3)| {
            let mid = at(0.5 * (p.0 + q.0));
            (0..3).any(|j| (mid[j] - 0.5 * (p.1[j] + q.1[j])).abs() > tolerance * limit[j])
        };
        for piece in first.windows(2) {
            split(&mut table, piece[0], piece[1], &at, &misses, MAX_DEPTH);
        }
    }
    simplify(&table, limit, tolerance)
}

/// `table` with the rows dropped that the line between the rows kept around them gives to
/// within `tolerance` times the limit, every dropped row checked (greedy: from each kept row,
/// the farthest next row whose line passes every row between). Jumps (repeated times) stay.
fn simplify(table: &CommandTable, limit: &Vector3, tolerance: f64) -> CommandTable {
    let n = table.t.len();
    let mut kept = CommandTable::default();
    if n == 0 {
        return kept;
    }
    let row = |i: usize| (table.t[i], table.torque[i]);
    let passes = |a: usize, e: usize| {
        let ((ta, ua), (te, ue)) = (row(a), row(e));
        if te <= ta {
            return e == a + 1;
        }
        (a + 1..e).all(|i| {
            let (t, u) = row(i);
            // A jump inside the span cannot be drawn by one line.
            if table.t[i] == table.t[i - 1] || table.t[i] == table.t[i + 1] {
                return false;
            }
            let w = (t - ta) / (te - ta);
            (0..3).all(|j| (ua[j] + w * (ue[j] - ua[j]) - u[j]).abs() <= tolerance * limit[j])
        })
    };
    let mut a = 0;
    push(&mut kept, row(0));
    while a + 1 < n {
        let mut e = a + 1;
        while e + 1 < n && passes(a, e + 1) {
            e += 1;
        }
        push(&mut kept, row(e));
        a = e;
    }
    kept
}

/// Pieces an arc starts as: enough that a midpoint test on each sees an arc's bends (an
/// interpolant of up to 13 nodes clipped at the limit can dip and return between four
/// samples, which a midpoint test then misses); rows the line through their neighbours
/// already gives are dropped afterwards ([`simplify`]).
const FIRST_PIECES: usize = 64;
/// Times a piece may be halved: a piece of an arc `2^-16 / 4` long.
const MAX_DEPTH: usize = 16;

/// Appends the piece `(p, q]`: `q` if the line from `p` meets the torque at the middle, else
/// both halves.
fn split(
    table: &mut CommandTable,
    p: (f64, Vector3),
    q: (f64, Vector3),
    at: &dyn Fn(f64) -> Vector3,
    misses: &dyn Fn((f64, Vector3), (f64, Vector3)) -> bool,
    depth: usize,
) {
    if depth > 0 && misses(p, q) {
        let m = 0.5 * (p.0 + q.0);
        let mid = (m, at(m));
        split(table, p, mid, at, misses, depth - 1);
        split(table, mid, q, at, misses, depth - 1);
    } else {
        push(table, q);
    }
}

/// Appends a row; one equal to the last at the same time adds nothing (at the same time with
/// another value it is a jump).
fn push(table: &mut CommandTable, (t, u): (f64, Vector3)) {
    if table.t.last() == Some(&t) && table.torque.last() == Some(&u) {
        return;
    }
    table.t.push(t);
    table.torque.push(u);
}

/// The coarsest table of `torque` that flies ([`flies`]), or, where `torque` itself (whose
/// integration is `exact`) misses that target, that comes within a tenth of the target's
/// tolerance of it; ten times tighter sampling each time, down to `FINEST_SAMPLING`. The
/// plan's flags say whether the table flies. Normalised units.
pub fn tabulate(
    slew: &NormalisedSlew,
    torque: &dyn Fn(f64) -> Vector3,
    breaks: &[f64],
    tf: f64,
    exact: &Verification,
    tolerance: f64,
) -> Result<(CommandTable, Verification)> {
    let rate_scale = slew.scaling.time;
    let as_good = |v: &Verification| {
        v.final_attitude_error_deg <= exact.final_attitude_error_deg + 0.1 * COMMAND_TARGET_DEG
            && v.final_rate_error * rate_scale
                <= exact.final_rate_error * rate_scale + 0.1 * COMMAND_RATE_TOLERANCE
    };
    let mut sampling = COARSEST_SAMPLING;
    loop {
        let table = sample(torque, breaks, tf, &slew.torque_limit, sampling);
        let v = table.verify(slew, tf, tolerance)?;
        if flies(&v, &slew.scaling) || as_good(&v) || sampling <= FINEST_SAMPLING {
            return Ok((table, v));
        }
        sampling *= 0.1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bang_bang_history_is_its_switch_list_with_two_rows_per_switch() {
        let torque = |t: f64| {
            if t < 1.0 {
                [1.0, -1.0, 0.5]
            } else {
                [-1.0, -1.0, 0.5]
            }
        };
        let table = sample(&torque, &[1.0], 2.0, &[1.0; 3], 1e-9);
        assert_eq!(table.t, vec![0.0, 1.0, 1.0, 2.0]);
        assert_eq!(table.torque[1], [1.0, -1.0, 0.5]);
        assert_eq!(table.torque[2], [-1.0, -1.0, 0.5]);
        assert_eq!(table.at(0.5), [1.0, -1.0, 0.5]);
        assert_eq!(table.at(1.0), [-1.0, -1.0, 0.5]);
        assert_eq!(table.at(1.5), [-1.0, -1.0, 0.5]);
        assert_eq!(table.breakpoints(), vec![0.0, 1.0, 2.0]);
    }

    #[test]
    fn a_smooth_arc_is_sampled_to_the_tolerance_and_a_line_is_two_rows() {
        let line = |t: f64| [t, -t, 0.0];
        let table = sample(&line, &[], 1.0, &[1.0; 3], 1e-12);
        assert_eq!(table.t, vec![0.0, 1.0]);
        let curve = |t: f64| [(3.0 * t).sin(), 0.0, 0.0];
        for tolerance in [1e-3, 1e-6] {
            let table = sample(&curve, &[], 2.0, &[1.0; 3], tolerance);
            let worst = (0..=2000)
                .map(|i| {
                    let t = 2.0 * i as f64 / 2000.0;
                    (table.at(t)[0] - curve(t)[0]).abs()
                })
                .fold(0.0, f64::max);
            // The midpoint test bounds the error between samples for a smooth arc (the
            // interpolation error is largest near the middle of a piece).
            assert!(worst <= 2.0 * tolerance, "{tolerance}: {worst}");
        }
    }

    #[test]
    fn a_hand_made_bang_bang_table_integrates_to_the_analytic_answer() {
        // Unit inertia and torque, 180 deg about z from rest to rest: full torque about z for
        // sqrt(pi), then full reverse for sqrt(pi), turns by pi (theta = t^2 / 2 each half).
        let text = r#"{"name": "bw", "inertia": [1, 1, 1], "torque_limit": 1,
            "initial": {"quaternion": [0, 0, 0, 1]}, "target": {"axis": [0, 0, 1], "angle_deg": 180},
            "final_time": {"min": 1, "max": 5}}"#;
        let scenario = crate::domain::scenario::Scenario::parse("bw.json", text).unwrap();
        let slew = NormalisedSlew::new(&scenario);
        let half = std::f64::consts::PI.sqrt();
        let table = CommandTable {
            t: vec![0.0, half, half, 2.0 * half],
            torque: vec![
                [0.0, 0.0, 1.0],
                [0.0, 0.0, 1.0],
                [0.0, 0.0, -1.0],
                [0.0, 0.0, -1.0],
            ],
        };
        let v = table.verify(&slew, 2.0 * half, 1e-12).unwrap();
        assert!(
            v.final_attitude_error_deg < 1e-8,
            "{}",
            v.final_attitude_error_deg
        );
        assert!(v.final_rate_error < 1e-10, "{}", v.final_rate_error);
        assert!(flies(&v, &slew.scaling));
        // Switched 1 % late, it overshoots: the table is what is integrated, not a plan.
        let late = CommandTable {
            t: vec![0.0, 1.01 * half, 1.01 * half, 2.0 * half],
            ..table
        };
        let v = late.verify(&slew, 2.0 * half, 1e-12).unwrap();
        assert!(!flies(&v, &slew.scaling), "{}", v.final_attitude_error_deg);
    }

    #[test]
    fn a_zero_order_hold_keeps_each_steps_impulse_and_the_limits() {
        let table = CommandTable {
            t: vec![0.0, 1.0, 1.0, 2.5],
            torque: vec![
                [1.0, -1.0, 0.0],
                [-1.0, 1.0, 0.5],
                [1.0, 1.0, -1.0],
                [1.0, 0.0, 1.0],
            ],
        };
        let held = table.zero_order_hold(0.4);
        // Seven steps: six of 0.4 and the last cut at 2.5.
        assert_eq!(held.t.len(), 14);
        assert_eq!(*held.t.last().unwrap(), 2.5);
        for w in held.t.chunks(2) {
            let (a, b) = (w[0], w[1]);
            let (exact, hold) = (table.integral(a, b), held.integral(a, b));
            for j in 0..3 {
                assert!((exact[j] - hold[j]).abs() < 1e-12, "[{a}, {b}] axis {j}");
            }
        }
        assert!(held.torque.iter().flatten().all(|v| v.abs() <= 1.0));
        // The whole impulse: 0 on axis 0 over [0, 1], 1.5 after.
        let total = held.integral(0.0, 2.5);
        assert!((total[0] - 1.5).abs() < 1e-12, "{total:?}");
    }
}
