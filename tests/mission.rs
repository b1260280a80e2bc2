//! The mission constraints of `fixtures/mission` through the real binary, each checked by an
//! integration written here, independent of the program's: several sensors with their own
//! cones, and a keep-in cone on another body axis.

mod common;
use common::*;

use serde_json::Value;

type V3 = [f64; 3];
type Q = [f64; 4];

/// `q (x) v (x) q*` for a unit quaternion, scalar last (the scenario format's convention).
fn rotate(q: &Q, v: &V3) -> V3 {
    let (x, y, z, w) = (q[0], q[1], q[2], q[3]);
    let m = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    [0, 1, 2].map(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

fn angle_deg(a: &V3, b: &V3) -> f64 {
    let n = |v: &V3| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let c = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (n(a) * n(b));
    c.clamp(-1.0, 1.0).acos().to_degrees()
}

fn v3(v: &Value) -> V3 {
    let n = numbers(v);
    [n[0], n[1], n[2]]
}

/// `[w, q]' ` of a rigid body: Euler's equations and `q' = 1/2 q (x) [w, 0]`.
fn derivative(inertia: &V3, x: &[f64; 7], u: &V3) -> [f64; 7] {
    let (w, q) = ([x[0], x[1], x[2]], [x[3], x[4], x[5], x[6]]);
    let h = [inertia[0] * w[0], inertia[1] * w[1], inertia[2] * w[2]];
    let wxh = [
        w[1] * h[2] - w[2] * h[1],
        w[2] * h[0] - w[0] * h[2],
        w[0] * h[1] - w[1] * h[0],
    ];
    let dq = [
        0.5 * (q[3] * w[0] + q[1] * w[2] - q[2] * w[1]),
        0.5 * (q[3] * w[1] + q[2] * w[0] - q[0] * w[2]),
        0.5 * (q[3] * w[2] + q[0] * w[1] - q[1] * w[0]),
        -0.5 * (q[0] * w[0] + q[1] * w[1] + q[2] * w[2]),
    ];
    [
        (u[0] - wxh[0]) / inertia[0],
        (u[1] - wxh[1]) / inertia[1],
        (u[2] - wxh[2]) / inertia[2],
        dq[0],
        dq[1],
        dq[2],
        dq[3],
    ]
}

/// Flies a plan's command table (torque linear between breakpoints) by RK4 with at least
/// `steps` steps, split at the breakpoints, from the scenario's initial state; the attitude
/// after every step.
fn fly(plan: &Value, steps: usize) -> Vec<Q> {
    fly_states(plan, steps).iter().map(attitude).collect()
}

/// The unit attitude of a state `[w, q]`.
fn attitude(x: &[f64; 7]) -> Q {
    let n = (x[3] * x[3] + x[4] * x[4] + x[5] * x[5] + x[6] * x[6]).sqrt();
    [x[3] / n, x[4] / n, x[5] / n, x[6] / n]
}

/// The same, every state `[w, q]`.
fn fly_states(plan: &Value, steps: usize) -> Vec<[f64; 7]> {
    fly_timed(plan, steps).into_iter().map(|(_, x)| x).collect()
}

/// The same, every state `[w, q]` with its time.
fn fly_timed(plan: &Value, steps: usize) -> Vec<(f64, [f64; 7])> {
    let scenario = &plan["scenario"];
    let inertia = v3(&scenario["inertia"]);
    let t = numbers(&plan["command"]["t"]);
    let u: Vec<V3> = plan["command"]["torque"]
        .as_array()
        .unwrap()
        .iter()
        .map(v3)
        .collect();
    let q0 = numbers(&scenario["initial"]["quaternion"]);
    let w0 = match scenario["initial"].get("rates") {
        Some(w) => v3(w),
        None => [0.0; 3],
    };
    let mut x = [w0[0], w0[1], w0[2], q0[0], q0[1], q0[2], q0[3]];
    let h_max = t[t.len() - 1] / steps as f64;
    let mut out = vec![(0.0, x)];
    for k in 0..t.len() - 1 {
        let (a, b) = (t[k], t[k + 1]);
        if b <= a {
            continue; // a jump
        }
        let at = |s: f64| -> V3 {
            let f = (s - a) / (b - a);
            [0, 1, 2].map(|i| u[k][i] + f * (u[k + 1][i] - u[k][i]))
        };
        let n = ((b - a) / h_max).ceil() as usize;
        let h = (b - a) / n as f64;
        for j in 0..n {
            let s = a + j as f64 * h;
            let add = |x: &[f64; 7], d: &[f64; 7], c: f64| std::array::from_fn(|i| x[i] + c * d[i]);
            let k1 = derivative(&inertia, &x, &at(s));
            let k2 = derivative(&inertia, &add(&x, &k1, h / 2.0), &at(s + h / 2.0));
            let k3 = derivative(&inertia, &add(&x, &k2, h / 2.0), &at(s + h / 2.0));
            let k4 = derivative(&inertia, &add(&x, &k3, h), &at(s + h));
            x = std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]));
            out.push((s + h, x));
        }
    }
    out
}

