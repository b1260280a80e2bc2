//! Attitude kinematics and dynamics of a rigid body (docs/method.md, section 1).
//!
//! Quaternions are `[e1, e2, e3, e4]`, scalar last, Hamilton's product, rotating body vectors
//! into inertial ones; the kinematics are `e' = 1/2 e (x) [w, 0]` with `w` the body rates.

/// A unit quaternion `[e1, e2, e3, e4]`, scalar last.
pub type Quaternion = [f64; 4];
/// A 3-vector.
pub type Vector3 = [f64; 3];

/// The identity rotation.
pub const IDENTITY: Quaternion = [0.0, 0.0, 0.0, 1.0];

/// Dot product.
#[inline(always)]
pub fn dot(a: &Vector3, b: &Vector3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Cross product.
#[inline(always)]
pub fn cross(a: &Vector3, b: &Vector3) -> Vector3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Euclidean norm.
pub fn norm(a: &[f64]) -> f64 {
    a.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// `a` scaled to unit length (`a` must not be zero).
pub fn unit(a: &Vector3) -> Vector3 {
    let n = norm(a);
    [a[0] / n, a[1] / n, a[2] / n]
}

/// Hamilton product `a (x) b`.
pub fn multiply(a: &Quaternion, b: &Quaternion) -> Quaternion {
    let (av, aw) = ([a[0], a[1], a[2]], a[3]);
    let (bv, bw) = ([b[0], b[1], b[2]], b[3]);
    let c = cross(&av, &bv);
    [
        aw * bv[0] + bw * av[0] + c[0],
        aw * bv[1] + bw * av[1] + c[1],
        aw * bv[2] + bw * av[2] + c[2],
        aw * bw - dot(&av, &bv),
    ]
}

/// The inverse rotation.
pub fn conjugate(q: &Quaternion) -> Quaternion {
    [-q[0], -q[1], -q[2], q[3]]
}

/// Rotates body vector `v` into the inertial frame: `q (x) v (x) q*`.
#[inline(always)]
pub fn rotate(q: &Quaternion, v: &Vector3) -> Vector3 {
    let qv = [q[0], q[1], q[2]];
    let t = cross(&qv, v);
    let t = [2.0 * t[0], 2.0 * t[1], 2.0 * t[2]];
    let u = cross(&qv, &t);
    [
        v[0] + q[3] * t[0] + u[0],
        v[1] + q[3] * t[1] + u[1],
        v[2] + q[3] * t[2] + u[2],
    ]
}

/// The rotation by `angle` (rad) about unit `axis`.
pub fn from_axis_angle(axis: &Vector3, angle: f64) -> Quaternion {
    let (s, c) = (0.5 * angle).sin_cos();
    [axis[0] * s, axis[1] * s, axis[2] * s, c]
}

/// Axis and angle of the shorter rotation that `q` represents: angle in `[0, pi]`. For an
/// angle below 1e-12 rad the axis is arbitrary and returned as `[0, 0, 1]`.
pub fn to_axis_angle(q: &Quaternion) -> (Vector3, f64) {
    let q = if q[3] < 0.0 {
        [-q[0], -q[1], -q[2], -q[3]]
    } else {
        *q
    };
    let s = norm(&q[..3]);
    let angle = 2.0 * s.atan2(q[3]);
    if angle < 1e-12 {
        ([0.0, 0.0, 1.0], 0.0)
    } else {
        ([q[0] / s, q[1] / s, q[2] / s], angle)
    }
}

/// Rotation angle (rad, in `[0, pi]`) between two attitudes, whatever their signs.
pub fn angle_between(a: &Quaternion, b: &Quaternion) -> f64 {
    let d = multiply(&conjugate(a), b);
    2.0 * norm(&d[..3]).atan2(d[3].abs())
}

/// Quaternion rate `e' = 1/2 e (x) [w, 0]`.
#[inline(always)]
pub fn quaternion_rate(e: &Quaternion, w: &Vector3) -> Quaternion {
    [
        0.5 * (e[3] * w[0] - e[2] * w[1] + e[1] * w[2]),
        0.5 * (e[2] * w[0] + e[3] * w[1] - e[0] * w[2]),
        0.5 * (-e[1] * w[0] + e[0] * w[1] + e[3] * w[2]),
        -0.5 * (e[0] * w[0] + e[1] * w[1] + e[2] * w[2]),
    ]
}

/// Euler's equations: `I w' = u - w x (I w)` for principal inertias `inertia`.
#[inline(always)]
pub fn rate_derivative(inertia: &Vector3, w: &Vector3, u: &Vector3) -> Vector3 {
    [
        (u[0] - (inertia[2] - inertia[1]) * w[1] * w[2]) / inertia[0],
        (u[1] - (inertia[0] - inertia[2]) * w[2] * w[0]) / inertia[1],
        (u[2] - (inertia[1] - inertia[0]) * w[0] * w[1]) / inertia[2],
    ]
}

/// The torque that produces rate derivative `w_dot` at rates `w`: Euler's equations solved
/// for `u` (the inverse dynamics).
#[inline(always)]
pub fn torque_for(inertia: &Vector3, w: &Vector3, w_dot: &Vector3) -> Vector3 {
    [
        inertia[0] * w_dot[0] + (inertia[2] - inertia[1]) * w[1] * w[2],
        inertia[1] * w_dot[1] + (inertia[0] - inertia[2]) * w[2] * w[0],
        inertia[2] * w_dot[2] + (inertia[1] - inertia[0]) * w[0] * w[1],
    ]
}

/// The state of a rigid body: body rates and attitude. The integrators and the solvers hold
/// it as the 7-vector `[w1, w2, w3, e1, e2, e3, e4]` (rates first); this type is the one place
/// that packs and unpacks that layout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Body rates.
    pub rates: Vector3,
    /// Attitude (unit, scalar last).
    pub q: Quaternion,
}

impl State {
    /// At rest in attitude `q`.
    pub fn at_rest(q: Quaternion) -> Self {
        Self { rates: [0.0; 3], q }
    }

    /// From the 7-vector layout (at least 7 entries; the first 7 are read).
    pub fn from_slice(x: &[f64]) -> Self {
        Self {
            rates: [x[0], x[1], x[2]],
            q: [x[3], x[4], x[5], x[6]],
        }
    }

    /// The 7-vector layout.
    pub fn to_array(&self) -> [f64; 7] {
        let (w, q) = (self.rates, self.q);
        [w[0], w[1], w[2], q[0], q[1], q[2], q[3]]
    }

    /// The 7-vector layout as a `Vec`, as the LGL engine's guesses take it.
    pub fn to_vec(&self) -> Vec<f64> {
        self.to_array().to_vec()
    }
}

/// Derivative of the state `[w1, w2, w3, e1, e2, e3, e4]` under torque `u`.
pub fn state_derivative(inertia: &Vector3, x: &[f64; 7], u: &Vector3) -> [f64; 7] {
    let State { rates: w, q: e } = State::from_slice(x);
    let wd = rate_derivative(inertia, &w, u);
    let ed = quaternion_rate(&e, &w);
    State { rates: wd, q: ed }.to_array()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sensor_turns_with_rotation_about_z() {
        let theta: f64 = 135f64.to_radians();
        let q = from_axis_angle(&[0.0, 0.0, 1.0], theta);
        let s = rotate(&q, &[1.0, 0.0, 0.0]);
        // docs/method.md, section 1: a rotation theta about z turns b1 to [cos theta, sin theta, 0].
        assert!((s[0] - theta.cos()).abs() < 1e-15 && (s[1] - theta.sin()).abs() < 1e-15);
        // docs/method.md's closed form of the first column.
        let e = q;
        let closed = [
            1.0 - 2.0 * (e[1] * e[1] + e[2] * e[2]),
            2.0 * (e[0] * e[1] + e[2] * e[3]),
            2.0 * (e[0] * e[2] - e[1] * e[3]),
        ];
        for i in 0..3 {
            assert!((s[i] - closed[i]).abs() < 1e-15);
        }
    }

    #[test]
    fn axis_angle_round_trip_takes_the_shorter_way() {
        let axis = unit(&[0.3, -0.5, 0.8]);
        for deg in [0.0, 1e-9, 10.0, 135.0, 179.999, 180.0, 250.0] {
            let q = from_axis_angle(&axis, f64::to_radians(deg));
            let (a, angle) = to_axis_angle(&q);
            let expected = if deg > 180.0 { 360.0 - deg } else { deg };
            assert!((angle.to_degrees() - expected).abs() < 1e-9, "{deg}");
            if expected > 1e-6 {
                let sign = if deg > 180.0 { -1.0 } else { 1.0 };
                for i in 0..3 {
                    assert!((a[i] - sign * axis[i]).abs() < 1e-9);
                }
            }
            assert!(angle_between(&q, &from_axis_angle(&a, angle)) < 1e-9);
        }
    }

    #[test]
    fn inverse_dynamics_inverts_euler() {
        let inertia = [1.0, 2.5, 0.7];
        let w = [0.3, -0.2, 0.9];
        let u = [0.4, -0.1, 0.25];
        let wd = rate_derivative(&inertia, &w, &u);
        let back = torque_for(&inertia, &w, &wd);
        for i in 0..3 {
            assert!((back[i] - u[i]).abs() < 1e-15);
        }
    }
}
