//! The minimum-time double integrator `x'' = u`, `|u| <= 1`, from rest at 0 to rest at 2:
//! known answer `tf = 2 sqrt(2) = 2.828427`, full thrust then full braking with the switch at
//! half time, and a Hamiltonian `H = -1` throughout.
//!
//! Two segments of free length let the joint move onto the switch, where each arc is a
//! polynomial the LGL rule represents exactly, so the collocated optimum is the true one.
//! Run with `cargo run -p slew-lgl --example double_integrator`.

use slew_lgl::test_problems::DoubleIntegrator;
use slew_lgl::{
    solve, Control, Every, InitialGuess, IterationLog, Mesh, SegmentLengths, SqpSettings, SqpStatus,
};

fn main() {
    let problem = DoubleIntegrator::rest_to_rest(2.0);
    let at = problem.linear_guess();
    let guess = InitialGuess { tf: 4.0, at: &at };
    let mesh = Mesh {
        degrees: vec![7; 2],
        lengths: SegmentLengths::Free {
            min_fraction: 0.01,
            initial: vec![0.5, 0.5],
        },
    };
    // Progress every 5 iterations, printed here: the engine itself never prints.
    let mut progress = Every {
        n: 5,
        inner: |e: &IterationLog| {
            println!(
                "iteration {:3}  tf {:.8}  violation {:.1e}",
                e.iteration, e.tf, e.violation
            );
            Control::Continue
        },
    };
    let out = match solve(
        &problem,
        &mesh,
        &guess,
        &SqpSettings::default(),
        &mut progress,
    ) {
        Ok(out) => out,
        Err(e) => {
            eprintln!("bad input: {e}");
            std::process::exit(2);
        }
    };
    let s = &out.solution;
    let exact = problem.minimum_time();
    let switch = s.segment_starts()[1];
    let worst_h = s
        .hamiltonian_fitted
        .iter()
        .fold(0.0f64, |a, h| a.max((h + 1.0).abs()));
    println!("status {}", s.status);
    println!("tf {:.6} (known answer {exact:.6})", s.tf);
    println!("switch at {switch:.6} (known answer {:.6})", exact / 2.0);
    println!("max |H + 1| {worst_h:.1e}");
    println!(
        "{} SQP iterations, {} QPs, {:.3} s",
        out.info.iterations, out.info.qp_solves, out.info.elapsed_s
    );
    let ok = s.status == SqpStatus::Converged
        && (s.tf - exact).abs() < 1e-7
        && (switch - exact / 2.0).abs() < 1e-6
        && worst_h < 1e-5;
    if !ok {
        eprintln!("the known answer was not reached");
        std::process::exit(1);
    }
}
