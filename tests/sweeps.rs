//! Sweeps: expansion into cells, their names, the plan, bad axes, and a sweep's
//! table equal, value by value, to running each cell's scenario on its own.

use crate::common::TempDir;
use amr::kinds::run_scenario;
use amr::results;
use amr::run::RunOptions;
use amr::scenario::Seeds;
use amr::sweep::{self, cell_name, product};
use std::path::Path;

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn grid_base(dir: &Path) -> std::path::PathBuf {
    let grid =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/grid.toml"))
            .unwrap();
    write(dir, "grid.toml", &grid)
}

#[test]
fn the_product_varies_the_first_axis_slowest_and_names_are_readable() {
    assert_eq!(
        product(&[2, 3]),
        vec![
            vec![0, 0],
            vec![0, 1],
            vec![0, 2],
            vec![1, 0],
            vec![1, 1],
            vec![1, 2]
        ]
    );
    assert_eq!(product(&[1]), vec![vec![0]]);
    let s = |k: &str, v: &str| (k.to_owned(), v.to_owned());
    assert_eq!(
        cell_name(&[s("train.gradient", "one-step"), s("train.lambda", "0.5")]),
        "gradient=one-step,lambda=0.5"
    );
    // Two axes ending in the same segment keep their full keys.
    assert_eq!(
        cell_name(&[s("maze.sensor.model", "camera"), s("other.model", "x")]),
        "maze.sensor.model=camera,other.model=x"
    );
}

#[test]
fn a_sweep_expands_into_validated_cells_and_plans_every_job() {
    let dir = TempDir::new("sweep-plan");
    grid_base(dir.path());
    let f = write(
        dir.path(),
        "s.toml",
        "base = \"grid.toml\"\nname = \"s\"\ndescription = \"d\"\n[sweep]\nseeds = 3\naxes = { \"train.lambda\" = [0.0, 0.5], \"train.gradient\" = [\"full-bptt\", \"one-step\"] }\n",
    );
    let s = sweep::load(&f).unwrap();
    let names: Vec<&str> = s.cells.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "gradient=full-bptt,lambda=0.0",
            "gradient=full-bptt,lambda=0.5",
            "gradient=one-step,lambda=0.0",
            "gradient=one-step,lambda=0.5"
        ]
    );
    assert_eq!(s.cells[3].scenario.train.lambda, 0.5);
    assert_eq!(s.cells[3].scenario.seeds, Seeds { start: 0, count: 3 });
    let jobs = s.jobs();
    assert_eq!(jobs.len(), 4 * 2 * 3);
    assert!(jobs.iter().enumerate().all(|(i, j)| j.index == i));
    assert_eq!((jobs[7].cell, jobs[7].seed), (1, 1));
    assert_eq!(s.plan().lines().count(), 2 + jobs.len());
}

#[test]
fn bad_axes_name_the_file_the_key_and_the_cell() {
    let dir = TempDir::new("sweep-bad");
    grid_base(dir.path());
    let bad = |axes: &str| {
        let f = write(
            dir.path(),
            "bad.toml",
            &format!("base = \"grid.toml\"\nname = \"s\"\ndescription = \"d\"\n[sweep]\naxes = {{ {axes} }}\n"),
        );
        sweep::load(&f).unwrap_err().to_string()
    };
    let e = bad("\"train.lambda\" = [0.1, -1.0]");
    assert!(
        e.contains("bad.toml") && e.contains("train.lambda") && e.contains("lambda=-1.0"),
        "{e}"
    );
    let e = bad("\"train.gradeint\" = [\"one-step\"]");
    assert!(e.contains("bad.toml") && e.contains("gradeint"), "{e}");
    let e = bad("\"train.lambda.x\" = [1]");
    assert!(
        e.contains("train.lambda") && e.contains("not a table"),
        "{e}"
    );
    let e = bad("\"train.lambda\" = []");
    assert!(e.contains("has no values"), "{e}");
    let f = write(
        dir.path(),
        "bad.toml",
        "base = \"grid.toml\"\nname = \"s\"\ndescription = \"d\"\n[sweep]\nreference = \"lambda=0.2\"\naxes = { \"train.lambda\" = [0.1, 0.3] }\n",
    );
    let e = sweep::load(&f).unwrap_err().to_string();
    assert!(
        e.contains("sweep.reference") && e.contains("lambda=0.1, lambda=0.3"),
        "{e}"
    );
}

