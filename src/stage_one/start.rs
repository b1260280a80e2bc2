//! Stage one's guess as stage two's start: the guess's own trajectory, sampled where stage two
//! asks (the inverse-dynamics spline exactly, a direct guess by linear interpolation).

use crate::domain::attitude::{norm, State};
use crate::domain::error::{Result, SlewError};
use crate::domain::start::Start;
use crate::domain::units::NormalisedSlew;
use crate::stage_one::guess::Guess;
use crate::stage_one::inverse::WeightSet;

impl Guess {
    /// This guess as a start for stage two on `slew` (its scenario, normalised); `path` names
    /// the file in errors and in the plan. The torques are clipped to the box.
    pub fn start(&self, slew: &NormalisedSlew, path: &str) -> Result<Start> {
        self.check_shape(path)?;
        let tf = slew.scaling.from_time(self.tf);
        let cp = &self.control_points;
        if cp.alpha.is_some() {
            let (fitness, particle) =
                self.inverse_dynamics(path, slew, WeightSet::Cpp.weights())?;
            let end = fitness.trajectory(&particle, &[1.0]).quaternion[0];
            let limit = slew.torque_limit;
            let f = move |s: f64| {
                let t = fitness.trajectory(&particle, &[s]);
                let (w, q, u) = (t.rates[0], t.quaternion[0], t.torques[0]);
                (
                    State { rates: w, q }.to_vec(),
                    (0..3).map(|i| u[i].clamp(-limit[i], limit[i])).collect(),
                )
            };
            Ok(Start {
                label: path.to_string(),
                tf,
                at: Box::new(f),
                end,
            })
        } else {
            // A direct-PSO guess: interpolate its samples linearly.
            let s = self.samples.clone();
            let scaling = slew.scaling;
            let limit = slew.torque_limit;
            if s.t.len() < 2 {
                return Err(SlewError::input(
                    path,
                    "samples",
                    "expected at least two samples",
                ));
            }
            let end = *s.quaternion.last().unwrap_or(&slew.target);
            let total = *s.t.last().unwrap_or(&1.0);
            let f = move |frac: f64| {
                let t = frac * total;
                let i =
                    s.t.iter()
                        .rposition(|&x| x <= t)
                        .unwrap_or(0)
                        .min(s.t.len() - 2);
                let a = ((t - s.t[i]) / (s.t[i + 1] - s.t[i])).clamp(0.0, 1.0);
                let lerp = |x: &[f64], y: &[f64]| -> Vec<f64> {
                    x.iter().zip(y).map(|(p, q)| p + a * (q - p)).collect()
                };
                let w: Vec<f64> = lerp(&s.rates[i], &s.rates[i + 1])
                    .iter()
                    .map(|v| v * scaling.time)
                    .collect();
                let mut q = lerp(&s.quaternion[i], &s.quaternion[i + 1]);
                let n = norm(&q);
                q.iter_mut().for_each(|v| *v /= n);
                let u: Vec<f64> = lerp(&s.torques[i], &s.torques[i + 1])
                    .iter()
                    .enumerate()
                    .map(|(j, v)| (v / scaling.torque).clamp(-limit[j], limit[j]))
                    .collect();
                let state = State {
                    rates: [w[0], w[1], w[2]],
                    q: [q[0], q[1], q[2], q[3]],
                };
                (state.to_vec(), u)
            };
            Ok(Start {
                label: path.to_string(),
                tf,
                at: Box::new(f),
                end,
            })
        }
    }
}