/// Plans `names` (from `fixtures/mission`) with `slew pipeline`; their plan files.
fn plans(test: &str, names: &[&str]) -> Vec<Value> {
    let out = scratch(test);
    let mut args = vec!["pipeline".to_string()];
    args.extend(names.iter().map(|n| format!("fixtures/mission/{n}.json")));
    args.extend(["--out-dir".into(), out.to_str().unwrap().into()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = run(&args);
    assert!(o.status.success(), "{:?}", text(&o));
    names
        .iter()
        .map(|n| read_json(&out.join(n).join("plan.json")))
        .collect()
}

fn tf(plan: &Value) -> f64 {
    plan["tf"].as_f64().unwrap()
}

/// The plan is converged, feasible and verified, and its certified clearance of every cone
/// is within the strict-clearance goal (1e-4 deg of intrusion at most).
fn flies(plan: &Value) {
    assert_eq!(plan["status"], "converged", "{}", plan["scenario_name"]);
    flies_solved(plan);
}

/// [`flies`], the plan converged or at the SQP's acceptable level.
fn flies_solved(plan: &Value) {
    let name = &plan["scenario_name"];
    assert!(
        plan["status"] == "converged" || plan["status"] == "acceptable",
        "{name}: {}",
        plan["status"]
    );
    assert_eq!(plan["feasible"], true, "{name}");
    assert_eq!(plan["verified"], true, "{name}");
    for c in plan["cone_clearance_certified_deg"].as_array().unwrap() {
        assert!(c["worst_deg"].as_f64().unwrap() <= 1e-4, "{name}: {c}");
    }
}

/// The smallest angle (deg) between the body `axis` and the inertial `direction` along the
/// flown attitudes, and the largest.
fn separations(flown: &[Q], axis: &V3, direction: &V3) -> (f64, f64) {
    flown
        .iter()
        .map(|q| angle_deg(&rotate(q, axis), direction))
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), a| {
            (lo.min(a), hi.max(a))
        })
}

/// The flown end attitude's angle from the scenario's target (a rotation about z here).
fn end_error_deg(flown: &[Q], plan: &Value) -> f64 {
    let target = &plan["scenario"]["target"];
    let axis = v3(&target["axis"]);
    let half = target["angle_deg"].as_f64().unwrap().to_radians() / 2.0;
    let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let qt = [
        axis[0] / n * half.sin(),
        axis[1] / n * half.sin(),
        axis[2] / n * half.sin(),
        half.cos(),
    ];
    let q = flown[flown.len() - 1];
    let d: f64 = q.iter().zip(&qt).map(|(a, b)| a * b).sum();
    2.0 * d.abs().min(1.0).acos().to_degrees()
}

/// Steps of the independent integration: the sensors move about 1e-4 rad per step, so the
/// sampled separation is within about 0.01 deg of the true one between steps; RK4's own error
/// at this step is far smaller.
const STEPS: usize = 20_000;

/// What the independent check allows below a cone's edge (degrees): the sampling above plus
/// the program's strict-clearance goal.
const SAMPLED_TOLERANCE_DEG: f64 = 0.01;

