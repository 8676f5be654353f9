//! The per-step turn commands of one trained maze policy on the test mazes: how often
//! its command leaves the symmetric clip, and where each episode ends.
//!
//! `cargo run --release --example commands -- SCENARIO CHECKPOINT [greedy]`
//! (`greedy`: the mean command once per maze instead of the scenario's evaluation).

use amr::env::maze::MazeSets;
use amr::kinds::maze::evaluate::evaluate;
use amr::scenario::{EnvConfig, EvalActions};
use amr::train::checkpoint::Checkpoint;
use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(scenario), Some(checkpoint)) = (args.first(), args.get(1)) else {
        eprintln!("usage: commands SCENARIO CHECKPOINT [greedy]");
        return ExitCode::FAILURE;
    };
    match run(
        scenario,
        checkpoint,
        args.get(2).is_some_and(|a| a == "greedy"),
    ) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(scenario: &str, checkpoint: &str, greedy: bool) -> amr::Result<()> {
    let mut s = amr::scenario::load(Path::new(scenario))?;
    let c = Checkpoint::load(Path::new(checkpoint))?;
    if greedy {
        s.evaluate.actions = EvalActions::Greedy;
        s.evaluate.samples = 1;
    }
    let EnvConfig::Maze(cfg) = s.env.clone() else {
        return Err(amr::Error::Usage(format!(
            "{scenario} is not a maze scenario"
        )));
    };
    let arch = amr::kinds::maze::architecture(&s, &cfg);
    let sets = MazeSets::new(&cfg);
    let Some(suite) = s.suites.iter().find(|x| x.name == "testing") else {
        return Err(amr::Error::Usage(format!(
            "{scenario} has no `testing` suite"
        )));
    };
    let run = evaluate(
        &s,
        &cfg,
        suite,
        sets.get(suite.mazes),
        &arch,
        &c.params,
        0,
        c.seed,
    );
    let limit = cfg.robot.command_limit;
    for (i, e) in run.episodes.iter().enumerate() {
        let end = e.path.last().copied().unwrap_or_default();
        println!(
            "episode {i:2}: cost {:.2}, success {}, contact {}, ends at ({:.2}, {:.2}), lowest command {:.1}",
            e.cost,
            e.success,
            e.collided,
            end[0],
            end[1],
            e.commands.iter().copied().fold(f64::INFINITY, f64::min)
        );
    }
    let all: Vec<f64> = run
        .episodes
        .iter()
        .flat_map(|e| e.commands.iter().copied())
        .collect();
    let below = all.iter().filter(|&&u| u < -limit).count();
    let lowest = all.iter().copied().fold(f64::INFINITY, f64::min);
    println!(
        "{} steps: {below} with a command below -{limit}, lowest {lowest:.1}",
        all.len()
    );
    Ok(())
}
