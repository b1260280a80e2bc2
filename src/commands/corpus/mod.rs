//! `slew corpus`: rest-to-rest slews drawn the way missions present them, written as scenario
//! files, for `slew survey` to plan: a measure of the pipeline on slews nobody tuned it on.
//!
//! Each slew is drawn from its own stream (the seed and its index), so slew `i` of a seed is
//! the same whatever the count. What is drawn (docs/survey.md):
//! - a body: a box of sides `1 : b : c` with `b`, `c` log-uniform in `[0.1, 1]` (flat and thin
//!   bodies), its principal inertias `(b^2 + c^2, 1 + c^2, 1 + b^2)` (any rigid body's satisfy
//!   the triangle inequality; a box's do) in a random order, kept where the largest is at most
//!   [`MAX_INERTIA_RATIO`] times the smallest, scaled so the largest is log-uniform in
//!   `[10, 10,000]` kg m^2;
//! - per-axis torque limits: the body's time unit `sqrt(I_max / M_max)` log-uniform in
//!   [`TIME_UNIT_S`], the other axes' limits `M_max` times U[0.3, 1];
//! - a uniformly random start attitude, sensor axis and rotation axis, the angle U[10, 180]
//!   deg (the target is the start turned about the body axis by the angle);
//! - zero to five cones of half-angle U[5, 45] deg, each centred beside a point of the sensor's
//!   eigenaxis path (between 15 % and 85 % of the way), across it (offset within the half-angle,
//!   three times in five) or beside it (up to 10 deg beyond the edge), and never within
//!   [`END_CLEARANCE_DEG`] of the start or target sensor direction;
//! - final-time bounds from the slew's own scales: from half the proven lower bound on its
//!   minimum time (`domain::scenario::largest_rotation`) to four times its eigenaxis time;
//! - with `--mission`, mission constraints on top ([`mission`]).

mod mission;

use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use serde_json::{json, Value};

use slew::domain::attitude::{
    cross, dot, from_axis_angle, multiply, norm, rotate, unit, Quaternion, Vector3,
};
use slew::domain::error::{Result, SlewError};
use slew::domain::scenario::{largest_rotation, Scenario};

/// The most slews one call draws.
pub const MAX_COUNT: usize = 10_000;

/// The largest ratio of principal inertias drawn (a body ten times longer than it is wide
/// comes close to it).
pub const MAX_INERTIA_RATIO: f64 = 10.0;

/// The range of the body's time unit `sqrt(I_max / M_max)`, seconds: a 1,000 kg m^2 body with
/// 0.1 to 40 N m of torque.
pub const TIME_UNIT_S: (f64, f64) = (5.0, 100.0);

/// No cone comes closer than this to the start or target sensor direction (degrees beyond its
/// half-angle): a slew must be able to leave its start and reach its target.
pub const END_CLEARANCE_DEG: f64 = 3.0;

/// Draws `count` slews from `seed` (with mission constraints if `mission`) and writes them to
/// `out/slew_NNN.json`.
pub fn run(count: usize, seed: u64, out: &str, mission: bool) -> Result<()> {
    if !(1..=MAX_COUNT).contains(&count) {
        return Err(SlewError::input(
            "--count",
            "",
            format!("expected 1 to {MAX_COUNT}, got {count}"),
        ));
    }
    // Every file is drawn and checked before any is written.
    let slews: Vec<Value> = (0..count)
        .map(|i| {
            if mission {
                mission::draw_valid(seed, i)
            } else {
                draw_valid(seed, i)
            }
        })
        .collect::<Result<_>>()?;
    std::fs::create_dir_all(out).map_err(|e| SlewError::Io {
        file: out.into(),
        source: e,
    })?;
    for (i, slew) in slews.iter().enumerate() {
        crate::report::write::write_json_atomic(&format!("{out}/slew_{i:03}.json"), slew)?;
    }
    errln!("wrote {count} slews (seed {seed}) to {out}");
    Ok(())
}

/// Slew `index` of `seed`: drawn until it passes the scenario checks (a cone over an end, a
/// window the torques cannot meet), each attempt from its own stream.
fn draw_valid(seed: u64, index: usize) -> Result<Value> {
    draw_valid_with(seed, index).map(|(value, _)| value)
}

/// The same, and the stream it was drawn from, positioned after it.
fn draw_valid_with(seed: u64, index: usize) -> Result<(Value, Xoshiro256PlusPlus)> {
    for attempt in 0..100u64 {
        let stream = seed
            .wrapping_mul(0x9e37_79b9_7f4a_7c15)
            .wrapping_add((index as u64) << 8 | attempt);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(stream);
        let value = draw(&mut rng, seed, index);
        if Scenario::from_value("corpus", value.clone()).is_ok() {
            return Ok((value, rng));
        }
    }
    Err(SlewError::Bug(format!(
        "slew {index} of seed {seed}: no valid draw in 100 attempts"
    )))
}

