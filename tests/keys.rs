//! The canonical training key: a scenario file that holds every setting training
//! reads, and the migration of checkpoints saved under the earlier keys.

use amr::scenario::{EnvConfig, Method, Scenario};
use amr::train::job::learner_config;
use std::path::{Path, PathBuf};

fn key(s: &Scenario, m: Method) -> String {
    amr::kinds::training_key(s, m)
}

/// Every scenario file that ships, sweeps' cells included.
fn shipped_scenarios() -> Vec<(PathBuf, Scenario)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut files = Vec::new();
    let mut dirs = vec![root];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "toml") {
                files.push(p);
            }
        }
    }
    files.sort();
    let mut out = Vec::new();
    for f in files {
        if amr::sweep::is_sweep(&f) {
            let sweep = amr::sweep::load(&f).unwrap();
            for c in sweep.cells {
                out.push((f.clone(), c.scenario));
            }
        } else {
            out.push((f.clone(), amr::scenario::load(&f).unwrap()));
        }
    }
    out
}

/// Suites only evaluate: the vision section holds its own, which the key leaves out.
/// `env` with what only evaluates (suites, evaluation, pruning, the path classifier,
/// the first tab) taken from `from`.
fn with_evaluation_of(env: &EnvConfig, from: &EnvConfig) -> EnvConfig {
    match (env, from) {
        (EnvConfig::Vision(v), EnvConfig::Vision(f)) => {
            EnvConfig::Vision(amr::scenario::VisionConfig {
                suites: f.suites.clone(),
                evaluate: f.evaluate.clone(),
                prune: f.prune.clone(),
                ..v.clone()
            })
        }
        (EnvConfig::Maze(m), EnvConfig::Maze(f)) => EnvConfig::Maze(amr::scenario::MazeConfig {
            suites: f.suites.clone(),
            evaluate: f.evaluate.clone(),
            prune: f.prune.clone(),
            routes: f.routes.clone(),
            first_tab: f.first_tab.clone(),
            ..m.clone()
        }),
        (EnvConfig::Tasks(t), EnvConfig::Tasks(f)) => {
            EnvConfig::Tasks(amr::scenario::TasksConfig {
                evaluate: f.evaluate.clone(),
                ..t.clone()
            })
        }
        (other, _) => other.clone(),
    }
}

/// The key of every shipped scenario and method, read as a scenario file, gives back
/// the same kind section, network and training settings (so its names are the
/// scenario keys and it leaves nothing out that these files set), and its own key
/// again.
#[test]
fn every_shipped_key_reads_back_as_a_scenario_with_the_same_training_settings() {
    let scenarios = shipped_scenarios();
    assert!(scenarios.len() > 40, "{} scenarios", scenarios.len());
    for (file, s) in &scenarios {
        for m in [Method::Pg, Method::Amr] {
            let k = key(s, m);
            // A maze file needs a suite to be valid; suites only evaluate.
            let suite = match s.env {
                EnvConfig::Maze(_) => "[[suites]]\nname = \"testing\"\nmazes = \"test\"\n",
                _ => "",
            };
            let text = format!("name = \"key\"\ndescription = \"key\"\n{k}{suite}");
            let back = amr::scenario::parse(&text, Path::new("training.txt"))
                .unwrap_or_else(|e| panic!("{} {m:?}: {e}\n{k}", file.display()));
            let at = format!("{} {m:?}", file.display());
            assert_eq!(with_evaluation_of(&back.env, &s.env), s.env, "{at}");
            assert_eq!(back.policy, s.policy, "{at}");
            let (t, u) = (&back.train, &s.train);
            assert_eq!(
                (t.epochs, t.rollouts, t.learning_rate, t.gradient),
                (u.epochs, u.rollouts, u.learning_rate, u.gradient),
                "{at}"
            );
            assert_eq!(
                (
                    t.logprob_after_end,
                    t.update_first_memory,
                    t.penalty,
                    t.returns
                ),
                (
                    u.logprob_after_end,
                    u.update_first_memory,
                    u.penalty,
                    u.returns
                ),
                "{at}"
            );
            assert_eq!(
                format!("{:?}", learner_config(t, m)),
                format!("{:?}", learner_config(u, m)),
                "{at}"
            );
            assert_eq!(back.record.saliency_every, s.record.saliency_every, "{at}");
            assert_eq!(
                back.analysis.saliency_cutoff, s.analysis.saliency_cutoff,
                "{at}"
            );
            if !matches!(s.env, EnvConfig::Grid(_) | EnvConfig::Tasks(_)) {
                assert_eq!(
                    (back.record.sample_every, back.record.sample_rollouts),
                    (s.record.sample_every, s.record.sample_rollouts),
                    "{at}"
                );
            }
            assert_eq!(key(&back, m), k, "{at}: the key of its own key");
        }
    }
}

