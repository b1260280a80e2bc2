//! Roll-free pointing targets (`target: {"sensor", "direction"}`, docs/scenario-format.md):
//! only a sensor's inertial direction at the end is asked for, the roll about it is free.
//!
//! The attitudes that point body axis `s` at inertial `d` are `q(phi) = q_ref (x) [sin(phi/2)
//! s, cos(phi/2)]`, with `q_ref` any one of them: a great circle of the unit quaternions, and
//! so the unit quaternions in the plane spanned by `q_ref` and `q_ref (x) [s, 0]`. Stage two
//! imposes the end condition as the two linear rows `n1 . q(tf) = 0`, `n2 . q(tf) = 0` with
//! `n1, n2` the plane's orthogonal complement (the dynamics keep `|q| = 1`); the multipliers of
//! those rows carry the transversality condition, `lambda_q(tf)` orthogonal to the circle's
//! tangent `q(tf) (x) [s, 0]` (docs/method.md, section "Roll-free targets").
//!
//! Roll zero is the attitude reached from the initial one by the shortest rotation that turns
//! the sensor onto `d` (about `s0 x d`); rolls are measured about the body's sensor axis from
//! it, in degrees in (-180, 180].

use crate::domain::attitude::{
    cross, dot, multiply, norm, rotate, to_axis_angle, unit, Quaternion, Vector3,
};
use crate::domain::cone::ConeKind;
use crate::domain::error::{End, Result, SlewError};
use crate::domain::pointing::Pointing;

/// The spacing (degrees) of the rolls scanned for the target the stages start from.
pub const START_SCAN_DEG: f64 = 1.0;

/// A roll-free target.
#[derive(Debug, Clone, PartialEq)]
pub struct RollFree {
    /// The pointed sensor's name.
    pub sensor: String,
    /// Its unit axis in the body frame.
    pub axis: Vector3,
    /// The unit inertial direction it must point at.
    pub direction: Vector3,
    /// The roll-zero target (module docs).
    pub reference: Quaternion,
    /// The roll (radians) of the fixed target the stages start from ([`RollFree::start_roll`]).
    pub start_roll: f64,
    /// The roll stage two chose, once it has (the scenario's target is then fixed at it).
    pub chosen: Option<f64>,
}

impl RollFree {
    /// The roll-free target pointing `axis` (unit, body) at `direction` (unit, inertial) from
    /// `initial`, its start roll not yet chosen.
    pub fn new(sensor: &str, axis: Vector3, direction: Vector3, initial: &Quaternion) -> Self {
        let from = rotate(initial, &axis);
        let c = dot(&from, &direction).clamp(-1.0, 1.0);
        let mut turn = cross(&from, &direction);
        if norm(&turn) < 1e-12 {
            // Parallel or opposite: any axis normal to the sensor's direction turns it; the
            // one from the basis vector least along it, so the choice is deterministic.
            let k = (0..3)
                .min_by(|&a, &b| from[a].abs().total_cmp(&from[b].abs()))
                .unwrap_or(0);
            let mut e = [0.0; 3];
            e[k] = 1.0;
            turn = cross(&from, &e);
        }
        let shortest = crate::domain::attitude::from_axis_angle(&unit(&turn), c.acos());
        Self {
            sensor: sensor.to_string(),
            axis,
            direction,
            reference: multiply(&shortest, initial),
            start_roll: 0.0,
            chosen: None,
        }
    }

    /// The target at roll `roll` (radians).
    pub fn at(&self, roll: f64) -> Quaternion {
        let (s, c) = (0.5 * roll).sin_cos();
        let a = self.axis;
        multiply(&self.reference, &[a[0] * s, a[1] * s, a[2] * s, c])
    }

    /// The roll (radians, in (-pi, pi]) of the target nearest `q`: `q` projected onto the
    /// circle of targets.
    pub fn roll_of(&self, q: &Quaternion) -> f64 {
        let r = multiply(&crate::domain::attitude::conjugate(&self.reference), q);
        let along = dot(&[r[0], r[1], r[2]], &self.axis);
        // q and -q are one attitude: the roll is taken mod 2 pi with the scalar made >= 0.
        let (along, scalar) = if r[3] < 0.0 {
            (-along, -r[3])
        } else {
            (along, r[3])
        };
        let roll = 2.0 * along.atan2(scalar);
        if roll <= -std::f64::consts::PI {
            roll + 2.0 * std::f64::consts::PI
        } else {
            roll
        }
    }

