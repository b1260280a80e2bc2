//! `slew roll-scan`: a roll-free slew against every fixed roll. Each roll of a scan (every
//! `--step-deg` degrees about the pointed sensor's axis) is planned as a fixed target, and the
//! roll-free target as the optimiser chooses it, all by stage two from no guess (side by side,
//! rayon): the best fixed roll, the roll the optimiser chose, and the time it saves
//! (docs/scenario-format.md, "Roll-free pointing").

use rayon::prelude::*;
use serde::Serialize;

use slew::domain::error::{Result, SlewError};
use slew::stage_two::refine;

use slew::pipeline::load::load;

/// One plan of the scan.
#[derive(Debug, Clone, Serialize)]
pub struct ScanRow {
    /// The roll, degrees from the roll-zero target (`domain::roll`).
    pub roll_deg: f64,
    /// Stage two's status, or `end in a cone` where the target at this roll breaks a cone's
    /// constraint (not planned).
    pub status: String,
    /// The plan is feasible (it flies: `Plan::feasible`).
    pub feasible: bool,
    /// Its final time, scenario units (`null` where not planned).
    pub tf: Option<f64>,
}

/// The scan's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct RollScan {
    /// The scenario file.
    pub scenario: String,
    /// The scan's spacing, degrees.
    pub step_deg: f64,
    /// Every fixed roll.
    pub fixed: Vec<ScanRow>,
    /// The fastest fixed roll whose plan is converged and feasible, if any.
    pub best_fixed: Option<ScanRow>,
    /// The roll-free plan, at the roll it chose.
    pub roll_free: ScanRow,
    /// Its transversality residual (`RollReport::transversality`).
    pub transversality: f64,
    /// The best fixed roll's tf less the roll-free tf (positive: time saved).
    pub saved: Option<f64>,
    /// The chosen roll less the nearest of the fixed rolls tied for best (their tf within
    /// [`TIE_RELATIVE`] of the best: a symmetric body has mirror-image optima), degrees in
    /// (-180, 180].
    pub roll_difference_deg: Option<f64>,
    /// The roll-zero target's tf (the shortest turn of the sensor) less the roll-free tf.
    pub saved_against_roll_zero: Option<f64>,
}

/// Fixed rolls whose tf is within this relative difference of the best are tied with it: the
/// solves' own precision (converged to 1e-7 in violation) cannot order them.
pub const TIE_RELATIVE: f64 = 1e-6;

/// The largest spacing a scan takes (four rolls) and the smallest (a whole-degree scan's
/// tenth: 3600 stage-two solves).
pub const STEP_RANGE_DEG: (f64, f64) = (0.1, 90.0);

