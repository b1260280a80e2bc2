//! The swarm on the 2-D Rosenbrock valley, whose minimum is 0 at (1, 1): progress every 100
//! iterations through an observer, and the same seed on one thread and on all of them giving
//! the same answer to the bit. Run with `cargo run -p slew-swarm --example rosenbrock`.

use slew_swarm::test_functions::Rosenbrock;
use slew_swarm::{minimise, Bounds, Control, Every, Progress, SwarmOutcome, SwarmSettings};

fn run(settings: &SwarmSettings, observe: bool) -> SwarmOutcome {
    let bounds = Bounds {
        lower: vec![-3.0; 2],
        upper: vec![3.0; 2],
    };
    let mut progress = Every {
        n: 100,
        inner: |p: &Progress| {
            println!("iteration {:4}  best cost {:.3e}", p.iteration, p.best.cost);
            Control::Continue
        },
    };
    let result = if observe {
        minimise(&Rosenbrock(2), &bounds, settings, &mut progress)
    } else {
        minimise(&Rosenbrock(2), &bounds, settings, &mut ())
    };
    result.unwrap_or_else(|e| {
        eprintln!("bad input: {e}");
        std::process::exit(2)
    })
}

fn main() {
    let settings = SwarmSettings {
        particles: 60,
        iterations: 1500,
        seed: 5,
        ..SwarmSettings::default()
    };
    let all = run(&settings, true);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map(|pool| pool.install(|| run(&settings, false)))
        .unwrap_or_else(|e| {
            eprintln!("no thread pool: {e}");
            std::process::exit(1)
        });
    let x = &all.solution.position;
    println!(
        "minimum {:.3e} at ({:.5}, {:.5}) (known answer 0 at (1, 1))",
        all.solution.fitness.cost, x[0], x[1]
    );
    println!(
        "{} evaluations in {:.3} s on {} threads; {} stagnation resets",
        all.info.evaluations,
        all.info.elapsed_s,
        rayon::current_num_threads(),
        all.info.resets
    );
    let same = all.solution.position.iter().map(|v| v.to_bits()).eq(one
        .solution
        .position
        .iter()
        .map(|v| v.to_bits()));
    println!("one thread gives the same position to the bit: {same}");
    if !(all.solution.fitness.cost < 1e-4
        && (x[0] - 1.0).abs() < 0.02
        && (x[1] - 1.0).abs() < 0.04
        && same)
    {
        eprintln!("the known answer was not reached");
        std::process::exit(1);
    }
}
