//! Keep-out cones around bright bodies: the sensor axis `s` must satisfy `s . d <= cos a`
//! for every cone of unit direction `d` and half-angle `a` (docs/method.md, section 1).

use crate::domain::attitude::{dot, Vector3};

/// One keep-out cone, in inertial coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct KeepOut {
    /// The bright body's name ("sun", "earth", ...).
    pub name: String,
    /// Unit direction of the cone's axis.
    pub direction: Vector3,
    /// Half-angle in radians, in (0, pi/2).
    pub half_angle: f64,
    /// `cos(half_angle)`, the bound on `s . d`.
    pub cos_half_angle: f64,
}

impl KeepOut {
    /// A cone; `direction` must already be a unit vector.
    pub fn new(name: &str, direction: Vector3, half_angle: f64) -> Self {
        Self {
            name: name.to_string(),
            direction,
            half_angle,
            cos_half_angle: half_angle.cos(),
        }
    }

    /// Angle (rad) between the sensor direction `s` (unit) and the cone's axis.
    pub fn separation(&self, s: &Vector3) -> f64 {
        dot(s, &self.direction).clamp(-1.0, 1.0).acos()
    }

    /// How far `s` lies inside the cone, in degrees: positive inside, negative outside (then
    /// its magnitude is the clearance).
    pub fn intrusion_deg(&self, s: &Vector3) -> f64 {
        (self.half_angle - self.separation(s)).to_degrees()
    }

    /// The penalty measure of Basu (2018): `max(0, s . d - cos a)`.
    #[inline(always)]
    pub fn excess(&self, s: &Vector3) -> f64 {
        (dot(s, &self.direction) - self.cos_half_angle).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intrusion_is_signed_in_degrees() {
        let cone = KeepOut::new("sun", [1.0, 0.0, 0.0], 30f64.to_radians());
        let inside = [20f64.to_radians().cos(), 20f64.to_radians().sin(), 0.0];
        let outside = [40f64.to_radians().cos(), 40f64.to_radians().sin(), 0.0];
        assert!((cone.intrusion_deg(&inside) - 10.0).abs() < 1e-9);
        assert!((cone.intrusion_deg(&outside) + 10.0).abs() < 1e-9);
        assert!(cone.excess(&inside) > 0.0 && cone.excess(&outside) == 0.0);
    }
}
