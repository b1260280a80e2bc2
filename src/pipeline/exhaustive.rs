//! The exhaustive run that `slew survey --exhaustive` measures the pipeline against: every
//! route stage one meets refined (up to 16, not the best `lgl.routes`: 2), the eigenaxis rotation both ways
//! round whatever the angle, no race between the starts (each runs to its end), the swarm at
//! its full size (the dissertation's 500 x 3000, not the pipeline's 100 x 1000) and a finer
//! first mesh. Much slower than the pipeline; a reference for its tf, not a way to plan.

use crate::pipeline::load::Loaded;
use crate::stage_one::Budget;
use crate::stage_two::settings::{MAX_FIRST_MESH_NODES, MAX_ROUTES};

/// Stage one's size in the exhaustive run, at least (the swarm's own default).
pub const EXHAUSTIVE_PARTICLES: usize = 500;
/// See [`EXHAUSTIVE_PARTICLES`].
pub const EXHAUSTIVE_ITERATIONS: usize = 3000;
/// The first mesh of the exhaustive run has this many more segments, and this many more nodes
/// per segment, than the scenario's (3 x 13 by default, so 4 x 15): a finer first solve reads
/// the switch structure with more resolution before the switch mesh is built.
pub const EXTRA_SEGMENTS: usize = 1;
/// See [`EXTRA_SEGMENTS`].
pub const EXTRA_NODES: usize = 2;

/// `loaded` set up for the exhaustive run, and stage one's budget for it. No deadline: the
/// refinement keeps only `lgl`'s own bound (600 s by default, `domain::DEFAULT_DEADLINE_S`).
pub fn exhaustive(loaded: &Loaded) -> (Loaded, Budget) {
    let mut run = loaded.clone();
    let lgl = &mut run.lgl;
    lgl.routes = MAX_ROUTES;
    lgl.long_way_from_deg = 0.0;
    lgl.race_ratio = None;
    lgl.deadline_s = None;
    let segments = lgl.segments + EXTRA_SEGMENTS;
    let nodes = (lgl.nodes + EXTRA_NODES).min(MAX_FIRST_MESH_NODES / segments);
    if nodes >= lgl.nodes {
        (lgl.segments, lgl.nodes) = (segments, nodes);
    }
    // `lgl.nodes_per_arc` is at most 60 (`LglSettings::validate`).
    lgl.nodes_per_arc = lgl
        .nodes_per_arc
        .max((lgl.nodes_per_arc + EXTRA_NODES).min(60));
    run.ipso.swarm.time_limit = None;
    let budget = Budget {
        particles: Some(run.ipso.swarm.particles.max(EXHAUSTIVE_PARTICLES)),
        iterations: Some(run.ipso.swarm.iterations.max(EXHAUSTIVE_ITERATIONS)),
    };
    (run, budget)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_exhaustive_run_tries_everything_and_keeps_its_settings_valid() {
        let loaded = crate::pipeline::load::load_text(
            "t.json",
            r#"{"name": "t", "inertia": [1, 1, 1], "torque_limit": 1,
                "initial": {"quaternion": [0, 0, 0, 1]},
                "target": {"axis": [0, 0, 1], "angle_deg": 90},
                "sensor_axis": [1, 0, 0], "keep_out": [], "final_time": {"min": 1, "max": 5},
                "ipso": {"swarm": {"particles": 40, "iterations": 200}},
                "lgl": {"race_ratio": 2, "deadline_s": 5}}"#,
        )
        .unwrap();
        let (run, budget) = exhaustive(&loaded);
        assert_eq!(run.lgl.routes, MAX_ROUTES);
        assert_eq!(run.lgl.long_way_from_deg, 0.0);
        assert_eq!(run.lgl.race_ratio, None);
        assert_eq!(run.lgl.deadline_s, None);
        assert_eq!((run.lgl.segments, run.lgl.nodes), (4, 15));
        assert_eq!(
            run.lgl.nodes_per_arc,
            loaded.lgl.nodes_per_arc + EXTRA_NODES
        );
        assert_eq!(budget.particles, Some(500));
        assert_eq!(budget.iterations, Some(3000));
        run.lgl.validate("t.json").unwrap();
        // A mesh already at the bound is not made coarser to add a segment.
        let mut big = loaded.clone();
        (big.lgl.segments, big.lgl.nodes) = (2, 200);
        let (run, _) = exhaustive(&big);
        assert_eq!((run.lgl.segments, run.lgl.nodes), (2, 200));
        run.lgl.validate("t.json").unwrap();
    }
}
