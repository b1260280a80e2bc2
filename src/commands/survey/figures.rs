//! The survey's figures: counts, shares and spreads (p50, p95, max) over its rows, and the
//! survey as a markdown table.

use serde::Serialize;
use slew_lgl::SqpStatus;

use super::{Survey, SurveyRow, TF_WITHIN};

/// p50, p95 and max of a figure over the survey.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Spread {
    /// Median (nearest rank).
    pub p50: f64,
    /// 95th percentile (nearest rank).
    pub p95: f64,
    /// Largest.
    pub max: f64,
}

impl Spread {
    /// Of `values` (`None` if empty).
    pub fn of(values: &[f64]) -> Option<Self> {
        let mut v: Vec<f64> = values.to_vec();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let rank = |p: f64| v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
        Some(Self {
            p50: rank(0.5),
            p95: rank(0.95),
            max: v[v.len() - 1],
        })
    }
}

/// The survey's figures.
#[derive(Debug, Clone, Serialize)]
pub struct SurveySummary {
    /// Slews planned.
    pub slews: usize,
    /// Plans per stage-two status.
    pub statuses: std::collections::BTreeMap<String, usize>,
    /// Share of plans that converged and fly.
    pub converged_and_feasible: f64,
    /// Share of plans that are solved (converged, or at the SQP's acceptable level:
    /// `slew_lgl::SqpStatus::Acceptable`) and fly.
    pub solved_and_feasible: f64,
    /// Share of plans that fly, converged or not.
    pub feasible: f64,
    /// Plans per execution kind.
    pub executed: std::collections::BTreeMap<String, usize>,
    /// Plans kept from a start without a guess (`none`, `none, the long way`).
    pub from_no_guess: usize,
    /// Plans kept from another of stage one's routes (`guess route k`).
    pub from_other_route: usize,
    /// Wall time of stage one, seconds.
    pub stage_one_s: Option<Spread>,
    /// Wall time of stage two, seconds.
    pub stage_two_s: Option<Spread>,
    /// Scenario file to plan, seconds.
    pub total_s: Option<Spread>,
    /// The executed plans' attitude error, degrees.
    pub attitude_error_deg: Option<Spread>,
    /// The worst cone intrusion of each plan with cones, degrees (negative: clear).
    pub worst_intrusion_deg: Option<Spread>,
    /// The same, proven at every instant of the command table's path.
    pub certified_intrusion_deg: Option<Spread>,
    /// Plans with cones whose certified intrusion exceeds 1e-4 deg, among the feasible ones.
    pub feasible_but_intruding: usize,
    /// Rows of the command tables.
    pub command_rows: Option<Spread>,
    /// `max |H + 1|` over the converged plans.
    pub max_hamiltonian_error_converged: Option<Spread>,
    /// Slews whose tf was compared with a best known (`--exhaustive`, `--reference`).
    pub compared: usize,
    /// Of those, the share whose plan is solved (converged or acceptable), flies, and is
    /// within [`TF_WITHIN`] of the best known tf (a slew no run converged on counts against
    /// it).
    pub within_best: Option<f64>,
    /// `tf / best - 1` over the compared plans that are solved and fly.
    pub tf_gap: Option<Spread>,
}

/// The figures of `rows`.
pub fn summarise(rows: &[SurveyRow]) -> SurveySummary {
    let n = rows.len().max(1) as f64;
    let mut statuses = std::collections::BTreeMap::new();
    let mut executed = std::collections::BTreeMap::new();
    for r in rows {
        *statuses.entry(r.status.clone()).or_insert(0) += 1;
        *executed.entry(r.executed.clone()).or_insert(0) += 1;
    }
    let converged = SqpStatus::Converged.name();
    let acceptable = SqpStatus::Acceptable.name();
    let compared: Vec<&SurveyRow> = rows.iter().filter(|r| r.compared).collect();
    let figure = |f: &dyn Fn(&SurveyRow) -> Option<f64>| {
        Spread::of(&rows.iter().filter_map(f).collect::<Vec<_>>())
    };
    SurveySummary {
        slews: rows.len(),
        statuses,
        converged_and_feasible: rows
            .iter()
            .filter(|r| r.feasible && r.status == converged)
            .count() as f64
            / n,
        solved_and_feasible: rows
            .iter()
            .filter(|r| r.feasible && (r.status == converged || r.status == acceptable))
            .count() as f64
            / n,
        feasible: rows.iter().filter(|r| r.feasible).count() as f64 / n,
        executed,
        from_no_guess: rows.iter().filter(|r| r.start.starts_with("none")).count(),
        from_other_route: rows
            .iter()
            .filter(|r| r.start.starts_with("guess route"))
            .count(),
        stage_one_s: figure(&|r| Some(r.stage_one_s)),
        stage_two_s: figure(&|r| Some(r.stage_two_s)),
        total_s: figure(&|r| Some(r.total_s)),
        attitude_error_deg: figure(&|r| Some(r.attitude_error_deg)),
        worst_intrusion_deg: figure(&|r| r.worst_intrusion_deg),
        certified_intrusion_deg: figure(&|r| r.certified_intrusion_deg),
        feasible_but_intruding: rows
            .iter()
            .filter(|r| {
                r.feasible
                    && r.certified_intrusion_deg
                        .is_some_and(|w| w > slew::stage_two::plan::CERTIFIED_GOAL_DEG)
            })
            .count(),
        command_rows: figure(&|r| Some(r.command_rows as f64)),
        max_hamiltonian_error_converged: figure(&|r| {
            (r.status == converged).then_some(r.max_hamiltonian_error)
        }),
        compared: compared.len(),
        within_best: (!compared.is_empty()).then(|| {
            compared
                .iter()
                .filter(|r| r.tf_gap.is_some_and(|g| g <= TF_WITHIN))
                .count() as f64
                / compared.len() as f64
        }),
        tf_gap: Spread::of(&compared.iter().filter_map(|r| r.tf_gap).collect::<Vec<_>>()),
    }
}