fn log_uniform(rng: &mut Xoshiro256PlusPlus, lo: f64, hi: f64) -> f64 {
    (lo.ln() + rng.random::<f64>() * (hi.ln() - lo.ln())).exp()
}

fn uniform(rng: &mut Xoshiro256PlusPlus, lo: f64, hi: f64) -> f64 {
    lo + rng.random::<f64>() * (hi - lo)
}

/// A uniformly distributed unit vector (a point drawn in the unit ball, normalised).
fn direction(rng: &mut Xoshiro256PlusPlus) -> Vector3 {
    loop {
        let v = [0, 1, 2].map(|_| uniform(rng, -1.0, 1.0));
        let n = norm(&v);
        // Inside the unit ball, away from the centre: uniform on the sphere once normalised.
        if n > 1e-3 && n <= 1.0 {
            return unit(&v);
        }
    }
}

/// A uniformly distributed attitude (Shoemake 1992), scalar last.
fn attitude(rng: &mut Xoshiro256PlusPlus) -> Quaternion {
    let (u1, u2, u3) = (
        rng.random::<f64>(),
        rng.random::<f64>(),
        rng.random::<f64>(),
    );
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    [
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
        b * (tau * u3).cos(),
    ]
}

fn degrees_between(a: &Vector3, b: &Vector3) -> f64 {
    dot(a, b).clamp(-1.0, 1.0).acos().to_degrees()
}

fn draw(rng: &mut Xoshiro256PlusPlus, seed: u64, index: usize) -> Value {
    let inertia = body(rng);
    let t_unit = log_uniform(rng, TIME_UNIT_S.0, TIME_UNIT_S.1);
    let i_max = inertia.iter().cloned().fold(0.0, f64::max);
    let m_max = i_max / (t_unit * t_unit);
    let strongest = (rng.random::<f64>() * 3.0) as usize % 3;
    let torque: Vector3 = std::array::from_fn(|j| {
        if j == strongest {
            m_max
        } else {
            m_max * uniform(rng, 0.3, 1.0)
        }
    });
    let start = attitude(rng);
    let sensor = direction(rng);
    let axis = direction(rng);
    let angle_deg = uniform(rng, 10.0, 180.0);
    let angle = angle_deg.to_radians();
    let turned = |s: f64| multiply(&start, &from_axis_angle(&axis, s * angle));
    let target = turned(1.0);
    let (s0, sf) = (rotate(&start, &sensor), rotate(&target, &sensor));
    let count = (rng.random::<f64>() * 6.0) as usize % 6;
    let mut cones = Vec::new();
    for _ in 0..count {
        let half = uniform(rng, 5.0, 45.0);
        let at = uniform(rng, 0.15, 0.85);
        let p = rotate(&turned(at), &sensor);
        let ahead = rotate(&turned(at + 1e-3), &sensor);
        let tangent = [0, 1, 2].map(|j| ahead[j] - p[j]);
        // Across the path: perpendicular to it on the sphere (any perpendicular where the
        // sensor lies on the rotation axis and the path is a point).
        let across = if norm(&tangent) > 1e-9 {
            unit(&cross(&p, &tangent))
        } else {
            unit(&cross(&p, &direction(rng)))
        };
        let offset = if rng.random::<f64>() < 0.6 {
            uniform(rng, -half, half)
        } else {
            let beyond = half + uniform(rng, 0.0, 10.0);
            if rng.random::<f64>() < 0.5 {
                beyond
            } else {
                -beyond
            }
        };
        let d = offset.to_radians();
        let centre = unit(&[0, 1, 2].map(|j| d.cos() * p[j] + d.sin() * across[j]));
        let clear = |end: &Vector3| degrees_between(&centre, end) > half + END_CLEARANCE_DEG;
        if clear(&s0) && clear(&sf) {
            cones.push(json!({
                "name": format!("cone{}", cones.len() + 1),
                "direction": centre,
                "half_angle_deg": half,
            }));
        }
    }
    let (lo, hi) = time_bounds(&inertia, &torque, &axis, angle);
    json!({
        "name": format!("corpus_{seed}_{index:03}"),
        "description": format!(
            "Drawn by `slew corpus --seed {seed}`, slew {index}: a {angle_deg:.1} deg rest-to-rest \
             slew with {} near its eigenaxis path.",
            match cones.len() {
                0 => "no cone".to_string(),
                1 => "one cone".to_string(),
                n => format!("{n} cones"),
            }
        ),
        "time_unit": "s",
        "inertia": inertia,
        "torque_limit": torque,
        "initial": {"quaternion": start},
        "target": {"quaternion": target},
        "sensor_axis": sensor,
        "keep_out": cones,
        "final_time": {"min": lo, "max": hi},
    })
}

