//! Bad input: every class gives an error naming the file, the key and what is
//! allowed, a non-zero exit, no panic, and no recording.

use crate::common::TempDir;
use amr::scenario;
use std::path::Path;
use std::process::Command;

const GOOD: &str = r#"
name = "t"
description = "test"
[grid]
[train]
epochs = 2
rollouts = 4
"#;

fn parse_err(text: &str) -> String {
    match scenario::parse(text, Path::new("bad.toml")) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn assert_mentions(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message lacks `{p}`:\n{msg}");
    }
}

#[test]
fn a_good_file_parses_with_defaults() {
    let s = scenario::parse(GOOD, Path::new("good.toml")).unwrap();
    assert_eq!(s.train.learning_rate, 0.1);
    assert_eq!(s.policy.memory_dim, 10);
    assert_eq!(s.record.path, Path::new("recordings/t.rrd"));
}

#[test]
fn unknown_keys_are_rejected_with_the_allowed_ones() {
    let msg = parse_err(&GOOD.replace("epochs = 2", "epochs = 2\nlearnig_rate = 0.1"));
    assert_mentions(&msg, &["bad.toml", "learnig_rate", "learning_rate"]);
    let msg = parse_err(&format!("{GOOD}\n[tarin]\n"));
    assert_mentions(&msg, &["bad.toml", "tarin"]);
}

#[test]
fn wrong_types_and_enum_values_name_the_key() {
    let msg = parse_err(&GOOD.replace("epochs = 2", "epochs = \"many\""));
    assert_mentions(&msg, &["bad.toml", "epochs"]);
    let msg = parse_err(&GOOD.replace("epochs = 2", "gradient = \"two-step\""));
    assert_mentions(&msg, &["bad.toml", "two-step", "full-bptt", "one-step"]);
    let msg = parse_err(&GOOD.replace("epochs = 2", "methods = [\"ppo\"]"));
    assert_mentions(&msg, &["bad.toml", "ppo", "pg", "amr"]);
    let msg = parse_err(&GOOD.replace("epochs = 2", "group_weight = \"sqrt\""));
    assert_mentions(&msg, &["bad.toml", "group_weight", "sqrt-size", "one"]);
    let msg = parse_err("name = \"t\"\ndescription = \"d\"\n[grid\n");
    assert_mentions(&msg, &["bad.toml"]);
}

/// Loads `bad.toml` in `dir`: `maze-quick.toml` as its base, then `body`.
fn on_maze_quick(dir: &TempDir, body: &str) -> Result<scenario::Scenario, String> {
    let quick = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/maze-quick.toml");
    let f = dir.path().join("bad.toml");
    std::fs::write(
        &f,
        format!("base = {:?}\n{body}", quick.display().to_string()),
    )
    .unwrap();
    scenario::load(&f).map_err(|e| e.to_string())
}

#[test]
fn path_rule_keys_name_the_allowed_values_and_the_obstacles() {
    let dir = TempDir::new("path-rule-keys");
    let maze = |extra: &str| on_maze_quick(&dir, &format!("[maze.routes]\n{extra}"));
    let routes = |s: &scenario::Scenario| crate::common::maze_config(s).routes.clone();
    let ok = maze("path_rule = \"sides\"\nroute_obstacle = \"obstacle2\"\n").unwrap();
    assert_eq!(routes(&ok).path_rule, scenario::PathRuleKind::Sides);
    assert_eq!(routes(&ok).route_obstacle, 1);
    assert!(ok.notices.is_empty(), "{:?}", ok.notices);
    let default = maze("").unwrap();
    assert_eq!(routes(&default).path_rule, scenario::PathRuleKind::Bands);
    assert_eq!(routes(&default).route_obstacle, 0);
    // Their old place, `[analysis]`, is still read, with a notice naming the new one.
    let old = on_maze_quick(&dir, "[analysis]\npath_rule = \"sides\"\n").unwrap();
    assert_eq!(
        routes(&old),
        routes(&maze("path_rule = \"sides\"\n").unwrap())
    );
    assert_eq!(old.notices.len(), 1, "{:?}", old.notices);
    assert_mentions(
        &old.notices[0],
        &[
            "bad.toml",
            "[analysis] path_rule",
            "[maze.routes] path_rule",
        ],
    );
    let msg = maze("path_rule = \"corners\"\n").unwrap_err();
    assert_mentions(
        &msg,
        &["bad.toml", "path_rule", "corners", "bands", "sides"],
    );
    let msg = maze("route_obstacle = \"red\"\n").unwrap_err();
    assert_mentions(
        &msg,
        &[
            "bad.toml",
            "maze.routes.route_obstacle",
            "red",
            "obstacle1",
            "obstacle2",
        ],
    );
    // On the grid, the old place is refused by the kinds that have it.
    let msg = parse_err(&format!(
        "{GOOD}\n[analysis]\nroute_obstacle = \"obstacle1\"\n"
    ));
    assert_mentions(
        &msg,
        &[
            "bad.toml",
            "analysis.route_obstacle",
            "[maze]",
            "[maze.routes] route_obstacle",
            "[grid]",
        ],
    );
}

