//! The known-answer memory tasks: a hand-written machine with the known minimal number
//! of carried states solves each, one with fewer states cannot, and the episodes are
//! the documented ones (rewards, cut-off, determinism).

use amr::env::tasks::{TaskBatch, DOWN, FORWARD, STEP_COST, UP};
use amr::env::Env;
use amr::scenario::{Task, SYMBOL_STEPS};
use rand::rngs::StdRng;
use rand::SeedableRng;

/// A Mealy machine over carried states: `(state, observation's hot index, flag)` ->
/// `(action, next state)`.
type Machine<'a> = &'a dyn Fn(usize, usize, bool) -> (usize, usize);

/// Runs `machine` from state 0 on every episode; returns the mean accuracy, the share of
/// successes and the mean cost.
fn run(batch: &mut TaskBatch, machine: Machine) -> (f64, f64, f64) {
    let n = batch.batch();
    let mut obs = vec![0.0f32; batch.obs_dim()];
    let mut states = vec![0usize; n];
    for t in 0..batch.horizon() {
        for (i, state) in states.iter_mut().enumerate() {
            batch.observe(i, &mut obs);
            let hot = obs[..obs.len().min(4)]
                .iter()
                .position(|&v| v == 1.0)
                .unwrap();
            let flag = obs.len() == 5 && obs[4] == 1.0;
            assert_eq!(flag, batch.task() == Task::RepeatFirst && t == 0);
            let (u, next) = machine(*state, hot, flag);
            batch.step(i, u);
            *state = next;
        }
    }
    assert!(
        (0..n).all(|i| !batch.live(i)),
        "every episode ends by the horizon"
    );
    let mean = |f: &dyn Fn(usize) -> f64| (0..n).map(f).sum::<f64>() / n as f64;
    (
        mean(&|i| batch.accuracy(i)),
        mean(&|i| f64::from(u8::from(batch.at_goal(i)))),
        mean(&|i| batch.cost(i)),
    )
}

fn batch(task: Task, n: usize, seed: u64) -> TaskBatch {
    TaskBatch::new(task, n, &mut StdRng::seed_from_u64(seed))
}

#[test]
fn a_two_state_machine_solves_every_t_maze_and_a_memoryless_policy_half_of_it() {
    // State = the cue seen at cell 0 (obs 0: up, 1: down); forward until the junction.
    let remember: Machine = &|state, hot, _| match hot {
        0 | 1 => (FORWARD, hot),
        3 => (UP + state, state),
        _ => (FORWARD, state),
    };
    for length in [5, 10, 20, 50, 100] {
        let task = Task::TMaze { length };
        let mut b = batch(task, 64, length as u64);
        let (acc, success, cost) = run(&mut b, remember);
        assert_eq!((acc, success), (1.0, 1.0), "length {length}");
        // L steps forward, one choice: 0.01 (L + 1) - 1.
        let best = STEP_COST * (length + 1) as f64 - 1.0;
        assert!(
            (cost - best).abs() < 1e-9,
            "length {length}: {cost} vs {best}"
        );
    }
    // Every memoryless policy (observation -> action) on both cues: at most half right.
    let task = Task::TMaze { length: 5 };
    let both = || TaskBatch::with_symbols(task, vec![vec![0], vec![1]]).unwrap();
    let mut best: f64 = 0.0;
    for code in 0..3usize.pow(4) {
        let act = |hot: usize| (code / 3usize.pow(hot as u32)) % 3;
        let (_, success, _) = run(&mut both(), &|_, hot, _| (act(hot), 0));
        best = best.max(success);
    }
    assert_eq!(best, 0.5);
}