#[test]
fn a_star_trackers_cone_is_kept_beside_the_telescopes_and_costs_time() {
    let p = plans(
        "two-sensors",
        &["two_sensors", "two_sensors_no_tracker_cone"],
    );
    let (both, telescope_only) = (&p[0], &p[1]);
    flies(both);
    flies(telescope_only);
    let sensors = &both["scenario"]["sensors"];
    let sun = v3(&sensors[0]["keep_out"][0]["direction"]);
    for plan in [both, telescope_only] {
        let flown = fly(plan, STEPS);
        assert!(
            end_error_deg(&flown, plan) < 0.01,
            "{}",
            plan["scenario_name"]
        );
        let (telescope, _) = separations(&flown, &v3(&sensors[0]["axis"]), &sun);
        assert!(telescope >= 45.0 - SAMPLED_TOLERANCE_DEG, "{telescope}");
    }
    // The tracker keeps its 30 deg where its cone is set, and rides its edge (active)...
    let flown = fly(both, STEPS);
    let (tracker, _) = separations(&flown, &v3(&sensors[1]["axis"]), &sun);
    assert!(tracker >= 30.0 - SAMPLED_TOLERANCE_DEG, "{tracker}");
    assert!(tracker < 30.05, "the tracker's cone is touched: {tracker}");
    // ... which costs time: without it the slew is faster (8 % when measured), and its
    // tracker passes inside 30 deg.
    assert!(
        tf(telescope_only) < tf(both) * 0.99,
        "{} vs {}",
        tf(telescope_only),
        tf(both)
    );
    let flown = fly(telescope_only, STEPS);
    let (free_tracker, _) = separations(&flown, &v3(&sensors[1]["axis"]), &sun);
    assert!(free_tracker < 30.0, "{free_tracker}");
    // Both cones are reported, each under its sensor's name.
    let names: Vec<&str> = both["cone_clearance_certified_deg"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["telescope: sun", "tracker: sun"]);
}

#[test]
fn a_keep_in_cone_holds_an_antenna_towards_the_earth_at_a_cost() {
    let p = plans("keep-in", &["keep_in_antenna", "keep_in_antenna_free"]);
    let (kept, free) = (&p[0], &p[1]);
    flies(kept);
    flies(free);
    let keep_in = &kept["scenario"]["keep_in"][0];
    let (axis, earth) = (v3(&keep_in["axis"]), v3(&keep_in["direction"]));
    let flown = fly(kept, STEPS);
    assert!(end_error_deg(&flown, kept) < 0.01);
    let (_, farthest) = separations(&flown, &axis, &earth);
    assert!(farthest <= 70.0 + SAMPLED_TOLERANCE_DEG, "{farthest}");
    assert!(farthest > 69.95, "the keep-in cone is touched: {farthest}");
    // Without it the fastest slew swings the antenna outside the 70 deg cone and is faster
    // (0.14 % when measured: the body has many near-optimal paths, and few of them keep the
    // antenna inside). How far outside depends on which of the free problem's equally fast
    // paths the start leads to: past 90 deg from a 500 x 3000 guess, 75.4 deg from the
    // pipeline's 100 x 1000 one, tf equal to 1e-6.
    let flown = fly(free, STEPS);
    assert!(end_error_deg(&flown, free) < 0.01);
    let (_, free_farthest) = separations(&flown, &axis, &earth);
    assert!(free_farthest > 72.0, "{free_farthest}");
    assert!(
        tf(free) < tf(kept) * (1.0 - 5e-4),
        "{} vs {}",
        tf(free),
        tf(kept)
    );
    let clearance = &kept["cone_clearance_certified_deg"][0];
    assert_eq!(clearance["name"], "antenna to earth");
}

