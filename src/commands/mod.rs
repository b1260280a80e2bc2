//! The subcommands. Each reads its scenario through `slew::pipeline::load`, runs the library's stages and
//! writes through `report`; [`args`] holds the command line's grammar.

pub mod args;
pub mod bench;
pub mod corpus;
pub mod diff;
pub mod export;
pub mod pipeline;
pub mod pso;
pub mod refine;
pub mod roll_scan;
pub mod stats;
pub mod survey;
pub mod table;
pub mod verify;

use clap::Parser;

use slew::domain::error::Result;

use args::{Cli, Command};

/// Parses the command line and runs it.
pub fn run() -> Result<()> {
    match Cli::parse().command {
        Command::Pso {
            scenario,
            swarm,
            seed,
            out,
            deadline,
            quiet,
        } => pso::run(&scenario, &swarm, seed, deadline, out.as_deref(), quiet),
        Command::Refine {
            scenario,
            guess,
            long_way,
            nodes,
            segments,
            out,
            deadline,
            verbose,
            quiet,
        } => refine::run(&refine::RefineArgs {
            scenario: &scenario,
            guess: guess.as_deref(),
            long_way,
            nodes,
            segments,
            out: out.as_deref(),
            deadline,
            verbose,
            quiet,
        }),
        Command::Pipeline {
            scenarios,
            seed,
            out_dir,
            budget,
            deadline,
        } => {
            let files = pipeline::scenario_files(&scenarios)?;
            let rows = pipeline::run(&files, seed, budget.checked()?, deadline, &out_dir)?;
            out!("{}", pipeline::summary_markdown(&rows));
            Ok(())
        }
        Command::Diff {
            scenario,
            seed,
            seeds,
            out_dir,
            budget,
            deadline,
        } => diff::command(
            &scenario,
            seed,
            seeds.as_deref(),
            &out_dir,
            budget.checked()?,
            deadline,
        ),
        Command::Verify { file, tolerance } => verify::run(&file, tolerance),
        Command::Stats(a) => stats::command(&a),
        Command::Corpus {
            count,
            seed,
            out,
            mission,
        } => corpus::run(count, seed, &out, mission),
        Command::RollScan {
            scenario,
            step_deg,
            out,
        } => roll_scan::run(&scenario, step_deg, out.as_deref()).map(|_| ()),
        Command::Export {
            plan,
            rate,
            format,
            out,
        } => export::run(&plan, rate, format, out.as_deref()),
        Command::Table {
            catalogue,
            pairs,
            shard,
            out,
            seed,
            budget,
            deadline,
            quiet,
        } => table::run(&table::TableArgs {
            catalogue: &catalogue,
            pairs: pairs.as_deref(),
            shard: shard.as_deref(),
            out: out.as_deref(),
            seed,
            budget: budget.checked()?,
            deadline,
            quiet,
        }),
        Command::Survey {
            scenarios,
            seed,
            budget,
            deadline,
            exhaustive,
            reference,
            out,
        } => {
            let survey = survey::run(
                &scenarios,
                seed,
                budget.checked()?,
                deadline,
                &survey::Comparison {
                    exhaustive,
                    references: reference,
                },
                out.as_deref(),
            )?;
            out!("{}", survey::markdown(&survey));
            Ok(())
        }
        Command::Defaults => {
            let defaults = serde_json::json!({
                "ipso": slew::stage_one::IpsoSettings::default(),
                "lgl": slew::stage_two::LglSettings::default(),
            });
            let text = serde_json::to_string_pretty(&defaults)
                .map_err(|e| slew::SlewError::Bug(format!("cannot print the defaults: {e}")))?;
            outln!("{text}");
            Ok(())
        }
        Command::Bench {
            scenario,
            seconds,
            kernel_only,
        } => {
            bench::run(&scenario, seconds, !kernel_only)?;
            if !kernel_only {
                outln!();
                bench::stage_two()?;
            }
            Ok(())
        }
    }
}