#[test]
fn a_t_maze_episode_is_cut_after_2l_plus_10_steps_and_a_wrong_turn_costs_one() {
    let task = Task::TMaze { length: 5 };
    assert_eq!(task.horizon(), 20);
    // Never leaves cell 0: cut at the horizon, 20 steps of 0.01.
    let mut b = TaskBatch::with_symbols(task, vec![vec![0]]).unwrap();
    let (_, success, cost) = run(&mut b, &|_, _, _| (UP, 0));
    assert_eq!((success, b.steps_taken(0)), (0.0, 20));
    assert!((cost - 0.2).abs() < 1e-9, "{cost}");
    // The wrong turn at the junction: 6 steps of 0.01 and +1.
    let mut b = TaskBatch::with_symbols(task, vec![vec![0]]).unwrap();
    let (_, success, cost) = run(&mut b, &|_, hot, _| {
        (if hot == 3 { DOWN } else { FORWARD }, 0)
    });
    assert_eq!((success, b.steps_taken(0)), (0.0, 6));
    assert!((cost - 1.06).abs() < 1e-9, "{cost}");
}

/// Remembers the last `d` symbols in base 4 (4^d states) and answers the oldest.
fn last_symbols(d: usize) -> impl Fn(usize, usize, bool) -> (usize, usize) {
    let states = 4usize.pow(d as u32);
    move |state, hot, _| {
        let oldest = state / 4usize.pow(d as u32 - 1);
        (oldest, (state * 4 + hot) % states)
    }
}

#[test]
fn repeat_previous_needs_four_to_the_delay_states() {
    for d in [1, 2, 3] {
        let task = Task::RepeatPrevious { delay: d };
        assert_eq!(task.minimal_states(), 4usize.pow(d as u32));
        let (acc, success, cost) = run(&mut batch(task, 200, d as u64), &last_symbols(d));
        assert_eq!((acc, success), (1.0, 1.0), "delay {d}");
        let best = -((SYMBOL_STEPS - d) as f64) / SYMBOL_STEPS as f64;
        assert!((cost - best).abs() < 1e-9, "delay {d}: {cost}");
        if d > 1 {
            // With 4^(d-1) states the symbol d steps back is gone: chance, 1 in 4.
            let (acc, success, _) = run(&mut batch(task, 400, 7), &last_symbols(d - 1));
            assert!(
                (acc - 0.25).abs() < 0.02,
                "delay {d} with fewer states: {acc}"
            );
            assert_eq!(success, 0.0);
        }
    }
}

#[test]
fn repeat_first_parity_and_counting_are_solved_by_their_minimal_machines() {
    // Repeat-first: 4 states (the first symbol), the flag says when to store it.
    let first: Machine = &|state, hot, flag| {
        let s = if flag { hot } else { state };
        (s, s)
    };
    let (acc, success, _) = run(&mut batch(Task::RepeatFirst, 100, 1), first);
    assert_eq!((acc, success), (1.0, 1.0));
    // Parity and counting modulo n: the count so far, n states.
    for (task, n) in [
        (Task::Parity, 2),
        (Task::Count { modulo: 3 }, 3),
        (Task::Count { modulo: 5 }, 5),
    ] {
        assert_eq!(task.minimal_states(), n);
        let count: Machine = &|state, hot, _| {
            let s = (state + hot) % n;
            (s, s)
        };
        let (acc, success, cost) = run(&mut batch(task, 100, n as u64), count);
        assert_eq!((acc, success), (1.0, 1.0), "{task:?}");
        assert!(
            (cost + 1.0).abs() < 1e-9,
            "{task:?}: every step scored, {cost}"
        );
        // One state fewer loses count: wrong on some step of almost every episode.
        let short: Machine = &|state, hot, _| {
            let s = (state + hot) % (n - 1).max(1);
            (s, s)
        };
        let (acc, success, _) = run(&mut batch(task, 100, 3), short);
        assert!(
            acc < 0.8 && success < 0.05,
            "{task:?} with {} states: {acc}, {success}",
            n - 1
        );
    }
}