#[test]
fn a_binding_rate_limit_coasts_between_the_geodesic_and_the_eigenaxis_times() {
    let p = plans(
        "rate-limit",
        &[
            "rate_limited",
            "rate_limited_oblique",
            "rate_limited_asymmetric",
        ],
    );
    let plan = &p[0];
    flies(plan);
    // 90 deg about the principal z axis: I = 150, u_max = 1, w_max = 2 deg/s.
    let (theta, inertia, torque) = (std::f64::consts::FRAC_PI_2, 150.0, 1.0);
    let w_max = plan["scenario"]["rate_limit"].as_f64().unwrap();
    let geodesic = theta / w_max;
    let eigenaxis = geodesic + w_max * inertia / torque;
    // The eigenaxis bang-coast-bang is a stationary point of the transcription (x and y torques
    // zero by symmetry), and the plan found it: ramps of 5.2359878 s and tf above the bound by
    // 2e-7 of it (the SQP's end-condition tolerance), within the 1e-6 allowed here.
    assert!(
        tf(plan) >= geodesic && tf(plan) <= eigenaxis * (1.0 + 1e-6),
        "{} not in [{geodesic}, {eigenaxis}]",
        tf(plan)
    );
    keeps_the_limit(plan, w_max);
    // It coasts at the limit between the bang arcs (each w_max I / u_max = 5.2 s of about 50),
    // with the Hamiltonian flat at -1 there (every node from 5 % past the first arc's end to 5 %
    // before the last one's start).
    let t = numbers(&plan["t"]);
    let h = numbers(&plan["hamiltonian"]);
    let mut coast = 0;
    for (k, x) in plan["rates"].as_array().unwrap().iter().enumerate() {
        let ramp = 1.05 * w_max * inertia / torque;
        if t[k] < ramp || t[k] > tf(plan) - ramp {
            continue;
        }
        coast += 1;
        let w = v3(x);
        let norm = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        assert!((norm / w_max - 1.0).abs() < 1e-3, "t {}: {norm}", t[k]);
        assert!((h[k] + 1.0).abs() < 0.01, "t {}: H = {}", t[k], h[k]);
    }
    assert!(coast >= 5, "{coast} nodes on the coast");

    // A sphere turned about its body diagonal: no gyroscopic torque, so the optimum is the
    // eigenaxis bang-coast-bang, the diagonal's full-torque acceleration sqrt(3) / I, with
    // zero torque on the coast (flown as such, not as a switch list at full torque).
    let oblique = &p[1];
    flies(oblique);
    let alpha = 3f64.sqrt() / inertia;
    let exact = geodesic + w_max / alpha;
    assert!(
        (tf(oblique) / exact - 1.0).abs() < 1e-6,
        "{} vs {exact}",
        tf(oblique)
    );
    keeps_the_limit(oblique, w_max);

    // An asymmetric body turned 60 deg about an oblique axis (no closed form): the coast steers
    // the rate along the limit against the gyroscopic torque. Above the geodesic bound, below
    // the eigenaxis formula phi / w + w / alpha (alpha = 0.006 rad/s^2, the third axis's; 44.36
    // s; measured 43.23 s converged, 42.70 s at the SQP's acceptable level, kept as 1.2 %
    // faster), the limit binding on most of the slew.
    let general = &p[2];
    flies_solved(general);
    let w_max = general["scenario"]["rate_limit"].as_f64().unwrap();
    let theta = 60f64.to_radians();
    let alpha = 1.0 / (250.0 * 2.0 / 3.0);
    let (geodesic, formula) = (theta / w_max, theta / w_max + w_max / alpha);
    assert!(
        tf(general) >= geodesic && tf(general) <= formula,
        "{} not in [{geodesic}, {formula}]",
        tf(general)
    );
    keeps_the_limit(general, w_max);
    let flown = fly_timed(general, STEPS);
    let near_limit: f64 = flown
        .windows(2)
        .filter(|p| rate_norm(&p[1].1) >= 0.98 * w_max)
        .map(|p| p[1].0 - p[0].0)
        .sum();
    assert!(
        near_limit >= 0.5 * tf(general),
        "{near_limit} s of {} near the limit",
        tf(general)
    );
}