/// The readout between the memory and the head is the vision network's (the authors'
/// dense 128 ReLU); on the maze and the grid it is refused by name.
#[test]
fn a_readout_exists_only_for_vision() {
    let dir = TempDir::new("readout-keys");
    let msg = on_maze_quick(&dir, "[policy]\nreadout = [8]\n").unwrap_err();
    assert_mentions(&msg, &["bad.toml", "policy.readout", "[vision]"]);
    let msg = parse_err(&format!("{GOOD}[policy]\nreadout = [8]\n"));
    assert_mentions(&msg, &["bad.toml", "policy.readout", "[vision]"]);
}

#[test]
fn prune_keys_are_checked_and_exist_only_where_a_dead_dimension_outputs_zero() {
    let dir = TempDir::new("prune-keys");
    let maze = |extra: &str| on_maze_quick(&dir, &format!("name = \"t\"\n[maze.prune]\n{extra}"));
    let prune = |s: &scenario::Scenario| s.env.prune().unwrap().clone();
    let ok = maze("").unwrap();
    assert!(prune(&ok).enabled, "on once the section is written");
    assert_eq!(
        prune(&ok).cost_tolerance,
        0.05,
        "the memory search's tolerance"
    );
    let msg = maze("cost_tolerance = -0.1\n").unwrap_err();
    assert_mentions(&msg, &["bad.toml", "maze.prune.cost_tolerance", ">= 0"]);
    let msg = maze("keep = \"largest\"\n").unwrap_err();
    assert_mentions(&msg, &["bad.toml", "largest", "salient", "nonzero"]);
    assert_eq!(prune(&ok).cutoff, None, "the analysis cut-off by default");
    assert_eq!(prune(&maze("cutoff = 3.0\n").unwrap()).cutoff, Some(3.0));
    let msg = maze("cutoff = 0.5\n").unwrap_err();
    assert_mentions(&msg, &["bad.toml", "maze.prune.cutoff", ">= 1", "0.5"]);
    let msg = maze("keep = \"nonzero\"\ncutoff = 3.0\n").unwrap_err();
    assert_mentions(&msg, &["bad.toml", "maze.prune.cutoff", "salient"]);
    // The pruning's own cut-off, not the analysis one, picks the rows it keeps.
    let saliency = [1.0, 0.5, 0.2, 0.001];
    let kept = |s: &scenario::Scenario| {
        amr::run::reduce::kept(&prune(s), s.analysis.saliency_cutoff, &saliency)
    };
    assert_eq!(kept(&ok), vec![0, 1, 2]);
    assert_eq!(kept(&maze("cutoff = 3.0\n").unwrap()), vec![0, 1]);
    // Without the section, nothing is pruned.
    assert!(!prune(&on_maze_quick(&dir, "name = \"t\"\n").unwrap()).enabled);
    // The old place, `[prune]`, reads as the new one; on the grid it is refused.
    let old = on_maze_quick(&dir, "name = \"t\"\n[prune]\ncutoff = 3.0\n").unwrap();
    assert_eq!(prune(&old), prune(&maze("cutoff = 3.0\n").unwrap()));
    assert_mentions(&old.notices[0], &["bad.toml", "[prune]", "[maze.prune]"]);
    let msg = parse_err(&format!("{GOOD}[prune]\n"));
    assert_mentions(
        &msg,
        &["bad.toml", "prune", "[maze] and [vision]", "softmax"],
    );
    assert!(parse_err(&format!("{GOOD}[grid.prune]\n")).contains("prune"));
}