#[test]
fn listed_cells_change_one_thing_each_and_columns_show_what_each_inherits() {
    let dir = TempDir::new("sweep-cells");
    grid_base(dir.path());
    let f = write(
        dir.path(),
        "one.toml",
        "base = \"grid.toml\"\nname = \"one\"\ndescription = \"d\"\n[train]\nlambda = 0.1\n[sweep]\nseeds = 2\nreference = \"base\"\ncells = [{}, { \"train.lambda\" = 0.5 }, { \"train.gradient\" = \"one-step\", \"train.penalty\" = \"proximal\" }]\n",
    );
    let s = sweep::load(&f).unwrap();
    let names: Vec<&str> = s.cells.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        ["base", "lambda=0.5", "gradient=one-step,penalty=proximal"]
    );
    assert_eq!(s.reference, Some(0));
    let keys: Vec<&str> = s.axes.iter().map(|a| a.key.as_str()).collect();
    assert_eq!(keys, ["train.lambda", "train.gradient", "train.penalty"]);
    let settings = |i: usize| -> Vec<(&str, &str)> {
        s.cells[i]
            .settings
            .iter()
            .map(|(k, v)| (k.as_str(), v.as_str()))
            .collect()
    };
    // What a cell does not set comes from the base file, else the scenario's default.
    assert_eq!(
        settings(0),
        [
            ("train.lambda", "0.1"),
            ("train.gradient", "full-bptt"),
            ("train.penalty", "default")
        ]
    );
    assert_eq!(
        settings(2),
        [
            ("train.lambda", "0.1"),
            ("train.gradient", "one-step"),
            ("train.penalty", "proximal")
        ]
    );
    assert_eq!(s.cells[0].scenario.train.lambda, 0.1);
    assert_eq!(s.cells[1].scenario.train.lambda, 0.5);
    assert_eq!(
        s.cells[2].scenario.train.gradient,
        amr::policy::Truncation::OneStep
    );
    assert_eq!(
        s.cells[0].scenario.train.gradient,
        amr::policy::Truncation::Full
    );
    assert_eq!(s.jobs().len(), 3 * 2 * 2);
    let bad = |sweep: &str| {
        let f = write(
            dir.path(),
            "bad.toml",
            &format!("base = \"grid.toml\"\nname = \"s\"\ndescription = \"d\"\n[sweep]\n{sweep}\n"),
        );
        sweep::load(&f).unwrap_err().to_string()
    };
    let e = bad("cells = []");
    assert!(
        e.contains("bad.toml") && e.contains("sweep.cells") && e.contains("no cells"),
        "{e}"
    );
    let e = bad("cells = [{}, 3]");
    assert!(e.contains("sweep.cells[1]") && e.contains("table"), "{e}");
    let e = bad("cells = [{}, {}]");
    assert!(e.contains("two cells are both base"), "{e}");
    let e = bad("cells = [{ \"train.lambda\" = -1.0 }]");
    assert!(
        e.contains("train.lambda") && e.contains("lambda=-1.0"),
        "{e}"
    );
    let e = bad("axes = { \"train.lambda\" = [0.1] }\ncells = [{}]");
    assert!(e.contains("not both"), "{e}");
}

