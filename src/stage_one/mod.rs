//! Stage one as the pipeline runs it: settings, the swarm run through either adapter
//! (inverse dynamics or the direct baseline), and the measured, verified guess it produces.

pub mod direct;
pub mod fast_trig;
pub mod guess;
pub mod guess_file;
pub mod inverse;
pub mod settings;
pub mod start;

pub use settings::{Budget, IpsoSettings, Method};

use slew_swarm::{minimise, Comparison, Objective, Observer};

use crate::domain::attitude::State;
use crate::domain::error::{Result, SlewError};
use crate::domain::passage::passages;
use crate::domain::scenario::Scenario;
use crate::domain::units::{uniform_parameters, NormalisedSlew, Trajectory, Violations};
use crate::domain::verify::verify_in_u;
use crate::stage_one::direct::DirectShooting;
use crate::stage_one::guess::{ControlPoints, Guess, GuessRoute, ViolationPair};
use crate::stage_one::inverse::InverseDynamics;

/// Runs stage one on a scenario and returns the measured, verified guess.
pub fn run(
    scenario: &Scenario,
    method: Method,
    settings: &IpsoSettings,
    observer: &mut dyn Observer,
) -> Result<Guess> {
    settings.validate(&scenario.file)?;
    let slew = NormalisedSlew::new(scenario);
    match method {
        Method::Inverse => run_inverse(scenario, &slew, settings, observer),
        Method::Direct => run_direct(scenario, &slew, settings, observer),
    }
}

/// The swarm on one fitness, timed.
fn run_swarm<O: Objective>(
    scenario: &Scenario,
    fitness: &O,
    bounds: slew_swarm::Bounds,
    settings: &IpsoSettings,
    observer: &mut dyn Observer,
) -> Result<(slew_swarm::SwarmOutcome, f64)> {
    // Never unbounded: without a time limit of its own the swarm has the default deadline.
    let swarm = slew_swarm::SwarmSettings {
        time_limit: Some(
            settings
                .swarm
                .time_limit
                .unwrap_or(crate::domain::DEFAULT_DEADLINE_S),
        ),
        ..settings.swarm.clone()
    };
    let outcome = minimise(fitness, &bounds, &swarm, observer).map_err(|e| {
        SlewError::input(&scenario.file, format!("ipso.swarm.{}", e.field), e.message)
    })?;
    let elapsed = outcome.info.elapsed_s;
    Ok((outcome, elapsed))
}

/// The method the pipeline plans `scenario` with: the inverse-dynamics swarm (end conditions
/// exact, 27x the dissertation's C++ per core), its splines' end slopes set from the end rates
/// where they are not zero; the direct swarm (torques integrated forward from the initial
/// state) only where the inverse one cannot meet the end rates (a rotation too small for the
/// axis's slopes to turn them). Measured on 8 corpus slews given a tumbling start (30 % of the
/// eigenaxis peak rate, random axis) and fixtures/mission's tumbling_start and target_rate,
/// stage two refining each guess: the inverse swarm's stage one 3 to 7 times faster (2.9 to
/// 10.3 s against 13 to 31 s), its guesses refined to converged, flying plans on 7 of 8
/// against 5 of 8 (the same tf on 4, the direct guess 4 % faster on one), both fixtures to the
/// same optimum (docs/scenario-format.md, "Moving end states").
pub fn method_for(scenario: &Scenario) -> Method {
    if InverseDynamics::meets_end_rates(&NormalisedSlew::new(scenario)) {
        Method::Inverse
    } else {
        Method::Direct
    }
}

/// Whether `method` can plan `scenario`: the inverse-dynamics swarm meets end rates through
/// its splines' end slopes (`InverseDynamics::meets_end_rates`), except where the rotation is
/// too small for the axis's slopes to turn them. A queue checks this before planning any.
pub fn check_method(scenario: &Scenario, method: Method) -> Result<()> {
    if method == Method::Direct || InverseDynamics::meets_end_rates(&NormalisedSlew::new(scenario))
    {
        return Ok(());
    }
    Err(SlewError::input(
        &scenario.file,
        "target",
        format!(
            "the inverse-dynamics swarm cannot meet these end rates: the rotation ({:.3e} deg) \
             is too small for its splines' slopes to turn them (use --method direct)",
            scenario.slew_angle_deg()
        ),
    ))
}