#[test]
fn first_tab_names_a_suite_of_the_maze() {
    let dir = TempDir::new("first-tab");
    let maze = |tab: &str| {
        on_maze_quick(
            &dir,
            &format!("name = \"t\"\n[maze]\nfirst_tab = \"{tab}\"\n"),
        )
    };
    let first_tab = |s: &scenario::Scenario| crate::common::maze_config(s).first_tab.clone();
    assert_eq!(
        first_tab(&maze("testing").unwrap()).as_deref(),
        Some("testing")
    );
    let msg = maze("tests").unwrap_err();
    assert_mentions(
        &msg,
        &[
            "bad.toml",
            "maze.first_tab",
            "tests",
            "testing",
            "widened-starts",
        ],
    );
    let old = on_maze_quick(&dir, "name = \"t\"\n[record]\nfirst_tab = \"testing\"\n").unwrap();
    assert_eq!(first_tab(&old).as_deref(), Some("testing"));
    let msg = parse_err(&GOOD.replace("[train]", "[record]\nfirst_tab = \"testing\"\n[train]"));
    assert_mentions(&msg, &["bad.toml", "record.first_tab", "[maze] first_tab"]);
}

#[test]
fn out_of_range_values_name_the_key_and_the_range() {
    let cases: &[(&str, &str, &[&str])] = &[
        ("epochs = 2", "epochs = 0", &["train.epochs", ">= 1"]),
        ("rollouts = 4", "rollouts = 1", &["train.rollouts", ">= 2"]),
        (
            "epochs = 2",
            "learning_rate = -1.0",
            &["train.learning_rate", "> 0"],
        ),
        ("epochs = 2", "lambda = nan", &["train.lambda", ">= 0"]),
        ("epochs = 2", "methods = []", &["train.methods"]),
        (
            "epochs = 2",
            "methods = [\"pg\", \"pg\"]",
            &["train.methods", "twice"],
        ),
        (
            "[grid]",
            "[grid]\nstart = [6, 1]",
            &["grid.start", "rows 1..=5"],
        ),
        (
            "[grid]",
            "[grid]\ngoal = [5, 1]",
            &["grid.goal", "grid.start"],
        ),
        (
            "[grid]",
            "[grid]\nobstacles = [[1, 5]]",
            &["grid.obstacles"],
        ),
        ("[grid]", "[grid]\nhorizon = 0", &["grid.horizon", ">= 1"]),
        (
            "[grid]",
            "[grid]\n[policy]\nbeta = 0.0",
            &["policy.beta", "> 0"],
        ),
        (
            "[grid]",
            "[grid]\n[record]\npath = \"out.txt\"",
            &["record.path", ".rrd"],
        ),
        (
            "[train]",
            "[analysis]\nsaliency_cutoff = 0.5\n[train]",
            &["analysis.saliency_cutoff", "> 1"],
        ),
    ];
    for (from, to, parts) in cases {
        let msg = parse_err(&GOOD.replace(from, to));
        let mut all = vec!["bad.toml"];
        all.extend_from_slice(parts);
        assert_mentions(&msg, &all);
    }
    assert_mentions(
        &parse_err("name = \"t\"\ndescription = \"d\"\n"),
        &["bad.toml", "grid"],
    );
}

fn amr(args: &[&str], cwd: &Path) -> (i32, String) {
    let (code, _, stderr) = crate::common::run_amr(args, cwd);
    (code, stderr)
}

