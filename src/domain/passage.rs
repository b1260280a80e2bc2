//! Which way round each bright body a sensor path went: the distinction between the
//! dissertation's cases (above or below the Sun, the long way round the Earth).

use serde::{Deserialize, Serialize};

use crate::domain::attitude::{cross, dot, norm, unit, Quaternion, Vector3};
use crate::domain::cone::Cone;

/// How a path passed one cone.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Passage {
    /// The cone's name.
    pub cone: String,
    /// "above" or "below": the side of the cone's axis, along the normal `n = s0 x sf` of the
    /// start-to-target great circle, on which the path passed it at closest approach.
    pub side: String,
    /// Smallest angle between the sensor and the cone's axis, degrees.
    pub closest_deg: f64,
    /// Total angle the sensor swept about the cone's axis, degrees (right-handed about the
    /// axis); paths on opposite sides of a body differ in sign or by a full turn.
    pub sweep_deg: f64,
}

/// The passages of a path of unit attitudes past every cone, each of the cone's own body axis.
pub fn passages(attitude: &[Quaternion], cones: &[Cone]) -> Vec<Passage> {
    if attitude.is_empty() {
        return Vec::new();
    }
    cones
        .iter()
        .map(|cone| {
            let path: Vec<Vector3> = attitude.iter().map(|q| cone.pointing(q)).collect();
            let normal = great_circle_normal(&path[0], &path[path.len() - 1]);
            let d = &cone.direction;
            let (closest, sep) = path
                .iter()
                .map(|s| (s, cone.separation(s)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .expect("non-empty path");
            let height = dot(closest, &normal) - dot(d, &normal);
            let sweep = crate::domain::route::sweep(&path, d);
            Passage {
                cone: cone.name.clone(),
                side: if height >= 0.0 { "above" } else { "below" }.to_string(),
                closest_deg: sep.to_degrees(),
                sweep_deg: sweep.to_degrees(),
            }
        })
        .collect()
}

/// Unit normal of the great circle through `a` and `b`; for (anti)parallel ends any
/// perpendicular of `a`.
fn great_circle_normal(a: &Vector3, b: &Vector3) -> Vector3 {
    let n = cross(a, b);
    if norm(&n) > 1e-9 {
        return unit(&n);
    }
    let helper = if a[2].abs() < 0.9 {
        [0.0, 0.0, 1.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    unit(&cross(a, &helper))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path(elevation_deg: f64) -> Vec<Vector3> {
        // From azimuth 0 to 135 deg, bulging to the given elevation at azimuth 60 deg.
        (0..=100)
            .map(|i| {
                let f = i as f64 / 100.0;
                let az = (135.0 * f).to_radians();
                let el = (elevation_deg * (std::f64::consts::PI * f).sin()).to_radians();
                [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()]
            })
            .collect()
    }

    #[test]
    fn above_and_below_the_sun_are_told_apart() {
        let sun = Cone::keep_out(
            "sun",
            "sensor",
            [1.0, 0.0, 0.0],
            unit(&[0.5, 3f64.sqrt() / 2.0, 0.0]),
            47f64.to_radians(),
        );
        let attitudes = |path: Vec<Vector3>| -> Vec<Quaternion> {
            path.iter()
                .map(crate::domain::route::tests::pointing_x_at)
                .collect()
        };
        let up = passages(&attitudes(path(60.0)), std::slice::from_ref(&sun));
        let down = passages(&attitudes(path(-60.0)), std::slice::from_ref(&sun));
        assert_eq!(up[0].side, "above");
        assert_eq!(down[0].side, "below");
        assert!(up[0].sweep_deg * down[0].sweep_deg < 0.0);
        assert!(up[0].closest_deg > 30.0 && up[0].closest_deg < 60.0);
    }
}