/// Principal inertias of a box of sides `1 : b : c`, in a random order, the largest scaled
/// into `[10, 10,000]`, drawn until the spread is at most [`MAX_INERTIA_RATIO`].
fn body(rng: &mut Xoshiro256PlusPlus) -> Vector3 {
    loop {
        let (b, c) = (log_uniform(rng, 0.1, 1.0), log_uniform(rng, 0.1, 1.0));
        let mut moments = [b * b + c * c, 1.0 + c * c, 1.0 + b * b];
        let (small, large) = (
            moments.iter().cloned().fold(f64::INFINITY, f64::min),
            moments.iter().cloned().fold(0.0, f64::max),
        );
        if large / small > MAX_INERTIA_RATIO {
            continue;
        }
        // A random order (Fisher-Yates), so the smallest moment is on any axis.
        for i in (1..3).rev() {
            let j = (rng.random::<f64>() * (i + 1) as f64) as usize % (i + 1);
            moments.swap(i, j);
        }
        let scale = log_uniform(rng, 10.0, 10_000.0) / large;
        return moments.map(|m| m * scale);
    }
}

/// The final-time window: from half the proven lower bound on the minimum time to four times
/// the eigenaxis bang-bang time (`2 sqrt(theta I_a / M_a)`, with `I_a` the inertia about the
/// axis and `M_a` the largest torque along it within the box).
fn time_bounds(inertia: &Vector3, torque: &Vector3, axis: &Vector3, angle: f64) -> (f64, f64) {
    let reach = |t: f64| largest_rotation(inertia, torque, (0.0, 0.0), t);
    // Rest to rest the bound is `|M| t^2 / (4 I_min)`: invert it at the angle.
    let lower = 2.0 * (angle / reach(2.0)).sqrt();
    let (i_axis, m_axis) = about_axis(inertia, torque, axis);
    let eigenaxis = 2.0 * (angle * i_axis / m_axis).sqrt();
    (0.5 * lower, 4.0 * eigenaxis)
}

/// The inertia about the unit `axis`, and the largest torque along it within the box.
fn about_axis(inertia: &[f64], torque: &[f64], axis: &Vector3) -> (f64, f64) {
    let i_axis: f64 = (0..3).map(|j| inertia[j] * axis[j] * axis[j]).sum();
    let m_axis = (0..3)
        .filter(|&j| axis[j].abs() > 1e-12)
        .map(|j| torque[j] / axis[j].abs())
        .fold(f64::INFINITY, f64::min);
    (i_axis, m_axis)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_window_holds_the_lower_bound_and_the_eigenaxis_time() {
        // Unit body and torque, 180 deg about z: lower bound 2 sqrt(pi / sqrt 3), eigenaxis
        // 2 sqrt(pi).
        let (lo, hi) = time_bounds(&[1.0; 3], &[1.0; 3], &[0.0, 0.0, 1.0], std::f64::consts::PI);
        let bound = 2.0 * (std::f64::consts::PI / 3f64.sqrt()).sqrt();
        assert!((lo - 0.5 * bound).abs() < 1e-12, "{lo}");
        assert!(
            (hi - 8.0 * std::f64::consts::PI.sqrt()).abs() < 1e-12,
            "{hi}"
        );
    }

    #[test]
    fn drawn_slews_are_valid_rigid_and_the_same_for_the_same_seed() {
        for i in 0..50 {
            let a = draw_valid(7, i).unwrap();
            assert_eq!(a, draw_valid(7, i).unwrap());
            let s = Scenario::from_value("t", a).unwrap();
            let (small, large) = (
                s.inertia.iter().cloned().fold(f64::INFINITY, f64::min),
                s.inertia.iter().cloned().fold(0.0, f64::max),
            );
            assert!(large / small <= MAX_INERTIA_RATIO + 1e-9);
            assert!((10.0 - 1e-9..=10_000.0 + 1e-9).contains(&large), "{large}");
            let angle = s.slew_angle_deg();
            assert!((10.0 - 1e-6..=180.0 + 1e-6).contains(&angle), "{angle}");
            for cone in &s.cones {
                for q in [s.initial, s.target] {
                    let end = cone.pointing(&q);
                    let off = degrees_between(&cone.direction, &end);
                    assert!(off > cone.half_angle.to_degrees() + END_CLEARANCE_DEG - 1e-9);
                }
            }
        }
    }
}