fn run_inverse(
    scenario: &Scenario,
    slew: &NormalisedSlew,
    settings: &IpsoSettings,
    observer: &mut dyn Observer,
) -> Result<Guess> {
    check_method(scenario, Method::Inverse)?;
    let fitness = InverseDynamics::new(
        slew,
        settings.free_control_points,
        settings.samples,
        settings.penalty_weights(),
    );
    let (outcome, elapsed) = run_swarm(scenario, &fitness, fitness.bounds(), settings, observer)?;
    let best = &outcome.solution.position;
    let tf = fitness.final_time(best);
    let samples = fitness.trajectory(best, &uniform_parameters(settings.samples));
    let dense = fitness.trajectory(best, &uniform_parameters(settings.dense_samples()));
    let verification = verify_in_u(
        slew,
        tf,
        &|u| fitness.torque_at(best, u),
        fitness.breakpoints(),
        settings.verify_tolerance,
    )?;
    let scaling = slew.scaling;
    let routes = outcome
        .solution
        .classes
        .iter()
        .map(|c| {
            let [alpha, beta, theta] = fitness.all_control_points(&c.position);
            GuessRoute {
                route: fitness.route_frame().describe(&fitness.route(&c.position)),
                tf: scaling.to_time(fitness.final_time(&c.position)),
                cost: c.fitness.merit(),
                alpha,
                beta,
                theta,
            }
        })
        .collect();
    let route = fitness.route_frame().describe(&fitness.route(best));
    let [alpha, beta, theta] = fitness.all_control_points(best);
    let control_points = ControlPoints {
        axis_frame: Some(fitness.frame()),
        alpha: Some(alpha),
        beta: Some(beta),
        theta: Some(theta),
        ..ControlPoints::default()
    };
    let mut guess = assemble(
        scenario,
        slew,
        settings,
        Method::Inverse,
        &outcome,
        elapsed,
        control_points,
        samples,
        dense,
        verification,
    );
    guess.route = route;
    guess.routes = routes;
    Ok(guess)
}

fn run_direct(
    scenario: &Scenario,
    slew: &NormalisedSlew,
    settings: &IpsoSettings,
    observer: &mut dyn Observer,
) -> Result<Guess> {
    let fitness = DirectShooting::new(
        slew,
        settings.direct_control_points,
        settings.samples,
        settings.direct_steps_per_sample,
        settings.penalty_weights(),
        settings.direct_end_weight,
    );
    let (outcome, elapsed) = run_swarm(scenario, &fitness, fitness.bounds(), settings, observer)?;
    let best = &outcome.solution.position;
    let tf = fitness.final_time(best);
    let torque = |t: f64| fitness.torque_at(best, (t / tf).clamp(0.0, 1.0));
    let trajectory_at = |count: usize| -> Result<Trajectory> {
        let mut stops: Vec<f64> = uniform_parameters(count).iter().map(|u| u * tf).collect();
        let knots: Vec<f64> = fitness.breakpoints().iter().map(|u| u * tf).collect();
        stops.extend(&knots);
        stops.sort_by(f64::total_cmp);
        stops.dedup();
        let (states, _) =
            crate::domain::verify::propagate(slew, &torque, &stops, settings.verify_tolerance)?;
        let mut out = Trajectory::default();
        for (t, x) in stops.iter().zip(&states) {
            if knots.contains(t) {
                continue;
            }
            let State { rates, q: e } = State::from_slice(x);
            out.t.push(*t);
            out.quaternion.push(e);
            out.rates.push(rates);
            out.torques.push(torque(*t));
            out.sensor
                .push(crate::domain::attitude::rotate(&e, &slew.sensor_axis));
        }
        Ok(out)
    };
    let samples = trajectory_at(settings.samples)?;
    let dense = trajectory_at(settings.dense_samples())?;
    let verification = verify_in_u(
        slew,
        tf,
        &|u| fitness.torque_at(best, u),
        fitness.breakpoints(),
        settings.verify_tolerance,
    )?;
    let n = settings.direct_control_points;
    let axis = |k: usize| Some(best[k * n..(k + 1) * n].to_vec());
    let control_points = ControlPoints {
        torque_1: axis(0),
        torque_2: axis(1),
        torque_3: axis(2),
        ..ControlPoints::default()
    };
    Ok(assemble(
        scenario,
        slew,
        settings,
        Method::Direct,
        &outcome,
        elapsed,
        control_points,
        samples,
        dense,
        verification,
    ))
}