    /// The two unit quaternions orthogonal to the plane of the circle of targets (and to each
    /// other): the end condition is `n . q(tf) = 0` for both.
    pub fn normals(&self) -> [Quaternion; 2] {
        let a = self.axis;
        let basis = [
            self.reference,
            multiply(&self.reference, &[a[0], a[1], a[2], 0.0]),
        ];
        // Gram-Schmidt of the unit vectors e1..e4 against the plane and each other; the two
        // with the largest remainders are kept, so no near-zero remainder is normalised.
        let mut found: Vec<Quaternion> = Vec::new();
        let mut candidates: Vec<(f64, Quaternion)> = (0..4)
            .map(|k| {
                let mut e = [0.0; 4];
                e[k] = 1.0;
                let r = remove(&e, &basis);
                (norm(&r), r)
            })
            .collect();
        candidates.sort_by(|a, b| b.0.total_cmp(&a.0));
        for (_, r) in candidates {
            let r = remove(&r, &found);
            let n = norm(&r);
            if n > 0.3 && found.len() < 2 {
                found.push([r[0] / n, r[1] / n, r[2] / n, r[3] / n]);
            }
        }
        [found[0], found[1]]
    }

    /// The circle's tangent at target `q` (twice `dq/dphi`): the direction in which the end
    /// costate `lambda_q(tf)` must have no component (transversality).
    pub fn tangent(&self, q: &Quaternion) -> Quaternion {
        let a = self.axis;
        multiply(q, &[a[0], a[1], a[2], 0.0])
    }

    /// The angle (radians) between the sensor's direction at attitude `q` and the target
    /// direction.
    pub fn pointing_error(&self, q: &Quaternion) -> f64 {
        let s = rotate(q, &self.axis);
        norm(&cross(&s, &self.direction)).atan2(dot(&s, &self.direction))
    }
}

/// `v` less its components along the orthonormal `basis`.
fn remove(v: &Quaternion, basis: &[Quaternion]) -> Quaternion {
    let mut r = *v;
    for b in basis {
        let c: f64 = (0..4).map(|i| r[i] * b[i]).sum();
        for i in 0..4 {
            r[i] -= c * b[i];
        }
    }
    r
}

/// The body as the start roll's estimate needs it.
pub(crate) struct Body<'a> {
    pub inertia: &'a Vector3,
    pub torque_limit: &'a Vector3,
}

/// The roll-free target of `sensor` pointed at `direction`, with the start roll chosen: of
/// the rolls every [`START_SCAN_DEG`] whose target is clear of every cone, the one whose
/// eigenaxis rest-to-rest slew is fastest (full torque about the rotation axis, `t = 2
/// sqrt(theta / alpha)` with `alpha = min_i u_i / (I_i |a_i|)`; cones, a rate limit and end
/// rates left out: only the start of stage two's own choice). `field` names the target in
/// errors.
pub(crate) fn roll_free_target(
    file: &str,
    field: &str,
    (sensor, direction): (&str, Vector3),
    initial: &Quaternion,
    pointing: &Pointing,
    body: Body,
) -> Result<RollFree> {
    let Some(axis) = pointing.sensors.iter().find(|s| s.name == sensor) else {
        let names: Vec<&str> = pointing.sensors.iter().map(|s| s.name.as_str()).collect();
        return Err(SlewError::input(
            file,
            format!("{field}.sensor"),
            format!("expected the name of a sensor or keep-in axis ({names:?}), got '{sensor}'"),
        ));
    };
    let mut target = RollFree::new(sensor, axis.axis, direction, initial);
    // The pointed axis's own cones see the direction alone, whatever the roll: named as such.
    for (cone, cone_field) in pointing.cones.iter().zip(&pointing.fields) {
        if cone.axis == axis.axis && cone.intrusion_deg(&direction) > 0.0 {
            return Err(SlewError::input_at_end(
                file,
                cone_field,
                End::Target,
                format!(
                    "infeasible scenario: the target direction {direction:?} of '{sensor}' \
                     lies {} the '{}' cone",
                    match cone.kind {
                        ConeKind::KeepOut => "inside",
                        ConeKind::KeepIn => "outside",
                    },
                    cone.name
                ),
            ));
        }
    }
    let steps = (360.0 / START_SCAN_DEG).round() as usize;
    let best = (0..steps)
        .map(|k| (k as f64 * START_SCAN_DEG).to_radians())
        .filter(|&roll| {
            let q = target.at(roll);
            pointing
                .cones
                .iter()
                .all(|c| c.intrusion_deg(&c.pointing(&q)) <= 0.0)
        })
        .map(|roll| (eigenaxis_estimate(initial, &target.at(roll), &body), roll))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    let Some((_, roll)) = best else {
        return Err(SlewError::input(
            file,
            field,
            format!(
                "infeasible scenario: no roll about '{sensor}' pointed at {direction:?} keeps \
                 every cone's constraint at the target (rolls scanned every {START_SCAN_DEG} deg)"
            ),
        ));
    };
    target.start_roll = if roll > std::f64::consts::PI {
        roll - 2.0 * std::f64::consts::PI
    } else {
        roll
    };
    Ok(target)
}