/// The body rate's norm of a state `[w, q]`.
fn rate_norm(x: &[f64; 7]) -> f64 {
    (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
}

/// The plan's command table, flown here, keeps the norm rate limit `w_max` (to the plan's
/// stated 1e-3 share, which must agree with the flown peak) and reaches the target.
fn keeps_the_limit(plan: &Value, w_max: f64) {
    let flown = fly_states(plan, STEPS);
    let peak = flown.iter().map(rate_norm).fold(0.0, f64::max);
    assert!(peak <= w_max * (1.0 + 1e-3), "{peak} vs {w_max}");
    let attitudes: Vec<Q> = flown.iter().map(attitude).collect();
    assert!(end_error_deg(&attitudes, plan) < 0.01);
    let usage = plan["rate_limit_usage"].as_f64().unwrap();
    assert!(
        usage <= 1.0 + 1e-3 && (usage - peak / w_max).abs() < 1e-3,
        "{usage}"
    );
}

#[test]
fn moving_end_states_are_planned_and_their_tables_fly_to_the_target_state() {
    // Tumbling at 2 deg/s about [1, 1, 1] / sqrt 3, brought to rest 60 deg away; and from rest
    // to a target turning at 1 deg/s about z. The pipeline plans both with the direct swarm
    // (`stage_one::method_for`), stage two imposes both end states exactly.
    let p = plans("moving", &["tumbling_start", "target_rate"]);
    for plan in &p {
        flies(plan);
        let name = &plan["scenario_name"];
        let flown = fly_states(plan, STEPS);
        let end = flown[flown.len() - 1];
        assert!(end_error_deg(&[attitude(&end)], plan) < 0.01, "{name}");
        let target = match plan["scenario"]["target"].get("rates") {
            Some(w) => v3(w),
            None => [0.0; 3],
        };
        // 1e-4 rad/s: the command table's rate tolerance (1e-4 normalised, the time unit
        // here being sqrt(150 / 1) = 12 s, so tighter still in rad/s).
        for i in 0..3 {
            assert!(
                (end[i] - target[i]).abs() < 1e-4,
                "{name}: w{i} {} vs {}",
                end[i],
                target[i]
            );
        }
    }
    // The tumbling start: the plan's first rates are the tumble, not rest.
    let w0 = v3(&p[0]["rates"][0]);
    assert!(
        (w0[0] - 2f64.to_radians() / 3f64.sqrt()).abs() < 1e-9,
        "{w0:?}"
    );
}

#[test]
fn a_roll_free_target_chooses_the_roll_no_fixed_roll_beats() {
    // A symmetric body (I1 = I2) whose telescope is its symmetry axis, pointed 100 deg away
    // with the roll free.
    let plan = &plans("roll_free", &["roll_free"])[0];
    flies(plan);
    let roll = &plan["roll"];
    let direction = v3(&roll["direction"]);
    let axis = [0.0, 0.0, 1.0];
    // The flown table ends with the telescope on the direction, at rest, at the roll the
    // plan states.
    let states = fly_states(plan, STEPS);
    let end = states[states.len() - 1];
    let q = attitude(&end);
    assert!(angle_deg(&rotate(&q, &axis), &direction) < 0.01, "{roll}");
    assert!(end[..3].iter().all(|w| w.abs() < 1e-4), "{end:?}");
    let stated: Vec<f64> = numbers(&roll["target_quaternion"]);
    let d: f64 = q.iter().zip(&stated).map(|(a, b)| a * b).sum();
    assert!(2.0 * d.abs().min(1.0).acos().to_degrees() < 0.01, "{roll}");
    assert!(
        angle_deg(
            &rotate(&[stated[0], stated[1], stated[2], stated[3]], &axis),
            &direction
        ) < 1e-6
    );
    // The transversality condition holds at the chosen roll.
    assert!(roll["transversality"].as_f64().unwrap() < 1e-2, "{roll}");

    // Every fixed roll, every 5 deg, planned as a fixed target: none is faster, and the roll
    // chosen is within the scan's spacing of one tied for best.
    let scan = scratch("roll_free_scan");
    let out = scan.join("scan.json");
    let o = run(&[
        "roll-scan",
        "fixtures/mission/roll_free.json",
        "--step-deg",
        "5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    let scan = read_json(&out);
    let free_tf = scan["roll_free"]["tf"].as_f64().unwrap();
    let fixed = scan["fixed"].as_array().unwrap();
    assert_eq!(fixed.len(), 72);
    let good = |r: &Value| r["status"] == "converged" && r["feasible"] == true;
    assert!(fixed.iter().filter(|r| good(r)).count() >= 60, "{scan}");
    for r in fixed.iter().filter(|r| good(r)) {
        assert!(
            r["tf"].as_f64().unwrap() >= free_tf - 1e-6,
            "{r} vs {free_tf}"
        );
    }
    assert!(
        scan["roll_difference_deg"].as_f64().unwrap().abs() <= 5.0,
        "{scan}"
    );
    // An independent check of the scan itself: the body, its sensor and the two directions
    // are symmetric under the reflection x -> -x, which takes roll phi to -phi. To 1e-4: a
    // mirror pair's meshes need not mirror each other (each solve finds its own switches),
    // and a plan not flown as switches keeps the collocation's error in tf (3e-5 seen).
    let tf_at = |roll: f64| {
        fixed
            .iter()
            .find(|r| (r["roll_deg"].as_f64().unwrap() - roll).abs() < 1e-9 && good(r))
            .map(|r| r["tf"].as_f64().unwrap())
    };
    let mut pairs = 0;
    for k in 1..36 {
        let roll = 5.0 * k as f64;
        if let (Some(a), Some(b)) = (tf_at(roll), tf_at(-roll)) {
            assert!((a - b).abs() < 1e-4 * a, "roll {roll}: {a} vs {b}");
            pairs += 1;
        }
    }
    assert!(pairs >= 30, "{pairs}");
    // Roll zero (the shortest turn of the sensor) is the slowest of its neighbours here: the
    // free roll saves more than 10 % on it.
    assert!(
        scan["saved_against_roll_zero"].as_f64().unwrap() > 0.1 * free_tf,
        "{scan}"
    );
}

/// One fixture of each kind of mission constraint: several sensors, a keep-in cone, a rate
/// limit on a general slew, a moving end state, a roll-free target.
const ONE_OF_EACH_KIND: [&str; 5] = [
    "two_sensors",
    "keep_in_antenna",
    "rate_limited_asymmetric",
    "tumbling_start",
    "roll_free",
];

#[test]
fn every_kind_of_constraint_goes_through_diff_and_survey() {
    // `slew diff` (F from no guess, G from the swarm's guess, with the on-board 300
    // iterations): both plans written and reported with their status, and the better one
    // converged and flying (from no guess two_sensors ends infeasible on a route through the
    // tracker's cone, and from the short swarm's guess keep_in_antenna ends max_iterations:
    // measured, said in diff.md, not hidden).
    let out = scratch("diff-survey");
    for kind in ONE_OF_EACH_KIND {
        let dir = out.join(kind);
        let file = format!("fixtures/mission/{kind}.json");
        let args = [
            "diff",
            file.as_str(),
            "--iterations",
            "300",
            "--out-dir",
            dir.to_str().unwrap(),
        ];
        let o = run(&args);
        assert!(o.status.success(), "{kind}: {:?}", text(&o));
        let diff = read_json(&dir.join("diff.json"));
        let plans = [
            read_json(&dir.join("plan_f.json")),
            read_json(&dir.join("plan_g.json")),
        ];
        for (side, plan) in ["f", "g"].iter().zip(&plans) {
            assert_eq!(diff[side]["status"], plan["status"], "{kind} {side}");
        }
        // Solved: rate_limited_asymmetric's F and G end at the acceptable level (42.70 and
        // 42.83 s, where both converged at 43.23 s before the level was kept).
        let flying = plans.iter().filter(|p| {
            let solved = p["status"] == "converged" || p["status"] == "acceptable";
            solved && p["feasible"] == true && p["verified"] == true
        });
        let best = flying.min_by(|a, b| tf(a).total_cmp(&tf(b)));
        assert!(best.is_some(), "{kind}: neither F nor G flies");
    }
    // `slew survey`, the pipeline's several starts: every one solved, feasible, verified
    // (rate_limited_asymmetric is kept at the acceptable level: 42.70 s against the converged
    // 43.23 s).
    let files: Vec<String> = ONE_OF_EACH_KIND
        .iter()
        .map(|k| format!("fixtures/mission/{k}.json"))
        .collect();
    let survey = out.join("survey.json");
    let mut args: Vec<&str> = vec!["survey", "--iterations", "300"];
    args.extend(files.iter().map(String::as_str));
    args.extend(["--out", survey.to_str().unwrap()]);
    let o = run(&args);
    assert!(o.status.success(), "{:?}", text(&o));
    let rows = read_json(&survey)["rows"].as_array().unwrap().clone();
    assert_eq!(rows.len(), ONE_OF_EACH_KIND.len());
    for r in &rows {
        let solved = r["status"] == "converged" || r["status"] == "acceptable";
        assert!(
            solved && r["feasible"] == true && r["verified"] == true,
            "{} {} feasible {}",
            r["scenario"],
            r["status"],
            r["feasible"]
        );
    }
}
