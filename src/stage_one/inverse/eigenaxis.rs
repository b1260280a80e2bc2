//! The eigenaxis frame the axis angles are measured in, and the eigenaxis slew seeded as a
//! particle the swarm must beat.

use super::*;

impl InverseDynamics {
    /// The smooth eigenaxis slew as a particle: every axis control point zero, theta's free
    /// points the least-squares fit of the bang-bang profile (constant angular acceleration,
    /// then the same deceleration), and the shortest final time at which no sample's torque
    /// exceeds its limit (clamped to the time bounds). On a fixed axis the rates scale as
    /// 1 / tf and the torques, gyroscopic term included, as 1 / tf^2, so one evaluation at
    /// tf = 1 gives that time.
    pub fn eigenaxis_particle(&self) -> Vec<f64> {
        let n = self.free;
        let mut particle = vec![0.0; 3 * n + 1];
        particle[2 * n..3 * n].copy_from_slice(&self.bang_bang_theta_points());
        particle[3 * n] = 1.0;
        let worst_ratio = crate::domain::units::uniform_parameters(self.samples.rows.len())
            .into_iter()
            .map(|u| {
                let torques = self.torque_at(&particle, u);
                (0..3)
                    .map(|k| torques[k].abs() / self.torque_limit[k])
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        let (lo, hi) = self.time_bounds;
        // A hair above the limit time, so that rounding leaves no torque excess at all.
        particle[3 * n] = (worst_ratio.sqrt() * (1.0 + 1e-9)).clamp(lo, hi);
        particle
    }

    /// Theta's free control points fitted by least squares to `theta_f b(u)`, `b` the
    /// rest-to-rest bang-bang profile (`2 u^2`, then `1 - 2 (1 - u)^2`), at 101 parameters.
    fn bang_bang_theta_points(&self) -> Vec<f64> {
        let n = self.free;
        let theta_f = self.end[2];
        let mut points = vec![0.0; n + 4];
        points[n + 2] = theta_f;
        points[n + 3] = theta_f;
        let parameters = crate::domain::units::uniform_parameters(101);
        // The spline is linear in its control points: the fixed ends' share, and one column
        // per free point from a unit control point.
        let value = |points: &[f64], u: f64| self.spline.evaluate(points, u)[0];
        let rows = parameters.len();
        let ends: Vec<f64> = parameters.iter().map(|&u| value(&points, u)).collect();
        let mut design = nalgebra::DMatrix::zeros(rows, n);
        let mut unit = vec![0.0; n + 4];
        for j in 0..n {
            unit[2 + j] = 1.0;
            for (i, &u) in parameters.iter().enumerate() {
                design[(i, j)] = value(&unit, u);
            }
            unit[2 + j] = 0.0;
        }
        let residual = nalgebra::DVector::from_iterator(
            rows,
            parameters.iter().zip(&ends).map(|(&u, end)| {
                let b = if u <= 0.5 {
                    2.0 * u * u
                } else {
                    1.0 - 2.0 * (1.0 - u) * (1.0 - u)
                };
                theta_f * b - end
            }),
        );
        let normal = design.transpose() * &design;
        let rhs = design.transpose() * residual;
        match normal.cholesky() {
            Some(c) => c.solve(&rhs).iter().copied().collect(),
            // The basis columns are independent for any n >= 1; keep a linear ramp regardless.
            None => (1..=n)
                .map(|i| theta_f * i as f64 / (n + 1) as f64)
                .collect(),
        }
    }
}

/// The eigenaxis frame of the rotation from `initial` to `target` and its angle (the shorter
/// rotation, angle in `[0, pi]`): three orthonormal columns, the eigenaxis first, a right-handed
/// set. A zero rotation takes the eigenaxis z.
pub fn eigenaxis_frame(initial: &Quaternion, target: &Quaternion) -> ([Vector3; 3], f64) {
    let relative = multiply(&crate::domain::attitude::conjugate(initial), target);
    let (axis, angle) = to_axis_angle(&relative);
    // Any unit vector normal to the axis will do; crossing with the coordinate axis least
    // aligned with it keeps the product well away from zero.
    let least = (0..3)
        .min_by(|&i, &j| axis[i].abs().total_cmp(&axis[j].abs()))
        .unwrap_or(0);
    let mut basis = [0.0; 3];
    basis[least] = 1.0;
    let second = unit(&cross(&axis, &basis));
    let third = cross(&axis, &second);
    ([axis, second, third], angle)
}