#[allow(clippy::too_many_arguments)]
fn assemble(
    scenario: &Scenario,
    slew: &NormalisedSlew,
    settings: &IpsoSettings,
    method: Method,
    outcome: &slew_swarm::SwarmOutcome,
    elapsed: f64,
    control_points: ControlPoints,
    samples: Trajectory,
    dense: Trajectory,
    verification: crate::domain::verify::Verification,
) -> Guess {
    let sample_violations = Violations::measure(&samples, slew);
    let dense_violations = Violations::measure(&dense, slew);
    let scaling = slew.scaling;
    Guess {
        stage: match method {
            Method::Inverse => "ipso",
            Method::Direct => "direct-pso",
        }
        .to_string(),
        scenario_file: scenario.file.clone(),
        scenario_name: scenario.name.clone(),
        method,
        weights: settings.weights,
        comparison: settings.swarm.comparison,
        seed: settings.swarm.seed,
        particles: settings.swarm.particles,
        iterations: settings.swarm.iterations,
        status: outcome.solution.status.name().to_string(),
        time_unit: scenario.time_unit.clone(),
        tf: scaling.to_time(samples.t.last().copied().unwrap_or(0.0)),
        cost: outcome.solution.fitness.merit(),
        feasible: sample_violations.feasible,
        feasible_dense: dense_violations.feasible,
        violations: ViolationPair {
            samples: sample_violations,
            dense: dense_violations,
        },
        passages: passages(&dense.quaternion, &slew.cones),
        route: String::new(),
        routes: Vec::new(),
        control_points,
        samples: samples.to_scenario_units(&scaling),
        history: outcome.info.history.iter().map(|f| f.merit()).collect(),
        resets: outcome.info.resets,
        verification,
        evaluations: outcome.info.evaluations,
        elapsed_s: elapsed,
        evaluations_per_s: outcome.info.evaluations as f64 / elapsed.max(1e-12),
        threads: rayon::current_num_threads(),
        scenario: scenario.raw.clone(),
    }
}

/// Evaluations per second of `objective` at `position`, over about `seconds` of wall time,
/// on the current rayon pool (the benchmark's kernel measure).
pub fn evaluation_rate<O: Objective>(objective: &O, positions: &[Vec<f64>], seconds: f64) -> f64 {
    use rayon::prelude::*;
    let start = std::time::Instant::now();
    let mut count = 0u64;
    let mut sink = 0.0;
    while start.elapsed().as_secs_f64() < seconds {
        sink += positions
            .par_chunks(8)
            .map(|chunk| {
                let mut w = objective.workspace();
                chunk
                    .iter()
                    .map(|p| objective.evaluate(p, &mut w).merit())
                    .sum::<f64>()
            })
            .sum::<f64>();
        count += positions.len() as u64;
    }
    std::hint::black_box(sink);
    count as f64 / start.elapsed().as_secs_f64()
}

/// The comparison's command-line name.
pub fn comparison_name(c: Comparison) -> &'static str {
    match c {
        Comparison::Penalty => "penalty",
        Comparison::FeasibilityFirst => "feasibility_first",
    }
}