/// The survey as text: a row per slew, then the figures.
pub fn markdown(s: &Survey) -> String {
    use std::fmt::Write;
    let mut out = String::from(
        "| slew | angle (deg) | cones | status | feasible | start | executed | tf | \
         stage one (s) | stage two (s) | attitude error (deg) | worst intrusion (deg) | \
         max abs(H + 1) | tf / best known - 1 |\n| --- | --- | --- | --- | --- | --- | --- | --- \
         | --- | --- | --- | --- | --- | --- |\n",
    );
    for r in &s.rows {
        let _ = writeln!(
            out,
            "| {} | {:.1} | {} | {} | {} | {} | {} | {:.4} | {:.2} | {:.2} | {:.1e} | {} | {:.1e} \
             | {} |",
            r.scenario,
            r.angle_deg,
            r.cones,
            r.status,
            r.feasible,
            r.start,
            r.executed,
            r.tf,
            r.stage_one_s,
            r.stage_two_s,
            r.attitude_error_deg,
            r.worst_intrusion_deg
                .map_or("-".to_string(), |w| format!("{w:.3}")),
            r.max_hamiltonian_error,
            match (r.tf_gap, r.reference_tf) {
                (Some(gap), _) => format!("{gap:.1e}"),
                (None, Some(best)) => format!("(best {best:.4})"),
                (None, None) => "-".to_string(),
            }
        );
    }
    let m = &s.summary;
    let _ = writeln!(
        out,
        "\n{} slews (seed {}, {} threads): {:.1} % converged and feasible ({:.1} % with the \
         acceptable level), {:.1} % feasible; kept from no guess {}, from another of stage \
         one's routes {}",
        m.slews,
        s.seed,
        s.threads,
        100.0 * m.converged_and_feasible,
        100.0 * m.solved_and_feasible,
        100.0 * m.feasible,
        m.from_no_guess,
        m.from_other_route
    );
    let counts = |c: &std::collections::BTreeMap<String, usize>| {
        c.iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(out, "status: {}", counts(&m.statuses));
    let _ = writeln!(out, "executed as: {}", counts(&m.executed));
    let spread = |name: &str, v: &Option<Spread>, unit: &str| match v {
        Some(v) => format!(
            "{name}: p50 {:.3e}, p95 {:.3e}, max {:.3e}{unit}\n",
            v.p50, v.p95, v.max
        ),
        None => format!("{name}: none\n"),
    };
    out += &spread("stage one", &m.stage_one_s, " s");
    out += &spread("stage two", &m.stage_two_s, " s");
    out += &spread("scenario to plan", &m.total_s, " s");
    out += &spread("attitude error", &m.attitude_error_deg, " deg");
    out += &spread("worst cone intrusion", &m.worst_intrusion_deg, " deg");
    out += &spread(
        "worst cone intrusion, proven at every instant",
        &m.certified_intrusion_deg,
        " deg",
    );
    let _ = writeln!(
        out,
        "feasible plans entering a cone by more than 1e-4 deg somewhere: {}",
        m.feasible_but_intruding
    );
    out += &spread("command table rows", &m.command_rows, "");
    out += &spread(
        "max abs(H + 1), converged plans",
        &m.max_hamiltonian_error_converged,
        "",
    );
    if let Some(share) = m.within_best {
        let _ = writeln!(
            out,
            "tf within {} % of the best known (exhaustive run, references): {:.1} % of {} slews",
            100.0 * TF_WITHIN,
            100.0 * share,
            m.compared
        );
        out += &spread("tf / best known - 1", &m.tf_gap, "");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        let s = Spread::of(&v).unwrap();
        assert_eq!((s.p50, s.p95, s.max), (50.0, 95.0, 100.0));
        let one = Spread::of(&[3.0]).unwrap();
        assert_eq!((one.p50, one.p95, one.max), (3.0, 3.0, 3.0));
        assert!(Spread::of(&[]).is_none());
    }
}