#[test]
fn the_same_seed_draws_the_same_episodes_and_reset_replays_them() {
    let task = Task::RepeatPrevious { delay: 2 };
    let a = batch(task, 8, 42);
    let b = batch(task, 8, 42);
    let c = batch(task, 8, 43);
    assert!((0..8).all(|i| a.symbols(i) == b.symbols(i)));
    assert!((0..8).any(|i| a.symbols(i) != c.symbols(i)));
    let mut once = a.clone();
    let first = run(&mut once, &last_symbols(2));
    (0..8).for_each(|i| once.reset(i));
    assert_eq!(run(&mut once, &last_symbols(2)), first);
    // Symbols of the wrong length or outside the alphabet are refused by name.
    let err = TaskBatch::with_symbols(Task::Parity, vec![vec![2; SYMBOL_STEPS]]).unwrap_err();
    assert!(err.contains("episode 0"), "{err}");
}

/// A two-unit policy built by hand for the T-maze: unit 0 keeps the cue (`tanh(5 (cue
/// up - cue down) + 10 m_0)`), unit 1 is +1 at the junction only; the head goes forward
/// off the junction and turns by unit 0 on it.
fn hand_built_t_maze_policy() -> (amr::policy::Architecture, Vec<f32>) {
    use amr::policy::{Activation, Architecture};
    let arch = Architecture::new(4, &[], 2, Activation::Tanh, 3);
    let mut p = vec![0.0f32; arch.num_params];
    let (memory, head) = (&arch.layers[0], &arch.layers[1]);
    // Inputs [cue up, cue down, corridor, junction, m_0, m_1].
    let w_m: [[f32; 6]; 2] = [
        [5.0, -5.0, 0.0, 0.0, 10.0, 0.0],
        [-5.0, -5.0, -5.0, 5.0, 0.0, 0.0],
    ];
    for (r, row) in w_m.iter().enumerate() {
        let at = memory.weight_offset + r * 6;
        p[at..at + 6].copy_from_slice(row);
    }
    // Logits of forward, up, down from [m_0, m_1].
    let w_h: [[f32; 2]; 3] = [[0.0, -3.0], [3.0, 3.0], [-3.0, 3.0]];
    for (r, row) in w_h.iter().enumerate() {
        let at = head.weight_offset + r * 2;
        p[at..at + 2].copy_from_slice(row);
    }
    (arch, p)
}

#[test]
fn a_hand_built_t_maze_policy_carries_two_states_and_its_machine_acts_as_it_does() {
    use amr::analysis::carried::{carried_machine, fidelity, greedy_pass, Reading};
    let task = Task::TMaze { length: 10 };
    let (arch, params) = hand_built_t_maze_policy();
    let mut episodes = batch(task, 16, 1);
    let read = |units: &'static [usize], episodes: &mut TaskBatch| {
        let reading = Reading {
            units,
            threshold: 0.5,
            budget: 100_000,
            from_step: task.warm_up(),
        };
        carried_machine(&greedy_pass(&arch, &params, episodes), &reading)
    };
    let carried = read(&[0, 1], &mut episodes);
    assert!(
        (0..16).all(|i| episodes.at_goal(i)),
        "the policy solves the T-maze"
    );
    // Carried into a step: the initial zero memory and the two cues; the Moore view of
    // m_t also tells the junction apart: 4 states.
    assert_eq!(
        (carried.minimised.count, carried.minimised.proven),
        (2, true)
    );
    assert_eq!((carried.moore_states, carried.bits()), (4, 1));
    assert_eq!(carried.machine.conflicts, 0);
    assert!(carried.unsaturated < 0.01, "{}", carried.unsaturated);
    let mut fresh = batch(task, 32, 2);
    assert_eq!(fidelity(&arch, &params, &carried, &mut fresh), 1.0);
    // Quantising only the cue unit loses nothing either; dropping it leaves a machine
    // that cannot act on the cue: on fresh episodes it misses at the junction.
    let cue_only = read(&[0], &mut batch(task, 16, 1));
    assert_eq!(cue_only.minimised.count, 2);
    let blind = read(&[1], &mut batch(task, 16, 1));
    assert!(blind.machine.conflicts > 0);
    assert!(fidelity(&arch, &params, &blind, &mut batch(task, 32, 2)) < 1.0);
}