/// The eigenaxis rest-to-rest time from `a` to `b` at full torque (see [`roll_free_target`]).
fn eigenaxis_estimate(a: &Quaternion, b: &Quaternion, body: &Body) -> f64 {
    let (axis, angle) = to_axis_angle(&multiply(&crate::domain::attitude::conjugate(a), b));
    let alpha = (0..3)
        .map(|i| body.torque_limit[i] / (body.inertia[i] * axis[i].abs()))
        .fold(f64::INFINITY, f64::min);
    2.0 * (angle / alpha).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::attitude::{from_axis_angle, IDENTITY};

    fn target() -> RollFree {
        let initial = from_axis_angle(&unit(&[0.3, -0.5, 0.8]), 0.7);
        RollFree::new(
            "t",
            unit(&[0.6, 0.8, 0.0]),
            unit(&[-0.2, 0.4, 0.9]),
            &initial,
        )
    }

    #[test]
    fn every_roll_points_the_sensor_and_reads_back() {
        let t = target();
        for k in -17..=18 {
            let roll = k as f64 * 10.0f64.to_radians();
            let q = t.at(roll);
            assert!(t.pointing_error(&q) < 1e-12);
            let back = t.roll_of(&q);
            let wrapped = (back - roll).rem_euclid(2.0 * std::f64::consts::PI);
            assert!(
                wrapped.min(2.0 * std::f64::consts::PI - wrapped) < 1e-12,
                "{k}"
            );
            // -q is the same attitude and the same roll.
            let minus = [-q[0], -q[1], -q[2], -q[3]];
            assert!((t.roll_of(&minus) - back).abs() < 1e-12);
            for n in t.normals() {
                assert!((0..4).map(|i| n[i] * q[i]).sum::<f64>().abs() < 1e-12);
            }
            let tangent = t.tangent(&q);
            assert!((0..4).map(|i| tangent[i] * q[i]).sum::<f64>().abs() < 1e-12);
        }
        let [a, b] = t.normals();
        assert!((norm(&a) - 1.0).abs() < 1e-12 && (norm(&b) - 1.0).abs() < 1e-12);
        assert!((0..4).map(|i| a[i] * b[i]).sum::<f64>().abs() < 1e-12);
    }

    #[test]
    fn roll_zero_is_the_shortest_turn_of_the_sensor() {
        let t = target();
        let from = rotate(&from_axis_angle(&unit(&[0.3, -0.5, 0.8]), 0.7), &t.axis);
        let initial = from_axis_angle(&unit(&[0.3, -0.5, 0.8]), 0.7);
        let turn = crate::domain::attitude::angle_between(&initial, &t.at(0.0));
        assert!((turn - dot(&from, &t.direction).acos()).abs() < 1e-12);
        for k in 1..36 {
            let q = t.at(k as f64 * 10.0f64.to_radians());
            assert!(crate::domain::attitude::angle_between(&initial, &q) > turn);
        }
        // Opposite directions still give a turn of pi that points the sensor.
        let flip = RollFree::new("t", [0.0, 0.0, 1.0], [0.0, 0.0, -1.0], &IDENTITY);
        assert!(flip.pointing_error(&flip.at(0.3)) < 1e-12);
    }
}
