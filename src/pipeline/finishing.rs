//! Stage two's explored starts finished in turn, the most promising first, and the same
//! finishes begun early, while other starts are still exploring, so that an idle core is not
//! left idle. The plan kept is the same bit for bit as finishing strictly one at a time.
//!
//! The rule of turns ([`in_turn`]): the explored starts are ordered solved before not, then
//! the shortest final time (ties to the earlier start), a converged one's ranked 0.1 % shorter
//! as `kept_index` prefers it ([`ranked_tf`]). Tightening the cones and the
//! strict-clearance passes only make a plan slower, so once a finished plan is solved and
//! feasible, a later start in that order whose explored time is no shorter cannot beat it and
//! is left unfinished. No start's fate depends on another's timing.
//!
//! Why begin early: finishing one start after another left one of the two cores idle for the
//! whole of the finishing, while a start still exploring kept the other busy before it.
//! Whole corpus at commit c41e29f: 1020 s of the 2410 s of stage two went to finishing 68
//! starts whose plans were then not kept, one after another (docs/survey.md, "Finishing
//! while others explore").
//!
//! Why it cannot change the plan kept: a finish is a function of its explored start alone
//! (no other start's state enters it; the wall-clock deadline aside, `lgl.deadline_s`, 600 s
//! by default, which no corpus slew comes near), so a finish begun early ends where a finish begun late
//! would. One begun early is stopped only once it is certain the rule of turns would leave
//! it ([`Board::left`]): some start before it in the order has a finished plan, solved and
//! feasible, no slower than its explored time. Whether the rule keeps that plan or leaves it,
//! the rule's bar is then at or below this start's explored time by its turn: a plan finished
//! in turn sets the bar to at most its final time, and a start left in turn was left by a bar
//! already at most its own explored time, which is at most this start's (it is before it in
//! the order); the bar only falls. So it holds whatever the starts still exploring bring,
//! and whether a finish ends faster or slower than its exploration. A start that
//! is not solved after exploring is finished only in turn, at the end, where the rule needs
//! it (such starts are the slow ones, and seldom kept).

use std::sync::Mutex;

use crate::domain::error::{Result, SlewError};
use crate::domain::units::NormalisedSlew;
use crate::stage_two::plan::CONVERGED_PREFERRED_WITHIN;
use crate::stage_two::{finish, Explored, LglSettings, Plan};
use slew_lgl::{Control, IterationLog, SqpStatus};

/// What became of one start: finished into a plan, or left after its first solves.
pub enum Outcome {
    /// Finished: its plan.
    Finished(Box<Plan>),
    /// Left: how its exploration ended.
    Explored {
        /// The best solve's status.
        status: SqpStatus,
        /// Its final time, in the scenario's time unit.
        tf: f64,
        /// Wall time of the exploration, seconds.
        elapsed_s: f64,
        /// SQP iterations of the exploration.
        iterations: usize,
    },
}

/// The final time by which starts and plans are ranked in turn: a converged one's divided by
/// `1 + CONVERGED_PREFERRED_WITHIN`, so that the rule of turns prefers as `kept_index` does
/// (the fastest plan kept, but a converged one over an acceptable one up to 0.1 % faster:
/// the plan kept is the least of these ranked times). Ranked by the plain time, corpus slew
/// 035's eigenaxis start, explored converged at the same 243.525 s as the guess's acceptable
/// plan, was left unfinished and the acceptable plan kept. The proof below holds for any
/// scalar the order and the bar share.
fn ranked_tf(tf: f64, status: SqpStatus) -> f64 {
    if status == SqpStatus::Converged {
        tf / (1.0 + CONVERGED_PREFERRED_WITHIN)
    } else {
        tf
    }
}

/// A start's place in the order of turns: solved before not, then the shortest explored
/// final time (normalised, ranked by [`ranked_tf`]), then the earlier start.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Turn {
    solved: bool,
    tf: f64,
    lane: usize,
}

impl Turn {
    fn of(explored: &Explored, lane: usize) -> Self {
        Self {
            solved: explored.solved(),
            tf: ranked_tf(explored.tf(), explored.status()),
            lane,
        }
    }

    /// The order of turns (a total order: the final times by `total_cmp`).
    fn cmp(&self, other: &Turn) -> std::cmp::Ordering {
        (!self.solved)
            .cmp(&!other.solved)
            .then(self.tf.total_cmp(&other.tf))
            .then(self.lane.cmp(&other.lane))
    }

    fn before(&self, other: &Turn) -> bool {
        self.cmp(other).is_lt()
    }

    /// The rule of turns: a start is left once a finished plan before it is solved and
    /// feasible at `flew_tf` (normalised) and the start is not solved or no faster.
    fn left_by(&self, flew_tf: f64) -> bool {
        !self.solved || self.tf >= flew_tf
    }
}

