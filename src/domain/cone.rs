//! Pointing constraints: a body axis `b` (a sensor, an antenna, a radiator) kept out of, or
//! inside, a cone about an inertial direction (docs/method.md, section 1).
//!
//! Both kinds are held in one form, `s . d <= cos a` with `s = R(q) b` the axis in inertial
//! coordinates: a keep-out cone of direction `d` and half-angle `a` as given, and a keep-in
//! cone of direction `d_in` and half-angle `a_in` as the keep-out cone of direction `-d_in` and
//! half-angle `180 deg - a_in` (the angle to `-d_in` is 180 deg less the angle to `d_in`, so
//! "within `a_in` of `d_in`" is "at least `180 - a_in` from `-d_in`"). Every solver, the
//! penalty, the path constraints, the clearance proof and the route signature then see one
//! kind of cone; only reports say which kind it was.

use crate::domain::attitude::{dot, norm, rotate, Quaternion, Vector3};

/// Which side of its boundary a cone keeps the axis on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConeKind {
    /// The axis stays outside the cone (a bright body).
    KeepOut,
    /// The axis stays inside the cone (an antenna towards the Earth).
    KeepIn,
}

/// One pointing constraint, in the keep-out form `s . direction <= cos(half_angle)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Cone {
    /// The cone's name as reports show it ("sun"; "tracker: sun" for a sensor of several).
    pub name: String,
    /// The name of the body axis it constrains (a sensor's, or a keep-in entry's).
    pub sensor: String,
    /// The constrained axis in the body frame, unit.
    pub axis: Vector3,
    /// Unit direction of the keep-out form's axis (the keep-in direction negated).
    pub direction: Vector3,
    /// Half-angle of the keep-out form in radians, in (0, pi) (`pi - a_in` for keep-in).
    pub half_angle: f64,
    /// `cos(half_angle)`, the bound on `s . d`.
    pub cos_half_angle: f64,
    /// Which kind the file gave.
    pub kind: ConeKind,
}

impl Cone {
    /// A keep-out cone of unit `direction` and `half_angle` (radians) for the unit body `axis`
    /// of the sensor named `sensor`.
    pub fn keep_out(
        name: &str,
        sensor: &str,
        axis: Vector3,
        direction: Vector3,
        half_angle: f64,
    ) -> Self {
        Self {
            name: name.to_string(),
            sensor: sensor.to_string(),
            axis,
            direction,
            half_angle,
            cos_half_angle: half_angle.cos(),
            kind: ConeKind::KeepOut,
        }
    }

    /// A keep-in cone: the unit body `axis` stays within `half_angle` (radians) of the unit
    /// inertial `direction`; held as the keep-out cone about `-direction` (module docs).
    pub fn keep_in(name: &str, axis: Vector3, direction: Vector3, half_angle: f64) -> Self {
        let outer = std::f64::consts::PI - half_angle;
        Self {
            name: name.to_string(),
            sensor: name.to_string(),
            axis,
            direction: direction.map(|v| -v),
            half_angle: outer,
            cos_half_angle: outer.cos(),
            kind: ConeKind::KeepIn,
        }
    }

    /// The constrained axis in inertial coordinates at the unit attitude `q`.
    #[inline(always)]
    pub fn pointing(&self, q: &Quaternion) -> Vector3 {
        rotate(q, &self.axis)
    }

    /// The same at an attitude `q` of any norm (interpolated quaternions are not unit).
    pub fn pointing_normalised(&self, q: &Quaternion) -> Vector3 {
        let n = norm(q);
        rotate(&[q[0] / n, q[1] / n, q[2] / n, q[3] / n], &self.axis)
    }

    /// Angle (rad) between the inertial axis direction `s` (unit) and the keep-out form's
    /// axis.
    pub fn separation(&self, s: &Vector3) -> f64 {
        dot(s, &self.direction).clamp(-1.0, 1.0).acos()
    }

    /// How far `s` violates the cone, in degrees: positive inside a keep-out cone or outside
    /// a keep-in one, negative otherwise (then its magnitude is the clearance).
    pub fn intrusion_deg(&self, s: &Vector3) -> f64 {
        (self.half_angle - self.separation(s)).to_degrees()
    }

    /// The penalty measure of Basu (2018): `max(0, s . d - cos a)`.
    #[inline(always)]
    pub fn excess(&self, s: &Vector3) -> f64 {
        (dot(s, &self.direction) - self.cos_half_angle).max(0.0)
    }

    /// The direction and half-angle (degrees) the file gave: the keep-in form undone.
    pub fn as_given(&self) -> (Vector3, f64) {
        match self.kind {
            ConeKind::KeepOut => (self.direction, self.half_angle.to_degrees()),
            ConeKind::KeepIn => (
                self.direction.map(|v| -v),
                180.0 - self.half_angle.to_degrees(),
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intrusion_is_signed_in_degrees() {
        let x = [1.0, 0.0, 0.0];
        let cone = Cone::keep_out("sun", "sensor", x, x, 30f64.to_radians());
        let inside = [20f64.to_radians().cos(), 20f64.to_radians().sin(), 0.0];
        let outside = [40f64.to_radians().cos(), 40f64.to_radians().sin(), 0.0];
        assert!((cone.intrusion_deg(&inside) - 10.0).abs() < 1e-9);
        assert!((cone.intrusion_deg(&outside) + 10.0).abs() < 1e-9);
        assert!(cone.excess(&inside) > 0.0 && cone.excess(&outside) == 0.0);
    }

    #[test]
    fn keep_in_violation_is_the_angle_past_its_edge() {
        // An antenna kept within 70 deg of the Earth (+x): at 50 deg it clears the edge by
        // 20 deg, at 85 deg it is 15 deg outside.
        let earth = [1.0, 0.0, 0.0];
        let cone = Cone::keep_in("antenna", [0.0, 0.0, 1.0], earth, 70f64.to_radians());
        let at = |deg: f64| [deg.to_radians().cos(), deg.to_radians().sin(), 0.0];
        assert!((cone.intrusion_deg(&at(50.0)) + 20.0).abs() < 1e-9);
        assert!((cone.intrusion_deg(&at(85.0)) - 15.0).abs() < 1e-9);
        assert_eq!(cone.excess(&at(50.0)), 0.0);
        assert!(cone.excess(&at(85.0)) > 0.0);
        let (d, a) = cone.as_given();
        assert!((d[0] - 1.0).abs() < 1e-15 && (a - 70.0).abs() < 1e-12);
    }

    #[test]
    fn pointing_rotates_the_cones_own_axis() {
        // A quarter turn about z takes the body y axis to inertial -x, at any norm of q.
        let h = std::f64::consts::FRAC_PI_4;
        let cone = Cone::keep_out("c", "s", [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], 0.1);
        let q = [0.0, 0.0, h.sin(), h.cos()];
        let long = q.map(|v| 1.3 * v);
        for s in [cone.pointing(&q), cone.pointing_normalised(&long)] {
            assert!((s[0] + 1.0).abs() < 1e-12 && s[1].abs() < 1e-12 && s[2].abs() < 1e-12);
        }
    }
}
