//! `amr compare`: two recorded runs side by side in one recording, their numbers
//! printed as the sources hold them.

use crate::common::TempDir;
use amr::record::{paths, reader};
use std::path::Path;

use crate::common::run_amr as amr;

/// A maze run of a few epochs on a tiny network, with the given sensor.
fn tiny(dir: &Path, name: &str, sensor: &str) {
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/maze-quick.toml");
    std::fs::write(
        dir.join(format!("{name}.toml")),
        format!(
            "base = {:?}\nname = \"{name}\"\ndescription = \"d\"\n[train]\nepochs = 3\nrollouts = 4\n[maze]\ntraining_mazes = 4\ntest_mazes = 2\n[maze.sensor]\nmodel = \"{sensor}\"\n[policy]\nmemory_dim = 6\nhidden = [8, 8]\n[record]\npath = \"{name}.rrd\"\n",
            base.display().to_string()
        ),
    )
    .unwrap();
    let (code, _, err) = amr(
        &[
            "run",
            &format!("{name}.toml"),
            "--quiet",
            "--checkpoints",
            "ck",
        ],
        dir,
    );
    assert_eq!(code, 0, "{err}");
}

/// The printed row `| suite | metric | a | b |` as numbers.
fn printed(table: &str, suite: &str, metric: &str) -> Vec<f64> {
    let line = table
        .lines()
        .find(|l| l.starts_with(&format!("| {suite} | {metric} |")))
        .unwrap_or_else(|| panic!("no row {suite} {metric} in\n{table}"));
    line.trim_matches('|')
        .split('|')
        .skip(2)
        .map(|c| c.trim().parse().unwrap())
        .collect()
}

#[test]
fn two_runs_side_by_side_hold_their_own_data_and_numbers() {
    let dir = TempDir::new("compare");
    let d = dir.path();
    tiny(d, "fan", "rays");
    tiny(d, "row", "camera");
    let (code, table, err) = amr(
        &[
            "compare",
            "fan.rrd",
            "row.rrd",
            "--label",
            "ray fan",
            "--label",
            "camera row",
            "--policies",
            "amr",
            "--out",
            "both.rrd",
        ],
        d,
    );
    assert_eq!(code, 0, "{err}");
    assert!(
        table
            .starts_with("| suite | metric | ray fan: AMR-PG seed 0 | camera row: AMR-PG seed 0 |"),
        "{table}"
    );
    // Every number printed is the source's own.
    let a = amr::results::read(&d.join("fan.rrd")).unwrap();
    let b = amr::results::read(&d.join("row.rrd")).unwrap();
    for metric in ["cost", "success", "final_distance", "collisions"] {
        let of = |rows: &[amr::results::ResultRow]| {
            rows.iter()
                .find(|r| r.method == "amr" && r.suite == "testing")
                .unwrap()
                .metrics[metric]
        };
        let got = printed(&table, "testing", metric);
        for (g, want) in got.iter().zip([of(&a), of(&b)]) {
            assert!(
                (g - want).abs() <= 1e-4 * want.abs().max(1.0),
                "{metric}: {g} vs {want}"
            );
        }
    }
    // Each source sits whole under its prefix (PG too), nothing at the root but the summary.
    let entities = reader::entities(&d.join("both.rrd")).unwrap();
    for who in ["ray-fan", "camera-row"] {
        for policy in ["amr", "pg"] {
            let path = format!("/{who}/{}/path", paths::episode("testing", 0, policy, 0));
            assert!(entities.contains_key(&path), "{path} missing");
        }
    }
    assert!(entities.keys().all(|e| e.starts_with("/ray-fan/")
        || e.starts_with("/camera-row/")
        || e == "/compare/summary"
        || e.starts_with("/__")));
    // The curves are copied value for value.
    let source =
        reader::read_scalars(&d.join("fan.rrd"), "curves/sampled_cost", paths::EPOCH).unwrap();
    let copy = reader::read_scalars(
        &d.join("both.rrd"),
        "ray-fan/curves/sampled_cost",
        paths::EPOCH,
    )
    .unwrap();
    assert!(!source.is_empty());
    for (entity, series) in &source {
        assert_eq!(&copy[&format!("/ray-fan{entity}")], series, "{entity}");
    }
}

#[test]
fn a_comparison_refuses_what_it_cannot_draw_and_leaves_no_file() {
    let dir = TempDir::new("compare-bad");
    let d = dir.path();
    tiny(d, "fan", "rays");
    std::fs::copy(d.join("fan.rrd"), d.join("other.rrd")).unwrap();
    let cases: [(&[&str], &[&str]); 6] = [
        (&["fan.rrd", "fan.rrd"], &["fan.rrd", "given twice"]),
        (
            &["fan.rrd", "missing.rrd"],
            &["missing.rrd", "no such recording"],
        ),
        (&["fan.rrd", "fan.toml"], &["fan.toml", "not a recording"]),
        (
            &["fan.rrd", "other.rrd", "--suite", "nope"],
            &["fan.rrd", "nope", "testing"],
        ),
        (
            &["fan.rrd", "other.rrd", "--policies", "ppo"],
            &["ppo", "pg, amr"],
        ),
        (&["fan.rrd", "other.rrd", "--seed", "7"], &["--seed 7", "0"]),
    ];
    for (args, words) in cases {
        let mut all = vec!["compare"];
        all.extend_from_slice(args);
        all.extend_from_slice(&["--out", "out.rrd"]);
        let (code, _, err) = amr(&all, d);
        assert_eq!(code, 2, "{args:?}: {err}");
        for w in words {
            assert!(err.contains(w), "{args:?}: `{w}` not in: {err}");
        }
        assert!(!d.join("out.rrd").exists() && !d.join(".out.rrd.partial").exists());
    }
    let (code, _, err) = amr(&["compare", "fan.rrd", "other.rrd", "--out", "fan.rrd"], d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("one of the compared recordings"), "{err}");
    let (code, _, err) = amr(&["compare", "fan.rrd", "other.rrd", "--out", "out.txt"], d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("out.txt") && err.contains("must end in .rrd"),
        "{err}"
    );
    assert!(!d.join("out.txt").exists());
}