#[test]
fn the_binary_exits_non_zero_and_writes_no_recording() {
    let dir = TempDir::new("inputs");
    let d = dir.path();
    let (code, err) = amr(&["run", "missing.toml"], d);
    assert_eq!(code, 2);
    assert_mentions(&err, &["missing.toml", "cannot read"]);

    std::fs::write(
        d.join("bad.toml"),
        GOOD.replace("rollouts = 4", "rollouts = 4\nfoo = 1"),
    )
    .unwrap();
    let (code, err) = amr(&["run", "bad.toml", "--out", "r.rrd"], d);
    assert_eq!(code, 2);
    assert_mentions(&err, &["bad.toml", "foo"]);

    std::fs::write(d.join("good.toml"), GOOD).unwrap();
    let (code, err) = amr(
        &["run", "good.toml", "--seeds", "5..2", "--out", "r.rrd"],
        d,
    );
    assert_eq!(code, 2);
    assert_mentions(&err, &["--seeds", "A..B"]);
    let (code, err) = amr(&["run", "good.toml", "--out", "r.txt"], d);
    assert_eq!(code, 2);
    assert_mentions(&err, &["--out", ".rrd"]);
    let (code, err) = amr(&["run", "good.toml", "--csv", "r.txt"], d);
    assert_eq!(code, 2);
    assert_mentions(&err, &["--csv", "r.txt", ".csv"]);
    // A zero count is refused by every command that takes one, never read as 1.
    for (args, flag) in [
        (&["run", "good.toml", "--epochs", "0"][..], "--epochs"),
        (&["memory-search", "good.toml", "--epochs", "0"], "--epochs"),
        (&["bench", "--reps", "0", "--no-torch"], "--reps"),
        (&["inspect", "nowhere.ckpt", "--curves", "0"], "--curves"),
    ] {
        let (code, err) = amr(args, d);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert_mentions(&err, &[flag, "at least 1"]);
    }

    // Flags that contradict each other, or a tolerance that is no fraction, are refused
    // before the scenario is read.
    for (args, words) in [
        (
            &["run", "good.toml", "--partial", "--retrain"][..],
            &["--partial", "--retrain"][..],
        ),
        (
            &["memory-search", "good.toml", "--tolerance", "nan"],
            &["--tolerance", ">= 0"],
        ),
    ] {
        let (code, err) = amr(args, d);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert_mentions(&err, words);
    }

    // An output that is a directory fails before any training, naming the flag.
    std::fs::create_dir(d.join("taken.rrd")).unwrap();
    let started = std::time::Instant::now();
    let (code, err) = amr(&["run", "good.toml", "--out", "taken.rrd"], d);
    assert_eq!(code, 2);
    assert_mentions(&err, &["--out", "taken.rrd", "is a directory"]);
    assert!(
        started.elapsed().as_secs_f64() < 1.0,
        "checked before training"
    );
    std::fs::remove_dir(d.join("taken.rrd")).unwrap();
    // The same path from the file names the file and the key.
    std::fs::write(
        d.join("taken.toml"),
        GOOD.replace("[train]", "[record]\npath = \"taken.rrd\"\n[train]"),
    )
    .unwrap();
    std::fs::create_dir(d.join("taken.rrd")).unwrap();
    let (code, err) = amr(&["run", "taken.toml"], d);
    assert_eq!(code, 2);
    assert_mentions(&err, &["taken.toml", "record.path", "is a directory"]);
    std::fs::remove_dir(d.join("taken.rrd")).unwrap();
    // Results of a file that is not a recording.
    let (code, err) = amr(&["results", "good.toml"], d);
    assert_eq!(code, 2);
    assert_mentions(&err, &["good.toml", "not a recording"]);

    let leftovers: Vec<_> = std::fs::read_dir(d)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("rrd"))
        .collect();
    assert!(
        leftovers.is_empty(),
        "recordings left behind: {leftovers:?}"
    );
    assert!(!d.join("recordings").exists());
}

/// `--csv` writes exactly what `amr results RECORDING --format csv` prints.
#[test]
fn run_csv_is_the_recordings_results_table() {
    let dir = TempDir::new("inputs-csv");
    let d = dir.path();
    std::fs::write(d.join("good.toml"), GOOD).unwrap();
    let (code, err) = amr(
        &[
            "run",
            "good.toml",
            "--quiet",
            "--out",
            "r.rrd",
            "--csv",
            "out/r.csv",
        ],
        d,
    );
    assert_eq!(code, 0, "{err}");
    let written = std::fs::read_to_string(d.join("out/r.csv")).unwrap();
    let printed = Command::new(env!("CARGO_BIN_EXE_amr"))
        .args(["results", "r.rrd", "--format", "csv"])
        .current_dir(d)
        .output()
        .unwrap();
    assert_eq!(written, String::from_utf8(printed.stdout).unwrap());
    assert!(written.lines().count() > 1, "{written}");
}

