//! PPO as a learner: its whole minibatch loss (clipped surrogate, entropy, clipped
//! value loss, the penalty) has the gradient BPTT gives, checked by finite differences
//! in f64; the value is one more head output that evaluation ignores; a PPO run on a
//! task is deterministic and resumes bit for bit.

use crate::common::check_gradient;
use amr::env::tasks::TaskBatch;
use amr::policy::{ActionHead, Activation, Architecture, Categorical, Truncation};
use amr::scenario::{PpoConfig, Task};
use amr::train::group_lasso::{GroupWeight, Penalty};
use amr::train::{Actions, LearnerConfig, Ppo, Returns};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn learner(
    lambda: f64,
    clip_value: bool,
    gradient: Truncation,
) -> (Ppo<f64, Categorical>, TaskBatch) {
    let task = Task::TMaze { length: 3 };
    let arch = Architecture::with_memory_steps(
        task.obs_dim(),
        &[(4, Activation::Tanh)],
        3,
        Activation::Tanh,
        task.actions(),
        1,
    )
    .with_value_output();
    let mut rng = StdRng::seed_from_u64(11);
    let params: Vec<f64> = arch.init_params(&mut rng);
    let config = LearnerConfig {
        learning_rate: 0.01,
        lambda,
        gradient,
        logprob_after_end: false,
        update_first_memory: amr::scenario::FirstMemory::Rollout,
        penalty: Penalty::Subgradient,
        group_weight: GroupWeight::SqrtSize,
        returns: Returns::Trajectory,
    };
    let ppo = PpoConfig {
        minibatches: 2,
        clip: 0.2,
        clip_value,
        max_grad_norm: 1e9,
        entropy: 0.05,
        ..PpoConfig::default()
    };
    let batch = 8;
    let env = TaskBatch::new(task, batch, &mut rng);
    let learner = Ppo::new(
        arch,
        params,
        Categorical { n: task.actions() },
        (config, ppo),
        vec![0.0; 3],
        batch,
        task.horizon(),
        10,
    );
    (learner, env)
}

#[test]
fn the_ppo_minibatch_gradient_matches_finite_differences() {
    // Full BPTT: the one-step reach is the gradient of another (detached-memory)
    // objective, which tests/gradients.rs checks on the same backward pass.
    for (lambda, clip_value, gradient) in [
        (0.0, false, Truncation::Full),
        (0.05, true, Truncation::Full),
    ] {
        let (mut l, mut env) = learner(lambda, clip_value, gradient);
        let mut rng = StdRng::seed_from_u64(5);
        l.roll_out(&mut env, Actions::Sample(&mut rng));
        l.estimate_advantages();
        // Move the parameters off the rollout's, so that ratios leave 1 and some are
        // clipped, as in every update after the first.
        let mut p = l.params.clone();
        for w in &mut p {
            *w += 0.3 * (rng.random::<f64>() - 0.5);
        }
        l.params = p.clone();
        let episodes = [0, 2, 5, 7];
        let stats = l.minibatch_gradient(&episodes);
        assert!(stats.clip_fraction > 0.0, "some ratio is clipped");
        let analytic = l.grad().to_vec();
        let cfg = l.ppo.clone();
        let loss = |l: &mut Ppo<f64, Categorical>, q: &[f64]| {
            l.params = q.to_vec();
            let s = l.minibatch_gradient(&episodes);
            s.policy_loss - cfg.entropy * s.entropy + cfg.value * s.value_loss + l.penalty.value(q)
        };
        let name = format!("PPO loss, lambda {lambda}, clip_value {clip_value}, {gradient:?}");
        check_gradient(&name, &p, &analytic, |q| loss(&mut l, q), 1e-4);
    }
}

#[test]
fn the_value_output_is_a_last_head_row_that_the_action_head_ignores() {
    let plain = Architecture::with_memory_steps(4, &[], 3, Activation::Tanh, 3, 1);
    let with = plain.clone().with_value_output();
    assert_eq!(with.head_dim(), 4);
    assert_eq!(with.num_params, plain.num_params + 3 + 1);
    let head = Categorical { n: 3 };
    let z = [0.3, -1.0, 2.0];
    let zv = [0.3, -1.0, 2.0, 123.0];
    assert_eq!(head.mode(&zv), head.mode(&z));
    assert_eq!(head.log_prob(&zv, 1), head.log_prob(&z, 1));
    assert_eq!(head.entropy(&zv), head.entropy(&z));
    let mut dz = [0.0; 4];
    head.add_grad_log_prob(&zv, 2, 1.0, &mut dz);
    assert_eq!(dz[3], 0.0);
}