/// The explored starts' turns and finished plans so far, shared by their threads.
#[derive(Default)]
pub struct Board {
    lanes: Mutex<Vec<BoardLane>>,
}

#[derive(Default, Clone, Copy)]
struct BoardLane {
    turn: Option<Turn>,
    /// The finished plan was solved and feasible, at this final time (normalised).
    flew_tf: Option<f64>,
}

impl Board {
    /// A board for `lanes` starts, none explored yet.
    pub fn new(lanes: usize) -> Self {
        Self {
            lanes: Mutex::new(vec![BoardLane::default(); lanes]),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Vec<BoardLane>> {
        // A poisoned lock means another start panicked; what it wrote is still true.
        self.lanes.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Start `lane` is certain to be left by the rule of turns: a start before it has a
    /// finished plan, solved and feasible, that it cannot beat.
    fn left(&self, lane: usize) -> bool {
        let lanes = self.lock();
        let Some(me) = lanes[lane].turn else {
            return false;
        };
        lanes.iter().any(|other| match (other.turn, other.flew_tf) {
            (Some(turn), Some(tf)) => turn.before(&me) && me.left_by(tf),
            _ => false,
        })
    }

    /// Finishes start `lane` now, unless it is not solved or already left; stopped (and its
    /// finish dropped) as soon as it is certain to be left.
    pub fn finish_early(
        &self,
        lane: usize,
        explored: Explored,
        slew: &NormalisedSlew,
        lgl: &LglSettings,
    ) -> Lane {
        let summary = Summary::of(&explored, lane, slew);
        self.lock()[lane].turn = Some(summary.turn);
        if !summary.turn.solved || self.left(lane) {
            return Lane::Explored(explored);
        }
        let mut watch = |_: &IterationLog| {
            if self.left(lane) {
                Control::Stop
            } else {
                Control::Continue
            }
        };
        let finished = finish(explored, lgl, &mut watch);
        // Left means left for good: a start before it had a plan it cannot beat, whatever
        // comes after. Not left means the watch never stopped it.
        if self.left(lane) {
            return Lane::Left(summary);
        }
        if let Ok(p) = &finished {
            if p.feasible && p.status.solved() {
                self.lock()[lane].flew_tf = Some(ranked_tf(slew.scaling.from_time(p.tf), p.status));
            }
        }
        Lane::Finished(summary, finished)
    }
}

/// An explored start's place in turn and figures, for its entry in the plan's `routes` if
/// it is left.
#[derive(Clone, Copy)]
pub struct Summary {
    turn: Turn,
    status: SqpStatus,
    /// In the scenario's time unit.
    tf: f64,
    elapsed_s: f64,
    iterations: usize,
}

impl Summary {
    fn of(explored: &Explored, lane: usize, slew: &NormalisedSlew) -> Self {
        Self {
            turn: Turn::of(explored, lane),
            status: explored.status(),
            tf: slew.scaling.to_time(explored.tf()),
            elapsed_s: explored.elapsed_s(),
            iterations: explored.iterations(),
        }
    }

    fn left(&self) -> Outcome {
        Outcome::Explored {
            status: self.status,
            tf: self.tf,
            elapsed_s: self.elapsed_s,
            iterations: self.iterations,
        }
    }
}

/// One start after its exploration (and its early finish, if it had one).
pub enum Lane {
    /// Not finished yet.
    Explored(Explored),
    /// Finished early.
    Finished(Summary, Result<Plan>),
    /// Its early finish was stopped, the rule of turns leaving it.
    Left(Summary),
}

impl Lane {
    fn summary(&self, lane: usize, slew: &NormalisedSlew) -> Summary {
        match self {
            Lane::Explored(e) => Summary::of(e, lane, slew),
            Lane::Finished(s, _) | Lane::Left(s) => *s,
        }
    }
}

/// The rule of turns applied to every start (`lanes[i]` for start `i`; an error if its
/// exploration failed): each is finished (early, or here) or left; past the deadline, a
/// start not yet finished is left once another is. Returns every start's
/// outcome, in the order of the starts (none for a start whose exploration or finish failed),
/// and the first error met in the order of turns.
pub fn in_turn(
    slew: &NormalisedSlew,
    lgl: &LglSettings,
    lanes: Vec<Result<Lane>>,
) -> (Vec<Option<Outcome>>, Option<SlewError>) {
    let mut failure = None;
    let mut slots: Vec<Option<(Summary, Lane)>> = Vec::new();
    for (i, lane) in lanes.into_iter().enumerate() {
        match lane {
            Ok(lane) => slots.push(Some((lane.summary(i, slew), lane))),
            Err(e) => {
                failure = failure.or(Some(e));
                slots.push(None);
            }
        }
    }
    let mut order: Vec<usize> = (0..slots.len()).filter(|&i| slots[i].is_some()).collect();
    order.sort_by(|&a, &b| {
        let (ta, tb) = (
            slots[a].as_ref().unwrap().0.turn,
            slots[b].as_ref().unwrap().0.turn,
        );
        ta.cmp(&tb)
    });
    let mut outcomes: Vec<Option<Outcome>> = (0..slots.len()).map(|_| None).collect();
    let mut best_done: Option<f64> = None;
    for i in order {
        let (summary, lane) = slots[i].take().expect("each start once");
        if best_done.is_some_and(|tf| summary.turn.left_by(tf)) {
            outcomes[i] = Some(summary.left());
            continue;
        }
        // Past the deadline, one finished plan is enough: every pass of a finish would end at
        // once, but choosing among its solves and certifying the choice integrates each of
        // them, about a second a start on `fixtures/infeasible/boxed_in.json` (six cones, five
        // starts): finishing them all ran the pipeline 5 s past a 60 s `--deadline`.
        let finished_any = outcomes
            .iter()
            .any(|o| matches!(o, Some(Outcome::Finished(_))));
        if let Lane::Explored(e) = &lane {
            if finished_any && e.late() {
                outcomes[i] = Some(summary.left());
                continue;
            }
        }
        let finished = match lane {
            Lane::Explored(e) => finish(e, lgl, &mut ()),
            Lane::Finished(_, finished) => finished,
            Lane::Left(_) => Err(SlewError::Bug(
                "a start stopped early as left was not left in turn".into(),
            )),
        };
        match finished {
            Ok(p) => {
                if p.feasible && p.status.solved() {
                    let tf = ranked_tf(slew.scaling.from_time(p.tf), p.status);
                    best_done = Some(best_done.map_or(tf, |b: f64| b.min(tf)));
                }
                outcomes[i] = Some(Outcome::Finished(Box::new(p)));
            }
            Err(e) => failure = failure.or(Some(e)),
        }
    }
    (outcomes, failure)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn turn(solved: bool, tf: f64, lane: usize) -> Turn {
        Turn { solved, tf, lane }
    }

    #[test]
    fn turns_go_solved_first_then_the_shortest_then_the_earlier_start() {
        assert!(turn(true, 2.0, 3).before(&turn(false, 1.0, 0)));
        assert!(turn(true, 1.0, 3).before(&turn(true, 2.0, 0)));
        assert!(turn(true, 1.0, 0).before(&turn(true, 1.0, 1)));
        assert!(!turn(true, 1.0, 1).before(&turn(true, 1.0, 1)));
        assert!(!turn(false, 1.0, 0).before(&turn(true, 5.0, 1)));
    }

    #[test]
    fn a_start_is_left_by_a_plan_it_cannot_beat() {
        assert!(turn(true, 2.0, 1).left_by(2.0));
        assert!(turn(false, 1.0, 1).left_by(2.0));
        assert!(!turn(true, 1.9, 1).left_by(2.0));
    }

    #[test]
    fn a_converged_start_within_the_preference_of_an_acceptable_plan_is_finished() {
        // `kept_index` keeps a converged plan over an acceptable one up to 0.1 % faster, so a
        // converged start explored at the acceptable plan's time (or 0.05 % slower) is not
        // left by it, and one 0.2 % slower is; between converged ones the plain times rank.
        let converged = |tf: f64, lane| turn(true, ranked_tf(tf, SqpStatus::Converged), lane);
        let acceptable = ranked_tf(2.0, SqpStatus::Acceptable);
        assert!(!converged(2.0, 1).left_by(acceptable));
        assert!(!converged(2.001, 1).left_by(acceptable));
        assert!(converged(2.004, 1).left_by(acceptable));
        assert!(converged(2.0, 1).left_by(ranked_tf(2.0, SqpStatus::Converged)));
        // An acceptable start is ranked after a converged one at the same time.
        assert!(converged(2.0, 1).before(&turn(true, acceptable, 0)));
    }

    #[test]
    fn only_a_plan_before_it_in_turn_leaves_a_start_early() {
        let board = Board::new(3);
        {
            let mut lanes = board.lock();
            lanes[0].turn = Some(turn(true, 1.5, 0));
            lanes[1].turn = Some(turn(true, 1.0, 1));
            // Lane 1 flew at 1.6, slower than lane 0's explored 1.5: lane 0 is not left.
            lanes[1].flew_tf = Some(1.6);
        }
        assert!(!board.left(0));
        // Lane 2 explored at 1.2 (after lane 1 in turn), not solved: left by lane 1's plan.
        board.lock()[2].turn = Some(turn(false, 1.2, 2));
        assert!(board.left(2));
        // A plan after lane 0 in turn does not leave it, however fast.
        board.lock()[2] = BoardLane {
            turn: Some(turn(true, 1.7, 2)),
            flew_tf: Some(1.0),
        };
        assert!(!board.left(0));
        // A plan before it, no slower than its explored time, does.
        board.lock()[1].flew_tf = Some(1.5);
        assert!(board.left(0));
    }
}