/// Command-line settings are merged into the file before it is validated, so the
/// defaults derived from them follow: the maze's hidden widths come from
/// `policy.memory_dim` whether the file or a flag (or the memory search) sets it.
#[test]
fn overrides_are_merged_before_validation_so_derived_defaults_follow() {
    // maze.toml without its explicit hidden widths, so they are derived.
    let dir = TempDir::new("overrides");
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/maze.toml");
    let text: String = std::fs::read_to_string(shipped)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("hidden"))
        .map(|l| format!("{l}\n"))
        .collect();
    let maze = dir.path().join("derived.toml");
    std::fs::write(&maze, text).unwrap();
    let plain = scenario::load(&maze).unwrap();
    let obs = plain.policy.hidden[0] - plain.policy.memory_dim;
    assert_eq!(plain.policy.hidden, vec![obs + 300, obs + 300]);
    let o = scenario::Overrides::new()
        .set("policy.memory_dim", 7)
        .set("train.epochs", 12)
        .set("seeds", 2)
        .set("first_seed", 3);
    let s = scenario::load_with(&maze, &o).unwrap();
    assert_eq!(s.policy.memory_dim, 7);
    assert_eq!(s.policy.hidden, vec![obs + 7, obs + 7]);
    assert_eq!(s.train.epochs, 12);
    assert_eq!(s.seeds.iter().collect::<Vec<_>>(), [3, 4]);
    // Everything else is the file's.
    assert_eq!(s.train.rollouts, plain.train.rollouts);
    assert_eq!(
        crate::common::maze_config(&s).suites,
        crate::common::maze_config(&plain).suites
    );
    // An override is validated like the file: a bad value names the key.
    let e = scenario::load_with(&maze, &scenario::Overrides::new().set("train.epochs", 0))
        .unwrap_err()
        .to_string();
    assert_mentions(&e, &["derived.toml", "train.epochs", ">= 1"]);
}

#[test]
fn base_files_merge_tables_key_by_key_and_replace_arrays_whole() {
    let dir = TempDir::new("bases");
    let write = |name: &str, text: &str| std::fs::write(dir.path().join(name), text).unwrap();
    write(
        "root.toml",
        r#"
name = "root"
description = "root"
seeds = 3
[grid]
obstacles = [[2, 2], [3, 3]]
horizon = 9
[train]
epochs = 7
rollouts = 5
methods = ["pg", "amr"]
"#,
    );
    write(
        "middle.toml",
        r#"
base = "root.toml"
name = "middle"
[grid]
obstacles = [[4, 4]]
[train]
rollouts = 6
"#,
    );
    write(
        "leaf.toml",
        r#"
base = "middle.toml"
description = "leaf"
[train]
methods = ["amr"]
"#,
    );
    let s = scenario::load(&dir.path().join("leaf.toml")).unwrap();
    // Values come from the nearest file that sets them, through two bases.
    assert_eq!(
        (s.name.as_str(), s.description.as_str()),
        ("middle", "leaf")
    );
    assert_eq!(s.seeds.count, 3);
    // Tables merge key by key: [train] takes epochs from root, rollouts from middle,
    // methods from leaf; [grid] keeps root's horizon.
    assert_eq!((s.train.epochs, s.train.rollouts), (7, 6));
    assert_eq!(s.train.methods, vec![amr::scenario::Method::Amr]);
    let amr::scenario::EnvConfig::Grid(g) = &s.env else {
        panic!("a grid scenario")
    };
    assert_eq!(g.horizon, 9);
    // Arrays are replaced whole, not merged element by element.
    assert_eq!(g.obstacles, vec![[4, 4]]);
    assert_eq!(
        s.base.as_deref(),
        Some(dir.path().join("middle.toml").as_path())
    );

    // A cycle is refused with the key and the reason, not followed for ever.
    write(
        "a.toml",
        "base = \"b.toml\"\nname = \"a\"\ndescription = \"a\"\n[grid]\n",
    );
    write("b.toml", "base = \"a.toml\"\n");
    let e = scenario::load(&dir.path().join("a.toml"))
        .unwrap_err()
        .to_string();
    assert_mentions(&e, &["base", "cycle"]);
    // A missing base names the file it could not read.
    write(
        "lost.toml",
        "base = \"nowhere.toml\"\nname = \"l\"\ndescription = \"l\"\n",
    );
    let e = scenario::load(&dir.path().join("lost.toml"))
        .unwrap_err()
        .to_string();
    assert_mentions(&e, &["nowhere.toml", "cannot read"]);
}