/// A PPO run on a task, stopped after every epoch and resumed, ends with the results
/// and the checkpoints of a run never stopped; on two threads it gives the same again.
#[test]
fn a_ppo_run_resumes_bit_for_bit_and_is_the_same_on_any_thread_count() {
    use amr::kinds::run_scenario;
    use amr::run::{RunOptions, Verbosity};
    use amr::train::StopFlag;
    let dir = crate::common::TempDir::new("ppo-resume");
    let setup = |name: &str| {
        let text = format!(
            "name = \"{name}\"\ndescription = \"t\"\nfirst_seed = 2\n[tasks]\ntask = \"tmaze\"\nlength = 3\n[tasks.evaluate]\nepisodes = 8\nfresh_episodes = 8\n[policy]\nmemory_dim = 4\n[train]\nepochs = 6\nrollouts = 8\nlearning_rate = 0.01\nlambda = 0.01\nlearner = \"ppo\"\npenalty = \"proximal-adam-averaged\"\ncheckpoint_every = 2\n[train.ppo]\nminibatches = 2\n"
        );
        let mut s = amr::scenario::parse(&text, &dir.path().join(format!("{name}.toml"))).unwrap();
        s.checkpoints = dir.path().join(name);
        s.record.path = dir.path().join(format!("{name}.rrd"));
        s
    };
    let quiet = |threads| RunOptions {
        verbosity: Verbosity::Quiet,
        threads,
        ..Default::default()
    };
    let whole = setup("whole");
    let reference = run_scenario(&whole, &quiet(1)).unwrap();
    let parts = setup("parts");
    let mut stops = 0;
    let last = loop {
        let stop = StopFlag::manual();
        stop.request();
        match run_scenario(&parts, &RunOptions { stop, ..quiet(1) }) {
            Err(amr::Error::Interrupted { .. }) => {
                stops += 1;
                assert!(stops < 50, "the run never finished");
            }
            Ok(summary) => break summary,
            Err(e) => panic!("{e}"),
        }
    };
    assert!(
        stops >= 2 * 5,
        "every epoch of both jobs stopped once: {stops}"
    );
    assert_eq!(last.results, reference.results);
    let two = setup("two");
    assert_eq!(
        run_scenario(&two, &quiet(2)).unwrap().results,
        reference.results
    );
    let key = amr::kinds::training_key(&whole, amr::scenario::Method::Amr);
    assert!(key.contains("train.learner = \"ppo\"\n"), "{key}");
    assert!(key.contains("train.ppo.minibatches = 2\n"), "{key}");
    assert!(!key.contains("train.returns"), "{key}");
}

#[test]
fn ppo_settings_out_of_place_are_refused_naming_the_key() {
    let path = std::path::Path::new("scenarios/tasks/bad.toml");
    for (train, key, words) in [
        ("[train.ppo]\nclip = 0.2", "train.ppo", "learner = \"ppo\""),
        (
            "learner = \"ppo\"\nrollouts = 10\n[train.ppo]\nminibatches = 4",
            "train.ppo.minibatches",
            "divide",
        ),
        (
            "learner = \"ppo\"\nreturns = \"discounted\"",
            "train.returns",
            "reinforce",
        ),
        (
            "learner = \"ppo\"\n[train.ppo]\ngamma = 1.5",
            "train.ppo.gamma",
            "[0, 1]",
        ),
        (
            "learner = \"sac\"",
            "learner",
            "expected `reinforce` or `ppo`",
        ),
    ] {
        let text = format!(
            "name = \"bad\"\ndescription = \"bad\"\n[tasks]\ntask = \"parity\"\n[train]\n{train}\n"
        );
        let err = amr::scenario::parse(&text, path)
            .expect_err(train)
            .to_string();
        assert!(err.contains("scenarios/tasks/bad.toml"), "{err}");
        assert!(err.contains(key) && err.contains(words), "{train}: {err}");
    }
    let vision =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/vision-quick.toml");
    let (mut table, _) = amr::scenario::merged_table(&vision).unwrap();
    let err = amr::scenario::set_key(&mut table, "train.learner", toml::Value::from("ppo"))
        .map_err(|e| e.to_string())
        .and_then(|_| {
            amr::scenario::from_table(table, &vision)
                .map(|_| ())
                .map_err(|e| e.to_string())
        })
        .expect_err("PPO on vision");
    assert!(
        err.contains("train.learner") && err.contains("[vision]"),
        "{err}"
    );
}