/// Settings that do not shape training leave the key alone, whichever kind: where
/// the recording goes, what the path classifier says, the suites, the methods run and
/// how often progress is saved; and the ray fan's key holds no camera setting.
#[test]
fn what_does_not_shape_training_is_not_in_the_key() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    for file in ["grid.toml", "maze-quick.toml", "vision-quick.toml"] {
        let s = amr::scenario::load(&root.join(file)).unwrap();
        let mut t = s.clone();
        t.record.path = "elsewhere.rrd".into();
        t.record.episodes += 1;
        t.train.checkpoint_every += 7;
        t.train.methods = vec![Method::Amr];
        match &mut t.env {
            EnvConfig::Maze(m) => {
                m.routes.wall_band += 0.1;
                m.suites.clear();
                m.first_tab = Some("testing".into());
            }
            EnvConfig::Vision(v) => v.suites.clear(),
            EnvConfig::Tasks(tasks) => {
                tasks.evaluate.episodes += 1;
                tasks.evaluate.threshold = 0.25;
            }
            EnvConfig::Grid(_) => {}
        }
        if let Some(p) = t.env.prune_mut() {
            p.enabled = !p.enabled;
            p.fine_tune_epochs += 3;
        }
        if let EnvConfig::Maze(m) = &mut t.env {
            m.evaluate.episodes_per_maze += 1;
        }
        if let EnvConfig::Vision(v) = &mut t.env {
            v.evaluate.episodes_per_maze += 1;
        }
        for m in [Method::Pg, Method::Amr] {
            assert_eq!(key(&s, m), key(&t, m), "{file} {m:?}");
        }
        // What does: one setting each.
        let mut u = s.clone();
        u.train.learning_rate *= 2.0;
        assert_ne!(key(&s, Method::Pg), key(&u, Method::Pg), "{file}");
    }
    let maze = amr::scenario::load(&root.join("maze-quick.toml")).unwrap();
    let k = key(&maze, Method::Amr);
    assert!(!k.contains("maze.sensor.camera."), "{k}");
    assert!(k.contains("maze.sensor.rays = 17\n"), "{k}");
}