/// maze.toml with one text replaced, parsed from the scenarios folder (its `base`-free
/// text, so the replacement is all that differs).
fn maze_err(from: &str, to: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/maze.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains(from), "maze.toml has no `{from}`");
    parse_err(&text.replacen(from, to, 1))
}

#[test]
fn maze_geometry_must_fit_the_arena_before_any_work() {
    // The goal outside the arena, or inside a wall.
    assert_mentions(
        &maze_err("goal = [3.0, 9.0]", "goal = [30.0, 9.0]"),
        &["bad.toml", "maze.goal", "outside the arena"],
    );
    assert_mentions(
        &maze_err("goal = [3.0, 9.0]", "goal = [3.0, 10.0]"),
        &["bad.toml", "maze.goal", "inside the wall `top`"],
    );
    // A start region that reaches into the left wall (radius 0.3 from x = -4.75).
    assert_mentions(
        &maze_err("x = [-4.0, -4.0]", "x = [-4.75, -4.0]"),
        &["bad.toml", "maze.start", "overlap the wall `left`"],
    );
    // An obstacle whose centre range takes it past the right wall.
    assert_mentions(
        &maze_err("x = [3.5, 3.5]", "x = [3.5, 9.0]"),
        &["bad.toml", "maze.obstacles[1]", "outside the arena"],
    );
    // A suite's starts are checked like the training starts.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/maze.toml");
    let text = std::fs::read_to_string(&path).unwrap()
        + "\n[[maze.suites]]\nname = \"far\"\nmazes = \"test\"\nstart = { x = [-4.0, -4.0], y = [-5.0, 0.0], theta_deg = [0.0, 0.0] }\n";
    assert_mentions(
        &parse_err(&text),
        &["bad.toml", "maze.suites[", ".start", "outside the arena"],
    );
}

/// Printing into a pipe whose reader is gone (`amr results FILE | head`) ends the
/// process as SIGPIPE does any Unix tool: no panic, no message.
#[test]
fn a_closed_pipe_ends_the_process_quietly() {
    use std::os::unix::process::ExitStatusExt;
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_amr"))
        .arg("list")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(writer)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.signal(), Some(13), "{:?}: {stderr}", out.status);
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// `docs/keys.md` is held against the schema itself, so the reference cannot drift:
/// every key it documents is one the parser knows (a probe `key = {}` is refused for
/// its type, not as an unknown field), and every key the parser knows in a
/// documented section is documented (serde lists them when it refuses a probe key).
#[test]
fn the_keys_reference_is_the_schema() {
    use std::collections::{BTreeMap, BTreeSet};
    let doc = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/keys.md"))
        .unwrap();
    let ticked =
        |s: &str| -> Vec<String> { s.split('`').skip(1).step_by(2).map(str::to_owned).collect() };
    let mut documented: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for line in doc.lines().filter(|l| l.starts_with("| `")) {
        let cells: Vec<&str> = line.split('|').collect();
        let first = cells[1].trim();
        let names = ticked(first);
        let (section, keys): (String, Vec<String>) = match names[0].strip_prefix('[') {
            Some(head) => {
                let (sec, key) = head.split_once(']').unwrap();
                let sec = sec.trim_matches(|c| c == '[' || c == ']').to_owned();
                let mut keys: Vec<String> = names[1..].to_vec();
                let key = key.trim_matches(']').trim();
                if !key.is_empty() {
                    keys.insert(0, key.to_owned());
                }
                if keys.is_empty() {
                    // An array of tables documented in one row: its keys are in the
                    // "allowed" column (`name`, `center` m, ...).
                    keys = ticked(cells[3]);
                }
                (sec, keys)
            }
            None => (String::new(), names),
        };
        documented.entry(section).or_default().extend(keys);
    }
    assert!(documented.len() > 10, "the table was read: {documented:?}");
    // A probe of `key` in `section`: a table header (an array of tables for the
    // documented `[[...]]` sections), then the key.
    let arrays: BTreeSet<&str> = [
        "maze.suites",
        "maze.walls",
        "maze.obstacles",
        "vision.suites",
        "vision.apartment.rooms",
        "vision.apartment.furniture",
    ]
    .into();
    let probe = |section: &str, key: &str, value: &str| {
        let text = match section {
            "" => format!("{key} = {value}\n"),
            s if arrays.contains(s) => format!("[[{s}]]\n{key} = {value}\n"),
            s => format!("[{s}]\n{key} = {value}\n"),
        };
        match scenario::parse(&text, Path::new("probe.toml")) {
            Ok(_) => panic!("a probe parsed:\n{text}"),
            Err(e) => e.to_string(),
        }
    };
    for (section, keys) in &documented {
        // `base` is read by the file loader, before the schema.
        for key in keys.iter().filter(|k| *k != "base") {
            let e = probe(section, key, "{}");
            assert!(
                !e.contains("unknown field"),
                "docs/keys.md documents `{key}` in [{section}], which the schema does not know: {e}"
            );
        }
        let e = probe(section, "zzz_not_a_key", "1");
        let known = e.split("expected").nth(1).map(ticked).unwrap_or_default();
        assert!(!known.is_empty(), "[{section}]: {e}");
        for k in known {
            let sub = if section.is_empty() {
                k.clone()
            } else {
                format!("{section}.{k}")
            };
            assert!(
                keys.contains(&k) || documented.contains_key(&sub),
                "[{section}] {k} is in the schema but not in docs/keys.md"
            );
        }
    }
}