/// A `[tasks]` scenario file's text: `section` is the task's lines.
fn scenario_text(section: &str, train: &str) -> String {
    format!(
        "name = \"tasks-test\"\ndescription = \"test\"\nseeds = 2\n[tasks]\n{section}\n[policy]\nmemory_dim = 6\n[train]\n{train}\nsave_checkpoints = false\n"
    )
}

#[test]
fn bad_task_sections_are_refused_before_any_work_naming_the_file_and_the_key() {
    let path = std::path::Path::new("scenarios/tasks/bad.toml");
    for (section, policy, key, words) in [
        ("task = \"maze\"", "", "task", "expected one of `tmaze`"),
        ("task = \"tmaze\"", "", "tasks.length", "1..=200"),
        ("task = \"tmaze\"\nlength = 0", "", "tasks.length", "got 0"),
        (
            "task = \"tmaze\"\nlength = 201",
            "",
            "tasks.length",
            "got 201",
        ),
        (
            "task = \"parity\"\ndelay = 2",
            "",
            "tasks.delay",
            "repeat-previous",
        ),
        (
            "task = \"repeat-previous\"\ndelay = 5",
            "",
            "tasks.delay",
            "1..=4",
        ),
        ("task = \"count\"\nmodulo = 1", "", "tasks.modulo", "2..=8"),
        (
            "task = \"count\"\nmodulo = 3\nlength = 4",
            "",
            "tasks.length",
            "tmaze",
        ),
        (
            "task = \"parity\"\n[tasks.evaluate]\nthreshold = 1.5",
            "",
            "tasks.evaluate.threshold",
            "(0, 1)",
        ),
        (
            "task = \"parity\"",
            "memory_dim = 0",
            "policy.memory_dim",
            ">= 1",
        ),
    ] {
        let text = format!(
            "name = \"bad\"\ndescription = \"bad\"\n[tasks]\n{section}\n[policy]\n{policy}\n"
        );
        let err = amr::scenario::parse(&text, path)
            .expect_err(section)
            .to_string();
        assert!(err.contains("scenarios/tasks/bad.toml"), "{err}");
        assert!(err.contains(key) && err.contains(words), "{section}: {err}");
    }
}

#[test]
fn a_task_scenario_runs_end_to_end_and_gives_the_same_numbers_on_any_thread_count() {
    use amr::kinds::run_scenario;
    use amr::run::{RunOptions, Verbosity};
    let dir = crate::common::TempDir::new("tasks-run");
    let text = scenario_text(
        "task = \"tmaze\"\nlength = 3\n[tasks.evaluate]\nepisodes = 8\nfresh_episodes = 8",
        "epochs = 30\nrollouts = 16\nlearning_rate = 0.01\nlambda = 0.01",
    );
    let mut s = amr::scenario::parse(&text, &dir.path().join("t.toml")).unwrap();
    let run = |threads: usize, s: &mut amr::scenario::Scenario| {
        s.record.path = dir.path().join(format!("t{threads}.rrd"));
        let options = RunOptions {
            verbosity: Verbosity::Quiet,
            threads,
            ..Default::default()
        };
        run_scenario(s, &options).unwrap()
    };
    let one = run(1, &mut s);
    let two = run(2, &mut s);
    assert_eq!(one.results, two.results);
    assert_eq!(one.results.len(), 4, "two methods, two seeds");
    for r in &one.results {
        let get = |k: &str| r.metrics.iter().find(|m| m.0 == k).unwrap().1;
        assert_eq!(get("minimal_states"), 2.0);
        assert!((0.0..=1.0).contains(&get("success")));
        assert_eq!(get("failure"), 1.0 - get("success"));
        assert!(get("carried_states") >= 1.0);
        assert!((0.0..=1.0).contains(&get("machine_fidelity")));
        // The minimum is only found by a policy that solves the task.
        if get("found_minimum") == 1.0 {
            assert!(get("success") >= 0.99 && get("carried_states") == 2.0);
        }
    }
    let got = amr::record::reader::entities(&s.record.path).unwrap();
    for e in [
        "/machine_known",
        "/world/map/corridor",
        "/machine_minimal/amr/seed_01",
    ] {
        assert!(got.contains_key(e), "{e} missing: {:?}", got.keys());
    }
}