/// A checkpoint, a progress file and a reduced network saved under a job's legacy key
/// move to the canonical folder on the next run's start (and by `amr rekey`), holding
/// the canonical key and otherwise the same bytes' worth: parameters, curves, Adam
/// moments and random stream; the legacy folder goes once it is empty.
#[test]
fn checkpoints_saved_under_the_legacy_key_move_to_the_canonical_folder_unchanged() {
    use amr::train::checkpoint::{self, Checkpoint, Progress};
    let dir = crate::common::TempDir::new("rekey");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut s = amr::scenario::load(&root.join("grid.toml")).unwrap();
    s.checkpoints = dir.path().to_owned();
    s.train.save_checkpoints = true;
    s.seeds = amr::scenario::Seeds { start: 0, count: 2 };
    s.train.methods = vec![Method::Amr];
    let (legacy, canonical) = (
        amr::rekey::legacy_key(&s, Method::Amr).unwrap(),
        key(&s, Method::Amr),
    );
    assert_ne!(legacy, canonical);
    // Seed 0 trained, with a reduction; seed 1 half-way.
    let trained = Checkpoint {
        key: legacy.clone(),
        method: Method::Amr,
        seed: 0,
        gradient: amr::policy::Truncation::Full,
        params: vec![0.25, -1.5, 3.0e-7, f32::MIN_POSITIVE],
        curves: vec![("sampled_cost".into(), vec![4.0, 3.5])],
        saliency_epochs: vec![0, 1],
        saliency: vec![vec![1.0, 0.5], vec![0.9, 0.0]],
        training_paths: Vec::new(),
        train_seconds: 12.5,
    };
    let old = checkpoint::path(dir.path(), &legacy, Method::Amr, 0);
    trained.save(&old).unwrap();
    let reduction = format!("{legacy}\nreduced to dimensions [0]\nfine_tune_epochs 0");
    let pruned = Checkpoint {
        key: reduction.clone(),
        params: vec![0.25, -1.5],
        ..trained.clone()
    };
    let old_pruned = checkpoint::pruned_path(dir.path(), &legacy, Method::Amr, 0, &reduction);
    pruned.save(&old_pruned).unwrap();
    std::fs::write(old.with_file_name("training.txt"), &legacy).unwrap();
    let progress = Progress {
        checkpoint: Checkpoint {
            seed: 1,
            ..trained.clone()
        },
        epoch: 1,
        adam: (vec![0.5; 4], vec![0.25; 4], 1),
        rng: checkpoint::RngState::of(&{
            use rand::SeedableRng;
            rand_chacha::ChaCha12Rng::seed_from_u64(9)
        }),
        dead_rows: None,
    };
    let old_progress = Progress::path(&checkpoint::path(dir.path(), &legacy, Method::Amr, 1));
    progress.save(&old_progress).unwrap();

    let moved = amr::rekey::rekey(&s).unwrap();
    assert_eq!(moved.len(), 3, "{moved:?}");
    let new = checkpoint::path(dir.path(), &canonical, Method::Amr, 0);
    let c = Checkpoint::load(&new).unwrap();
    assert_eq!(c.key, canonical);
    assert_eq!(
        Checkpoint {
            key: legacy.clone(),
            ..c
        },
        trained
    );
    let new_reduction = format!("{canonical}\nreduced to dimensions [0]\nfine_tune_epochs 0");
    let p = Checkpoint::load(&checkpoint::pruned_path(
        dir.path(),
        &canonical,
        Method::Amr,
        0,
        &new_reduction,
    ))
    .unwrap();
    assert_eq!(p.params, pruned.params);
    let q = Progress::load(&Progress::path(&checkpoint::path(
        dir.path(),
        &canonical,
        Method::Amr,
        1,
    )))
    .unwrap();
    assert_eq!(q.checkpoint.key, canonical);
    assert_eq!(
        (q.epoch, &q.adam, q.rng.restore()),
        (1, &progress.adam, progress.rng.restore())
    );
    assert!(!old.parent().unwrap().exists(), "the legacy folder is gone");
    assert_eq!(
        std::fs::read_to_string(new.with_file_name("training.txt")).unwrap(),
        canonical
    );
    // Nothing is left to move, and a second pass changes nothing.
    assert!(amr::rekey::rekey(&s).unwrap().is_empty());
}

/// The legacy keys still name the folders the shipped checkpoints had before the
/// canonical key, so a clone or a cluster folder from before it finds its policies;
/// any change to a legacy key's text (a renamed type or variant it prints) fails here.
#[test]
fn the_legacy_keys_name_the_folders_checkpoints_had_before_the_canonical_key() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    for (file, method, folder) in [
        ("maze.toml", Method::Pg, "3142b9f4e6ae4a6e"),
        ("maze.toml", Method::Amr, "b42b41dba07a565f"),
        ("authors/maze-authors.toml", Method::Pg, "84e49b0cfce558fe"),
        ("authors/maze-authors.toml", Method::Amr, "46bfe1ec2acf17cd"),
        ("vision.toml", Method::Pg, "b9567e3756a64b6c"),
        ("vision.toml", Method::Amr, "7f83ab937714ca9f"),
        (
            "experiments/vision-sqrt-weight.toml",
            Method::Amr,
            "5d27dc72d1c364bb",
        ),
        // The grid ships no checkpoints; its legacy text pinned as it was.
        ("authors/grid-authors.toml", Method::Amr, "55114768035f138f"),
    ] {
        let s = amr::scenario::load(&root.join(file)).unwrap();
        let legacy = amr::rekey::legacy_key(&s, method).unwrap();
        let hash = format!("{:016x}", amr::train::checkpoint::stable_hash(&legacy));
        assert_eq!(hash, folder, "{file} {method:?}:\n{legacy}");
    }
}