/// Sections written at their old top-level place merge exactly as the new place would:
/// over a base in either layout, under flags given in either, and a file that writes
/// both places is refused naming both.
#[test]
fn old_places_of_kind_sections_merge_like_the_new_ones() {
    let dir = TempDir::new("old-places");
    let quick = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/maze-quick.toml");
    let write = |name: &str, body: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, body).unwrap();
        p
    };
    write(
        "old.toml",
        &format!(
            "base = {:?}\n[prune]\nfine_tune_epochs = 2\n[[suites]]\nname = \"only\"\nmazes = \"test\"\n",
            quick.display().to_string()
        ),
    );
    let new = write(
        "new.toml",
        "base = \"old.toml\"\n[maze.prune]\nmethods = [\"pg\", \"amr\"]\n",
    );
    let s = scenario::load(&new).unwrap();
    let p = s.env.prune().unwrap();
    assert!(p.enabled);
    assert_eq!(p.fine_tune_epochs, 2, "the base's, moved");
    assert_eq!(p.methods, vec![scenario::Method::Pg, scenario::Method::Amr]);
    let suites = &crate::common::maze_config(&s).suites;
    assert_eq!(
        suites.iter().map(|x| x.name.as_str()).collect::<Vec<_>>(),
        ["only"],
        "the base's [[suites]] replace maze-quick's as they always did"
    );
    assert_eq!(s.notices.len(), 2, "{:?}", s.notices);
    assert!(
        s.notices.iter().all(|n| n.contains("old.toml")),
        "{:?}",
        s.notices
    );
    // A flag in the old place merges over the file's section, key by key.
    let o = scenario::Overrides::new().set("prune.cost_tolerance", 0.1);
    let s = scenario::load_with(&new, &o).unwrap();
    let p = s.env.prune().unwrap();
    assert_eq!((p.cost_tolerance, p.fine_tune_epochs), (0.1, 2));
    assert!(
        s.notices.iter().any(|n| n.contains("given beside")),
        "{:?}",
        s.notices
    );
    // Both places in one file.
    let both = write(
        "both.toml",
        &format!(
            "base = {:?}\n[prune]\nfine_tune_epochs = 2\n[maze.prune]\nkeep = \"nonzero\"\n",
            quick.display().to_string()
        ),
    );
    let e = scenario::load(&both).unwrap_err().to_string();
    assert_mentions(&e, &["both.toml", "[prune]", "[maze.prune]"]);
}
