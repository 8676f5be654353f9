//! Start here to use a trained policy in your own code: load one of the shipped maze
//! policies (`scenarios/maze.toml`, paper config), drive it through the 20 test mazes,
//! print every episode, and log the paths to a recording of your own.
//!
//! `cargo run --release --example shipped_policy -- [pg|amr] [SEED] [OUT.rrd]`
//! (defaults: amr 0 shipped_policy.rrd), then `rerun shipped_policy.rrd`.

use amr::env::maze::MazeSets;
use amr::kinds::maze::{architecture, evaluate::evaluate, training_key};
use amr::scenario::{EnvConfig, Method};
use amr::train::checkpoint::{self, Checkpoint};
use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let method = match args.first().map(String::as_str) {
        None | Some("amr") => Method::Amr,
        Some("pg") => Method::Pg,
        Some(other) => {
            eprintln!("method `{other}`: expected pg or amr");
            return ExitCode::FAILURE;
        }
    };
    let Ok(seed) = args.get(1).map_or(Ok(0), |s| s.parse::<u64>()) else {
        eprintln!("seed: expected a number, e.g. 0");
        return ExitCode::FAILURE;
    };
    let out = args.get(2).map_or("shipped_policy.rrd", String::as_str);
    match run(method, seed, Path::new(out)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(method: Method, seed: u64, out: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scenario = amr::scenario::load(&root.join("scenarios/maze.toml"))?;
    let EnvConfig::Maze(cfg) = scenario.env.clone() else {
        unreachable!("maze.toml is a maze scenario")
    };
    // A policy is found by the hash of everything that decides its training: the
    // same key `amr run` computes, so any scenario's checkpoints load this way.
    let key = training_key(&scenario, &cfg, method);
    let file = checkpoint::path(&root.join(&scenario.checkpoints), &key, method, seed);
    let policy = Checkpoint::load(&file)?;
    println!(
        "loaded {} ({} parameters)",
        file.display(),
        policy.params.len()
    );

    let arch = architecture(&scenario, &cfg);
    let sets = MazeSets::new(&cfg);
    let testing = cfg
        .suites
        .iter()
        .find(|s| s.name == "testing")
        .expect("maze.toml has a testing suite");
    let run = evaluate(
        &cfg,
        testing,
        sets.get(testing.mazes),
        &arch,
        &policy.params,
        0,
        seed,
    );

    let rec = rerun::RecordingStreamBuilder::new("amr-example").save(out)?;
    let goal = [cfg.goal[0] as f32, -(cfg.goal[1] as f32)];
    rec.log_static("maze/goal", &rerun::Points2D::new([goal]).with_radii([0.2]))?;
    for (i, e) in run.episodes.iter().enumerate() {
        println!(
            "maze {i:2}: cost {:6.2}, final distance {:.2}, {}, route {:?}",
            e.cost,
            e.final_distance,
            if e.success {
                "goal"
            } else if e.collided {
                "contact"
            } else {
                "out of time"
            },
            e.route
        );
        // +y up: the viewer's 2-D views draw y downwards.
        let path: Vec<[f32; 2]> = e.path.iter().map(|p| [p[0], -p[1]]).collect();
        rec.log_static(
            format!("maze/episode_{i:02}"),
            &rerun::LineStrips2D::new([path]).with_radii([0.03]),
        )?;
    }
    let success = run.episodes.iter().filter(|e| e.success).count();
    println!(
        "{} seed {seed}: goal in {success} of {} test mazes; recording: {}",
        method.label(),
        run.episodes.len(),
        out.display()
    );
    Ok(())
}