/// `amr rekey --show` prints each method's key and the folder it names; `amr rekey`
/// on a scenario with nothing under an earlier key says so and moves nothing; a
/// missing file is an error that names it.
#[test]
fn the_rekey_command_shows_the_keys_and_moves_only_what_an_earlier_key_saved() {
    use std::process::Command;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_amr"))
            .current_dir(root)
            .args(args)
            .output()
            .unwrap()
    };
    let out = run(&["rekey", "--show", "scenarios/maze.toml"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let s = amr::scenario::load(&root.join("scenarios/maze.toml")).unwrap();
    for m in [Method::Pg, Method::Amr] {
        let k = key(&s, m);
        assert!(text.contains(&k), "{text}");
        let folder = format!("{:016x}", amr::train::checkpoint::stable_hash(&k));
        assert!(text.contains(&format!("checkpoints/{folder}\n")), "{text}");
    }
    let dir = crate::common::TempDir::new("rekey-cli");
    let out = run(&[
        "rekey",
        "scenarios/maze-quick.toml",
        "--checkpoints",
        dir.path().to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("nothing saved under an earlier key"),
        "{text}"
    );
    let out = run(&["rekey", "scenarios/no-such.toml"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no-such.toml"), "{err}");
}

/// Settings renamed since they were first written are still read, each with a notice
/// naming the file and the new spelling, and train exactly as the new spelling does.
#[test]
fn old_spellings_are_read_with_a_notice_and_key_as_the_new_ones() {
    let dir = crate::common::TempDir::new("renamed");
    let maze = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/maze.toml");
    let file = |name: &str, section: &str, evaluate: &str, sample: &str| {
        let p = dir.path().join(name);
        std::fs::write(
            &p,
            format!(
                "base = {:?}\nname = \"r\"\ndescription = \"d\"\n[{section}]\nactions = \"sampled\"\n{evaluate}\n[maze.sensor]\nmodel = \"camera\"\n[maze.sensor.camera]\npixel_sample = \"{sample}\"\n",
                maze.display().to_string()
            ),
        )
        .unwrap();
        p
    };
    let old = amr::scenario::load(&file("old.toml", "evaluate", "samples = 2", "centre")).unwrap();
    let new = amr::scenario::load(&file(
        "new.toml",
        "maze.evaluate",
        "episodes_per_maze = 2",
        "center",
    ))
    .unwrap();
    let EnvConfig::Maze(m) = &old.env else {
        panic!("a maze scenario")
    };
    assert_eq!(m.evaluate.episodes_per_maze, 2);
    assert_eq!(old.env, new.env);
    assert_eq!(
        m.sensor.camera.pixel_sample,
        amr::scenario::PixelSample::Center
    );
    assert_eq!(old.notices.len(), 3, "{:?}", old.notices);
    assert!(
        old.notices[0].contains("old.toml")
            && old.notices[0].contains("`[evaluate] samples` is now `episodes_per_maze`")
    );
    assert!(
        old.notices[1].contains("pixel_sample = \"centre\"")
            && old.notices[1].contains("\"center\"")
    );
    assert!(
        old.notices[2].contains("old.toml")
            && old.notices[2].contains("[evaluate] is now [maze.evaluate]"),
        "{:?}",
        old.notices
    );
    assert!(new.notices.is_empty(), "{:?}", new.notices);
    for m in Method::ALL {
        assert_eq!(key(&old, m), key(&new, m));
        // The frozen key of the time still names the variant as it was then.
        let legacy = amr::rekey::legacy_key(&old, m).unwrap();
        assert!(legacy.contains("pixel_sample: Centre"), "{legacy}");
    }
    // Both spellings at once: the old one is refused by name.
    let both = file(
        "both.toml",
        "evaluate",
        "samples = 2\nepisodes_per_maze = 2",
        "center",
    );
    let e = amr::scenario::load(&both).unwrap_err().to_string();
    assert!(e.contains("both.toml") && e.contains("samples"), "{e}");
}