/// Scans the rolls of the scenario at `path`; prints a table, writes JSON to `out` if given.
pub fn run(path: &str, step_deg: f64, out: Option<&str>) -> Result<RollScan> {
    let loaded = load(path)?;
    let (scenario, lgl) = (&loaded.scenario, &loaded.lgl);
    let Some(free) = &scenario.roll_free else {
        return Err(SlewError::input(
            path,
            "target",
            "expected a roll-free target (`sensor` with `direction`) to scan the rolls of",
        ));
    };
    let (lo, hi) = STEP_RANGE_DEG;
    if !(step_deg >= lo && step_deg <= hi) {
        return Err(SlewError::input(
            "command line",
            "--step-deg",
            format!("expected {lo} to {hi} degrees, got {step_deg}"),
        ));
    }
    let count = (360.0 / step_deg).floor() as usize;
    let rolls: Vec<f64> = (0..count)
        .map(|k| k as f64 * step_deg)
        .map(|r| if r > 180.0 { r - 360.0 } else { r })
        .collect();
    let fixed: Vec<ScanRow> = rolls
        .par_iter()
        .map(|&roll_deg| {
            let q = free.at(roll_deg.to_radians());
            let clear = scenario
                .cones
                .iter()
                .all(|c| c.intrusion_deg(&c.pointing(&q)) <= 0.0);
            if !clear {
                return Ok(ScanRow {
                    roll_deg,
                    status: "end in a cone".into(),
                    feasible: false,
                    tf: None,
                });
            }
            let plan = refine(&scenario.with_roll(&q), None, lgl, &mut ())?;
            Ok(ScanRow {
                roll_deg,
                status: plan.status_name(),
                feasible: plan.feasible,
                tf: Some(plan.tf),
            })
        })
        .collect::<Result<_>>()?;
    let plan = refine(scenario, None, lgl, &mut ())?;
    let report = plan
        .roll
        .as_ref()
        .ok_or_else(|| SlewError::Bug("a roll-free plan without its roll".into()))?;
    let roll_free = ScanRow {
        roll_deg: report.roll_deg,
        status: plan.status_name(),
        feasible: plan.feasible,
        tf: Some(plan.tf),
    };
    let best_fixed = fixed
        .iter()
        .filter(|r| r.feasible && r.status == "converged")
        .min_by(|a, b| {
            a.tf.unwrap_or(f64::INFINITY)
                .total_cmp(&b.tf.unwrap_or(f64::INFINITY))
        })
        .cloned();
    let scan = RollScan {
        scenario: path.to_string(),
        step_deg,
        saved: best_fixed.as_ref().and_then(|b| Some(b.tf? - plan.tf)),
        roll_difference_deg: best_fixed.as_ref().and_then(|b| {
            let tied = b.tf? * (1.0 + TIE_RELATIVE);
            fixed
                .iter()
                .filter(|r| r.feasible && r.status == "converged" && r.tf <= Some(tied))
                .map(|r| wrapped(report.roll_deg - r.roll_deg))
                .min_by(|a, b| a.abs().total_cmp(&b.abs()))
        }),
        saved_against_roll_zero: fixed
            .iter()
            .find(|r| r.roll_deg == 0.0 && r.feasible)
            .and_then(|r| Some(r.tf? - plan.tf)),
        fixed,
        best_fixed,
        roll_free,
        transversality: report.transversality,
    };
    out!("{}", table(&scan, &scenario.time_unit));
    if let Some(out) = out {
        crate::report::write::write_result_atomic(out, &scan, "the roll scan")?;
        outln!("wrote {out}");
    }
    Ok(scan)
}

/// An angle in degrees wrapped into (-180, 180].
fn wrapped(d: f64) -> f64 {
    let d = d.rem_euclid(360.0);
    if d > 180.0 {
        d - 360.0
    } else {
        d
    }
}

/// The scan as a Markdown table and a closing line.
fn table(s: &RollScan, unit: &str) -> String {
    let mut out =
        format!("| roll (deg) | status | feasible | tf ({unit}) |\n| --- | --- | --- | --- |\n");
    let row = |r: &ScanRow, label: &str| {
        format!(
            "| {:.3}{label} | {} | {} | {} |\n",
            r.roll_deg,
            r.status,
            r.feasible,
            r.tf.map_or("-".into(), |t| format!("{t:.6}"))
        )
    };
    for r in &s.fixed {
        out += &row(r, "");
    }
    out += &row(&s.roll_free, " (roll free)");
    match (&s.best_fixed, s.saved, s.roll_difference_deg) {
        (Some(b), Some(saved), Some(d)) => {
            out += &format!(
                "best fixed roll {:.1} deg, tf {:.6}; roll free chose {:.3} deg ({d:+.3} deg from \
                 the nearest roll tied for best), tf {:.6}: {saved:.6} saved ({} against roll \
                 zero); transversality {:.2e}\n",
                b.roll_deg,
                b.tf.unwrap_or(f64::NAN),
                s.roll_free.roll_deg,
                s.roll_free.tf.unwrap_or(f64::NAN),
                s.saved_against_roll_zero
                    .map_or("nothing known".into(), |v| format!("{v:.6}")),
                s.transversality
            )
        }
        _ => out += "no fixed roll gave a converged, feasible plan\n",
    }
    out
}
