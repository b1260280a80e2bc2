//! Progress shown while the engines run: the swarm's progress bar (`slew pso`) and the SQP's
//! iteration log on stderr (`slew refine --verbose`). The engines never print; these
//! observers do, for the command line.

use slew_lgl::{Control, IterationLog, Observer};

/// Prints every SQP iteration to stderr.
pub struct SqpLog;

impl Observer for SqpLog {
    fn observe(&mut self, e: &IterationLog) -> Control {
        errln!(
            "sqp {:4} tf {:.8} violation {:.2e} kkt {:.2e} step {:.3} |d| {:.1e} proximal {:.0e}{}",
            e.iteration,
            e.tf,
            e.violation,
            e.kkt,
            e.step,
            e.step_norm,
            e.proximal,
            if e.elastic { " elastic" } else { "" }
        );
        Control::Continue
    }
}

/// Moves a progress bar with the swarm's iterations and shows the best cost.
pub struct SwarmBar<'a>(pub &'a indicatif::ProgressBar);

impl slew_swarm::Observer for SwarmBar<'_> {
    fn observe(&mut self, p: &slew_swarm::Progress) -> slew_swarm::Control {
        self.0.set_position(p.iteration as u64);
        self.0
            .set_message(format!("best cost {:.4}", p.best.merit()));
        slew_swarm::Control::Continue
    }
}