#[test]
fn a_sweeps_table_equals_running_each_cell_alone() {
    let dir = TempDir::new("sweep-run");
    grid_base(dir.path());
    let f = write(
        dir.path(),
        "lam.toml",
        "base = \"grid.toml\"\nname = \"lam\"\ndescription = \"d\"\n[train]\nepochs = 20\n[sweep]\nseeds = 2\nreference = \"lambda=0.1\"\naxes = { \"train.lambda\" = [0.0, 0.1] }\n",
    );
    let s = sweep::load(&f).unwrap();
    assert_eq!(s.reference, Some(1));
    let options = RunOptions {
        verbosity: amr::run::Verbosity::Quiet,
        ..Default::default()
    };
    let (csv, rrd) = sweep::run(&s, &dir.path().join("out"), &options).unwrap();
    assert!(rrd.exists());
    // The path over cells: the mean line, and the reference cell marked on it.
    let got = amr::record::reader::entities(&rrd).unwrap();
    for e in [
        "/sweep/by_cell/cost/amr/mean",
        "/sweep/by_cell/cost/amr/reference",
    ] {
        assert!(got.get(e).is_some_and(|t| t.contains("cell")), "{e}");
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(
        lines[0].starts_with("cell,train.lambda,method,seed,suite,"),
        "{}",
        lines[0]
    );
    assert_eq!(lines.len(), 1 + 2 * 2 * 2, "cells x methods x seeds rows");
    // The second cell run on its own, as `amr run` would.
    let mut alone = s.cells[1].scenario.clone();
    alone.record.path = dir.path().join("alone.rrd");
    run_scenario(&alone, &options).unwrap();
    let rows = results::read(&alone.record.path).unwrap();
    for r in rows {
        let prefix = format!("lambda=0.1,0.1,{},{},", r.method, r.seed);
        let line = lines.iter().find(|l| l.starts_with(&prefix)).unwrap();
        for v in r.metrics.values() {
            assert!(
                line.split(',').any(|x| x == v.to_string()),
                "{line} lacks {v}"
            );
        }
    }
}

#[test]
fn every_shipped_sweep_runs_each_cell_at_a_tiny_budget() {
    let dir = TempDir::new("sweep-shipped");
    let scenarios = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut found = 0;
    for p in amr::scenario::catalogue::all_files(&scenarios).unwrap() {
        if !sweep::is_sweep(&p) {
            continue;
        }
        found += 1;
        let mut s = sweep::load(&p).unwrap_or_else(|e| panic!("{e}"));
        for c in &mut s.cells {
            crate::common::at_a_tiny_budget(&mut c.scenario);
            c.scenario.checkpoints = dir.path().join("checkpoints");
        }
        let options = RunOptions {
            verbosity: amr::run::Verbosity::Quiet,
            ..Default::default()
        };
        let (csv, _) = sweep::run(&s, &dir.path().join(&s.name), &options)
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let rows = std::fs::read_to_string(csv).unwrap().lines().count() - 1;
        assert!(rows >= s.cells.len(), "{}: {rows} rows", p.display());
    }
    assert!(found >= 2, "grid-lambda and a maze sweep are shipped");
}

#[test]
fn jobs_run_one_by_one_then_collected_give_the_local_table_and_a_missing_shard_is_named() {
    let dir = TempDir::new("sweep-shards");
    grid_base(dir.path());
    let f = write(
        dir.path(),
        "lam.toml",
        "base = \"grid.toml\"\nname = \"lam\"\ndescription = \"d\"\n[train]\nepochs = 15\n[sweep]\nseeds = 2\naxes = { \"train.lambda\" = [0.0, 0.3] }\n",
    );
    let s = sweep::load(&f).unwrap();
    let options = RunOptions {
        verbosity: amr::run::Verbosity::Silent,
        ..Default::default()
    };
    let (local, _) = sweep::run(&s, &dir.path().join("local"), &options).unwrap();
    let shards = dir.path().join("shards");
    // As a job array would: in any order, each job alone.
    let n = s.jobs().len();
    for k in (0..n).rev().skip(1) {
        sweep::run_job(&s, k, &shards, &options).unwrap();
    }
    let e = sweep::collect(&s, &shards).unwrap_err().to_string();
    assert!(
        e.contains(&format!("1 of {n} jobs")) && e.contains(&format!(": {}", n - 1)),
        "{e}"
    );
    // A partial merge holds every row but the missing job's, and names it.
    let (partial, _, missing) = sweep::collect_partial(&s, &shards).unwrap();
    assert_eq!(missing, vec![n - 1]);
    let last = &s.jobs()[n - 1];
    let local_rows = std::fs::read_to_string(&local).unwrap();
    let expected: Vec<&str> = local_rows
        .lines()
        .filter(|l| {
            !l.contains(&format!(",{},{},", last.method.key(), last.seed))
                || !l.starts_with(&s.cells[last.cell].name)
        })
        .collect();
    let partial_rows = std::fs::read_to_string(&partial).unwrap();
    assert_eq!(partial_rows.lines().collect::<Vec<_>>(), expected);
    assert!(expected.len() < local_rows.lines().count());
    // The missing job run on another machine: its partial table merged with this one's
    // (either way round) is the local table.
    let elsewhere = dir.path().join("elsewhere");
    sweep::run_job(&s, n - 1, &elsewhere, &options).unwrap();
    let (other, _, _) = sweep::collect_partial(&s, &elsewhere).unwrap();
    let other_rows = std::fs::read_to_string(&other).unwrap();
    assert_eq!(
        sweep::merge_tables(&s, &partial_rows, &other_rows).unwrap(),
        local_rows
    );
    assert_eq!(
        sweep::merge_tables(&s, &other_rows, &partial_rows).unwrap(),
        local_rows
    );
    // A table with other columns, or a row of no job of this sweep, is refused.
    let e = sweep::merge_tables(&s, "cell,x\n", &other_rows).unwrap_err();
    assert!(e.contains("columns differ"), "{e}");
    let stray = format!(
        "{}nowhere{}",
        &other_rows[..other_rows.find('\n').unwrap() + 1],
        &other_rows[other_rows.find('\n').unwrap() + 1..]
    );
    let e = sweep::merge_tables(&s, &stray, &partial_rows).unwrap_err();
    assert!(e.contains("no job of this sweep"), "{e}");
    sweep::run_job(&s, n - 1, &shards, &options).unwrap();
    let (collected, _) = sweep::collect(&s, &shards).unwrap();
    assert_eq!(
        std::fs::read_to_string(local).unwrap(),
        std::fs::read_to_string(collected).unwrap()
    );
    assert!(
        sweep::run_job(&s, n, &shards, &options).is_err(),
        "job index past the plan"
    );
    assert_eq!(sweep::recording_id(&s), "amr-sweep-lam");
    // A shard changed after its job finished (one byte flipped) is refused by name,
    // with the command that makes it again.
    let shard = sweep::shard_path(&s, &shards, &s.jobs()[1]);
    let mut bytes = std::fs::read(&shard).unwrap();
    let middle = bytes.len() / 2;
    bytes[middle] ^= 1;
    std::fs::write(&shard, bytes).unwrap();
    let e = sweep::collect(&s, &shards).unwrap_err().to_string();
    let name = shard.file_name().unwrap().to_string_lossy();
    assert!(e.contains(name.as_ref()) && e.contains("checksum"), "{e}");
    assert!(e.contains("--job 1"), "{e}");
    // The sweep file edited after its jobs ran (a longer training): every shard now
    // evaluated another policy than its job trains, and collecting says so.
    sweep::run_job(&s, 1, &shards, &options).unwrap();
    std::fs::write(
        &f,
        std::fs::read_to_string(&f)
            .unwrap()
            .replace("epochs = 15", "epochs = 16"),
    )
    .unwrap();
    let edited = sweep::load(&f).unwrap();
    let e = sweep::collect(&edited, &shards).unwrap_err().to_string();
    assert!(
        e.contains("the scenario changed") && e.contains("checkpoints/") && e.contains("--job 0"),
        "{e}"
    );
}

#[test]
fn slurm_scripts_are_an_array_over_the_plan_and_a_collect_job_after_it() {
    use amr::sweep::slurm::{limits, slurm_time, write_scripts, JobCost};
    let dir = TempDir::new("sweep-slurm");
    grid_base(dir.path());
    let f = write(
        dir.path(),
        "lam.toml",
        "base = \"grid.toml\"\nname = \"lam\"\ndescription = \"d\"\n[sweep]\nseeds = 3\naxes = { \"train.lambda\" = [0.0, 0.3] }\n",
    );
    let s = sweep::load(&f).unwrap();
    assert_eq!(slurm_time(59.0), "00:01:00");
    assert_eq!(slurm_time(3725.2), "01:02:06");
    let cost = JobCost {
        seconds: 700.0,
        peak_bytes: 900 << 20,
    };
    // Twice the time plus ten minutes, twice the memory.
    assert_eq!(limits(&cost), ("00:33:20".to_owned(), 1800));
    let out = dir.path().join("out");
    let scripts = write_scripts(&s, &out, dir.path(), Path::new("/opt/amr"), &cost).unwrap();
    let array = std::fs::read_to_string(&scripts.array).unwrap();
    for want in [
        "#SBATCH --array=0-11",
        "#SBATCH --cpus-per-task=1",
        "#SBATCH --time=00:33:20",
        "#SBATCH --mem=1800M",
        "job-%a.log",
        "--job \"$SLURM_ARRAY_TASK_ID\"",
    ] {
        assert!(array.contains(want), "array script lacks {want}:\n{array}");
    }
    let collect = std::fs::read_to_string(&scripts.collect).unwrap();
    assert!(collect.contains("--collect"), "{collect}");
    let submit = std::fs::read_to_string(&scripts.submit).unwrap();
    assert!(submit.contains("--dependency=afterok:"), "{submit}");
}

/// The decisive policies of the camera taken apart ship, all seed 0: with the whole
/// camera row (`maze-sensor.toml` job 5, the wall route), without its ground plane
/// (`maze-camera-parts.toml` job 12, the diagonal) and without it with a black clear
/// colour (job 16, the wall route). Each job, run from a clone, loads its policy
/// instead of training and gives the per-seed rows its sweep's CSV holds, so
/// `amr compare` can put any two side by side in seconds.
#[test]
fn the_shipped_camera_policies_evaluate_to_their_committed_rows() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = TempDir::new("camera-pair");
    let options = RunOptions {
        verbosity: amr::run::Verbosity::Silent,
        threads: 2,
        ..Default::default()
    };
    for (file, job, csv) in [
        ("maze-sensor.toml", 5, "maze-sensor.csv"),
        ("maze-camera-parts.toml", 12, "maze-camera-parts.csv"),
        ("maze-camera-parts.toml", 16, "maze-camera-parts.csv"),
    ] {
        let s = sweep::load(&root.join("scenarios/sweeps").join(file)).unwrap();
        let j = &s.jobs()[job];
        let scenario = sweep::job_scenario(&s, dir.path(), j);
        let amr::scenario::EnvConfig::Maze(cfg) = &scenario.env else {
            panic!("{file} is a maze sweep")
        };
        let key = amr::kinds::maze::training_key(&scenario, cfg, j.method);
        let ckpt = amr::train::checkpoint::path(&root.join("checkpoints"), &key, j.method, j.seed);
        // Without it the job would train for an hour: refuse instead.
        assert!(ckpt.exists(), "{} does not ship", ckpt.display());
        let mut s = s;
        for c in &mut s.cells {
            c.scenario.checkpoints = root.join("checkpoints");
        }
        sweep::run_job(&s, job, dir.path(), &options).unwrap();
        let shard = sweep::shard_path(&s, dir.path(), j);
        let mut got = results::read(&shard).unwrap();
        got.sort_by(|a, b| a.suite.cmp(&b.suite));
        let cell = &s.cells[j.cell].name;
        let mut want: Vec<_> = results::read_csv(&root.join("results").join(csv))
            .unwrap()
            .into_iter()
            .filter(|r| &r.cell == cell && r.seed == j.seed as i64 && r.method == j.method.key())
            .collect();
        want.sort_by(|a, b| a.suite.cmp(&b.suite));
        assert_eq!(got.len(), want.len(), "{file} job {job}");
        for (g, w) in got.iter().zip(&want) {
            assert_eq!(g.suite, w.suite, "{file} job {job}");
            for (metric, v) in &w.metrics {
                let x = g.metrics[metric];
                assert!(
                    (x - v).abs() <= 1e-9 * v.abs().max(1.0),
                    "{file} job {job} {} {metric}: {x} vs the CSV's {v}",
                    g.suite
                );
            }
        }
    }
}

/// `vision-authors-penalty.toml` repeats `authors/vision-authors.toml`'s keys (its
/// trajectory cells cannot inherit that file's `train.discount`), and docs/vision.md
/// reads its first cell as the authors' setup itself: the two must train the same
/// policy but for the epochs, or the copy has drifted.
#[test]
fn the_penalty_sweeps_first_cell_is_the_authors_vision_setup() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let s = sweep::load(&root.join("sweeps/vision-authors-penalty.toml")).unwrap();
    let first = &s.cells[0].scenario;
    let mut authors = amr::scenario::load(&root.join("authors/vision-authors.toml")).unwrap();
    authors.train.epochs = first.train.epochs;
    let m = amr::scenario::Method::Amr;
    assert_eq!(
        amr::kinds::training_key(first, m),
        amr::kinds::training_key(&authors, m)
    );
    // And every other cell differs from it (the axes change what is trained).
    for c in &s.cells[1..] {
        assert_ne!(
            amr::kinds::training_key(&c.scenario, m),
            amr::kinds::training_key(first, m),
            "{}",
            c.name
        );
    }
}
