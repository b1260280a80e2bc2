//! Progress shown while the engines run: the SQP's iteration log on stderr (`slew refine
//! --verbose`). The engines never print; this observer does, for the command line.

use slew_lgl::{Control, IterationLog, Observer};

/// Prints every SQP iteration to stderr.
pub struct SqpLog;

impl Observer for SqpLog {
    fn observe(&mut self, e: &IterationLog) -> Control {
        eprintln!(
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