/// The training key names the task and its difficulty as the file does, and nothing of
/// the evaluation: reading a policy with another suite never retrains it.
#[test]
fn the_task_and_its_difficulty_shape_the_key_and_the_evaluation_does_not() {
    let path = std::path::Path::new("k.toml");
    let parse =
        |section: &str| amr::scenario::parse(&scenario_text(section, "epochs = 5"), path).unwrap();
    let key = |s: &amr::scenario::Scenario| amr::kinds::training_key(s, amr::scenario::Method::Amr);
    let base = parse("task = \"count\"\nmodulo = 3");
    let k = key(&base);
    assert!(k.contains("tasks.task = \"count\"\n"), "{k}");
    assert!(k.contains("tasks.modulo = 3\n"), "{k}");
    assert_ne!(key(&base), key(&parse("task = \"count\"\nmodulo = 5")));
    assert_ne!(key(&base), key(&parse("task = \"parity\"")));
    let evaluated = parse(
        "task = \"count\"\nmodulo = 3\n[tasks.evaluate]\nepisodes = 7\nseed = 3\nthreshold = 0.3",
    );
    assert_eq!(key(&base), key(&evaluated));
}

/// Trained end to end at a budget of a second: on repeat-previous with delay 1, seed 1
/// of PG and of AMR-PG solves the task, and the machine read off its carried memory is
/// the known 4-state one, acting as the network on fresh episodes.
#[test]
fn trained_policies_on_repeat_previous_carry_the_known_four_state_machine() {
    use amr::kinds::run_scenario;
    use amr::run::{RunOptions, Verbosity};
    let dir = crate::common::TempDir::new("tasks-trained");
    let text = format!(
        "name = \"rp\"\ndescription = \"t\"\nfirst_seed = 1\n[tasks]\ntask = \"repeat-previous\"\ndelay = 1\n[tasks.evaluate]\nepisodes = 40\nfresh_episodes = 40\n[policy]\nmemory_dim = 6\n[train]\nepochs = 300\nrollouts = 32\nlearning_rate = 0.01\nlambda = 0.03\nreturns = \"discounted\"\ndiscount = 0.9\nsave_checkpoints = false\n[record]\npath = \"{}\"\n",
        dir.path().join("rp.rrd").display()
    );
    let s = amr::scenario::parse(&text, &dir.path().join("rp.toml")).unwrap();
    let options = RunOptions {
        verbosity: Verbosity::Quiet,
        ..Default::default()
    };
    let summary = run_scenario(&s, &options).unwrap();
    assert_eq!(summary.results.len(), 2);
    for r in &summary.results {
        let get = |k: &str| r.metrics.iter().find(|m| m.0 == k).unwrap().1;
        let at = format!("{:?} seed {}", r.method, r.seed);
        assert_eq!(get("success"), 1.0, "{at}");
        assert_eq!(get("carried_states"), 4.0, "{at}");
        assert_eq!(get("bits"), 2.0, "{at}");
        assert!(get("machine_fidelity") >= 0.99, "{at}");
        assert_eq!(get("found_minimum"), 1.0, "{at}");
        // The Moore view also holds the symbol just shown: at least 4 x 4.
        assert!(get("moore_states") >= 16.0, "{at}");
    }
}
