//! Finite-difference checks, in f64, of every hand-written gradient.

use crate::common::{check_gradient, ScriptedEnv};
use amr::env::{Env, GridBatch};
use amr::linalg::Real;
use amr::policy::{forward_step, Tape};
use amr::policy::{ActionHead, Activation, Architecture, Categorical, Gaussian, Truncation};
use amr::scenario::{Border, GridConfig};
use amr::train::group_lasso::GroupWeight;
use amr::train::reinforce::normalised_costs;
use amr::train::{group_lasso, Actions, Learner, LearnerConfig, Reinforce};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// The paper's grid with a wall border and one obstacle, so that collisions happen.
fn grid_config() -> GridConfig {
    GridConfig {
        obstacles: vec![[3, 3]],
        border: Border::Wall,
        ..crate::common::paper_grid()
    }
}

/// A learner with learning rate 0.1 (the update itself is not exercised here), counting
/// the log-probabilities after each episode's end or not.
#[allow(clippy::too_many_arguments)]
fn new_learner<R: Real, H: ActionHead>(
    arch: Architecture,
    params: Vec<R>,
    head: H,
    lambda: f64,
    gradient: Truncation,
    initial: Vec<R>,
    batch: usize,
    horizon: usize,
    logprob_after_end: bool,
) -> Reinforce<R, H> {
    Reinforce::new(
        arch,
        params,
        head,
        LearnerConfig {
            logprob_after_end,
            update_first_memory: amr::scenario::FirstMemory::Rollout,
            penalty: amr::train::group_lasso::Penalty::Subgradient,
            group_weight: Default::default(),
            returns: amr::train::Returns::Trajectory,
            learning_rate: 0.1,
            lambda,
            gradient,
        },
        initial,
        batch,
        horizon,
    )
}

#[allow(clippy::too_many_arguments)]
/// Builds a learner, samples one batch, then checks the gradient of the objective
/// on exactly that batch (replayed) against finite differences; `after_end` counts
/// the log-probabilities after each episode's end.
fn check_learner<E: Env, H: ActionHead<Action = E::Action>>(
    name: &str,
    arch: Architecture,
    head: H,
    env: &mut E,
    initial: Vec<f64>,
    lambda: f64,
    gradient: Truncation,
    seed: u64,
    after_end: bool,
) {
    let mut rng = StdRng::seed_from_u64(seed);
    let params = arch.init_params::<f64>(&mut rng);
    let (batch, horizon) = (env.batch(), env.horizon());
    let mut learner = new_learner(
        arch,
        params.clone(),
        head,
        lambda,
        gradient,
        initial,
        batch,
        horizon,
        after_end,
    );
    learner.gradient(env, Actions::Sample(&mut rng));
    let actions = learner.rollouts().actions.clone();
    let chosen = learner.rollouts().live.iter().filter(|&&c| c).count();
    assert!(
        chosen > 0,
        "{name}: the batch should contain policy actions"
    );
    learner.gradient(env, Actions::<StdRng, _>::Replay(&actions));
    let analytic = learner.grad().to_vec();
    check_gradient(
        name,
        &params,
        &analytic,
        |p| {
            learner.params.copy_from_slice(p);
            let s = learner.gradient(env, Actions::<StdRng, _>::Replay(&actions));
            learner.objective(s)
        },
        1e-5,
    );
}

#[test]
fn memory_layer_and_head_one_step() {
    let g = GridConfig {
        horizon: 1,
        ..grid_config()
    };
    let arch = Architecture::new(5, &[], 6, Activation::Softmax { beta: 3.0 }, 5);
    let mut env = GridBatch::new(&g, 16);
    let mut init = vec![0.0; 6];
    init[0] = 1.0;
    check_learner(
        "grid memory layer + head, T=1",
        arch,
        Categorical { n: 5 },
        &mut env,
        init,
        0.0,
        Truncation::Full,
        1,
        false,
    );
}

#[test]
fn grid_bptt_surrogate_with_penalty() {
    let arch = Architecture::new(5, &[], 10, Activation::Softmax { beta: 2.0 }, 5);
    let mut env = GridBatch::new(&grid_config(), 12);
    let mut init = vec![0.0; 10];
    init[0] = 1.0;
    check_learner(
        "grid surrogate, BPTT over 8 steps, lambda 0.1",
        arch,
        Categorical { n: 5 },
        &mut env,
        init,
        0.1,
        Truncation::Full,
        2,
        false,
    );
}

/// The maze's Gaussian head (mean scale 20, variance floor 1e-3).
fn maze_gaussian() -> Gaussian {
    Gaussian {
        mean_scale: 20.0,
        min_variance: 1e-3,
    }
}

fn maze_like_arch() -> Architecture {
    Architecture::new(
        4,
        &[(7, Activation::Elu), (6, Activation::Tanh)],
        5,
        Activation::Tanh,
        2,
    )
}

#[test]
fn time_varying_grid_memory_bptt_with_penalty() {
    let g = grid_config();
    let arch =
        Architecture::with_memory_steps(5, &[], 4, Activation::Softmax { beta: 2.0 }, 5, g.horizon);
    assert_eq!(arch.memory_inputs(), g.horizon * 9);
    let mut env = GridBatch::new(&g, 16);
    let mut init = vec![0.0; 4];
    init[0] = 1.0;
    check_learner(
        "grid memory, one W_m_t per step, BPTT, lambda 0.1",
        arch,
        Categorical { n: 5 },
        &mut env,
        init,
        0.1,
        Truncation::Full,
        5,
        false,
    );
}

/// Fewer memory matrices than steps: the last one serves every later step, so its
/// gradient sums over those steps.
#[test]
fn time_varying_maze_cell_with_fewer_matrices_than_steps() {
    let mut env: ScriptedEnv<f64> = ScriptedEnv::new(6, 5, 4, 7);
    let arch = Architecture::with_memory_steps(
        4,
        &[(7, Activation::Elu), (6, Activation::Tanh)],
        5,
        Activation::Tanh,
        2,
        3,
    );
    check_learner(
        "ELU/tanh cell, 3 memory matrices over 5 steps, BPTT, lambda 0.5",
        arch,
        maze_gaussian(),
        &mut env,
        vec![0.0; 5],
        0.5,
        Truncation::Full,
        4,
        false,
    );
}

/// A time-varying memory whose matrices are all equal is the time-invariant network:
/// the same rollout, and the tied weight's gradient is the sum of the per-step ones.
#[test]
fn equal_memory_matrices_are_the_time_invariant_network() {
    let (batch, horizon, steps) = (6, 5, 5);
    let hidden = [(7, Activation::Elu), (6, Activation::Tanh)];
    let one = Architecture::new(4, &hidden, 5, Activation::Tanh, 2);
    let many = Architecture::with_memory_steps(4, &hidden, 5, Activation::Tanh, 2, steps);
    let p1 = one.init_params::<f64>(&mut StdRng::seed_from_u64(9));
    let (w1, wt) = (one.memory_weights(), many.memory_weights());
    let inputs = one.memory_inputs();
    let mut pt = vec![0.0; many.num_params];
    pt[..w1.start].copy_from_slice(&p1[..w1.start]);
    for (r, row) in p1[w1.clone()].chunks_exact(inputs).enumerate() {
        for s in 0..steps {
            let at = wt.start + r * inputs * steps + s * inputs;
            pt[at..at + inputs].copy_from_slice(row);
        }
    }
    pt[wt.end..].copy_from_slice(&p1[w1.end..]);
    let head = maze_gaussian();
    let run = |arch: Architecture, params: Vec<f64>| {
        let mut env: ScriptedEnv<f64> = ScriptedEnv::new(batch, horizon, 4, 3);
        let mut learner = new_learner(
            arch,
            params,
            head,
            0.0,
            Truncation::Full,
            vec![0.0; 5],
            batch,
            horizon,
            false,
        );
        let loss = learner.gradient(&mut env, Actions::Sample(&mut StdRng::seed_from_u64(1)));
        let actions = learner.rollouts().actions.clone();
        (loss, actions, learner.grad().to_vec())
    };
    let (loss1, actions1, g1) = run(one, p1);
    let (loss_t, actions_t, gt) = run(many, pt);
    assert_eq!(
        actions1, actions_t,
        "equal matrices sample the same actions"
    );
    assert_eq!(loss1, loss_t);
    assert!(g1[w1.clone()].iter().any(|g| g.abs() > 1e-3));
    for (i, &g) in g1[w1.clone()].iter().enumerate() {
        let (r, c) = (i / inputs, i % inputs);
        let sum: f64 = (0..steps)
            .map(|s| gt[wt.start + r * inputs * steps + s * inputs + c])
            .sum();
        assert!((g - sum).abs() < 1e-12, "W_m[{r}][{c}]: {g} vs sum {sum}");
    }
    for (a, b) in g1[..w1.start].iter().zip(&gt[..wt.start]) {
        assert!((a - b).abs() < 1e-12);
    }
    for (a, b) in g1[w1.end..].iter().zip(&gt[wt.end..]) {
        assert!((a - b).abs() < 1e-12);
    }
}

#[test]
fn recurrent_elu_tanh_cell_with_gaussian_head_bptt() {
    let mut env: ScriptedEnv<f64> = ScriptedEnv::new(6, 5, 4, 7);
    check_learner(
        "ELU/tanh cell + Gaussian head, BPTT over 5 steps, lambda 0.5",
        maze_like_arch(),
        maze_gaussian(),
        &mut env,
        vec![0.0; 5],
        0.5,
        Truncation::Full,
        3,
        false,
    );
}

/// With `logprob_after_end` the steps after an episode ended count too (the authors'
/// loss): BPTT must run through those steps, and the gradient still matches finite
/// differences of that larger objective.
#[test]
fn logprob_after_end_counts_the_finished_steps_and_its_gradient_checks() {
    let head = maze_gaussian();
    let mut env: ScriptedEnv<f64> = ScriptedEnv::new(6, 5, 4, 7);
    check_learner(
        "ELU/tanh cell, full BPTT, log-probabilities after the end",
        maze_like_arch(),
        head,
        &mut env,
        vec![0.0; 5],
        0.5,
        Truncation::Full,
        3,
        true,
    );
    // The two objectives differ exactly where episodes have ended.
    let grads: Vec<Vec<f64>> = [false, true]
        .into_iter()
        .map(|after_end| {
            let mut env: ScriptedEnv<f64> = ScriptedEnv::new(6, 5, 4, 7);
            let mut rng = StdRng::seed_from_u64(3);
            let arch = maze_like_arch();
            let params = arch.init_params::<f64>(&mut rng);
            let mut l = new_learner(
                arch,
                params,
                head,
                0.5,
                Truncation::Full,
                vec![0.0; 5],
                6,
                5,
                after_end,
            );
            l.gradient(&mut env, Actions::Sample(&mut rng));
            let r = l.rollouts();
            let finished = (0..r.live.len()).filter(|&k| !r.live[k]).count();
            assert!(
                finished > 0,
                "the scripted batch has episodes that end early"
            );
            let drawn = (0..r.live.len()).filter(|&k| r.policy_acts(k)).count();
            assert_eq!(
                drawn,
                if after_end {
                    r.live.len()
                } else {
                    r.live.len() - finished
                }
            );
            l.grad().to_vec()
        })
        .collect();
    assert_ne!(
        grads[0], grads[1],
        "counting the finished steps changes the gradient"
    );
}

/// The one-step variant is the exact gradient of a different objective: every
/// `log pi(u_t | q(y_t, m_{t-1}))` evaluated with the *recorded* `m_{t-1}` held fixed.
#[test]
fn one_step_truncation_is_the_gradient_with_detached_memory() {
    one_step_check(1);
    // With one memory matrix per step (fewer than the 4 steps: the last serves two).
    one_step_check(3);
}

/// `W_m_t` of a time-varying network as the one memory matrix of `one`, the
/// time-invariant network of the same widths (the other layers copied as they are).
fn memory_at_step(arch: &Architecture, one: &Architecture, p: &[f64], t: usize) -> Vec<f64> {
    let (wm, w1) = (arch.memory_weights(), one.memory_weights());
    let (inputs, s) = (
        one.memory_inputs(),
        arch.layers[arch.memory_layer()].step_index(t),
    );
    let mut q = vec![0.0; one.num_params];
    q[..w1.start].copy_from_slice(&p[..wm.start]);
    for (r, row) in q[w1.clone()].chunks_exact_mut(inputs).enumerate() {
        let at = wm.start + r * inputs * arch.memory_steps() + s * inputs;
        row.copy_from_slice(&p[at..at + inputs]);
    }
    q[w1.end..].copy_from_slice(&p[wm.end..]);
    q
}

fn one_step_check(memory_steps: usize) {
    let hidden = [(7, Activation::Elu), (6, Activation::Tanh)];
    let arch = Architecture::with_memory_steps(4, &hidden, 5, Activation::Tanh, 2, memory_steps);
    let one = Architecture::new(4, &hidden, 5, Activation::Tanh, 2);
    let head = maze_gaussian();
    let (batch, horizon) = (5, 4);
    let mut env: ScriptedEnv<f64> = ScriptedEnv::new(batch, horizon, 4, 11);
    let mut rng = StdRng::seed_from_u64(5);
    let params = arch.init_params::<f64>(&mut rng);
    let mut learner = new_learner(
        arch.clone(),
        params.clone(),
        head,
        0.0,
        Truncation::OneStep,
        vec![0.0; 5],
        batch,
        horizon,
        false,
    );
    learner.gradient(&mut env, Actions::Sample(&mut rng));
    let actions = learner.rollouts().actions.clone();
    let chosen = learner.rollouts().live.clone();
    learner.gradient(&mut env, Actions::<StdRng, _>::Replay(&actions));
    let analytic = learner.grad().to_vec();

    // The recorded memories under the base parameters.
    let obs_at = |t: usize| -> Vec<f64> {
        (0..batch)
            .flat_map(|i| {
                let k = (i * horizon + t) * 4;
                env.observations[k..k + 4]
                    .iter()
                    .map(|&v| v as f64)
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    let mut tape = Tape::new(&arch, batch, horizon);
    tape.reset(&arch, &params, &vec![0.0; batch * 5]);
    for t in 0..horizon {
        forward_step(&arch, &mut tape, &obs_at(t), &vec![true; batch]);
    }
    let recorded: Vec<Vec<f64>> = (0..horizon)
        .map(|t| {
            if t == 0 {
                vec![0.0; batch * 5]
            } else {
                tape.memory(&arch, t - 1).to_vec()
            }
        })
        .collect();
    let mut weights = vec![0.0; batch];
    normalised_costs(&env.costs, &mut weights);
    check_gradient(
        &format!("one-step truncation, {memory_steps} memory matrices"),
        &params,
        &analytic,
        |p| {
            let mut loss = 0.0;
            for t in 0..horizon {
                // Step t alone, from the recorded memory, with step t's weights.
                let q = memory_at_step(&arch, &one, p, t);
                let mut single = Tape::new(&one, batch, 1);
                single.reset(&one, &q, &recorded[t]);
                let z = forward_step(&one, &mut single, &obs_at(t), &vec![true; batch]).to_vec();
                for i in 0..batch {
                    if chosen[t * batch + i] {
                        let lp: f64 = head.log_prob(&z[i * 2..i * 2 + 2], actions[t * batch + i]);
                        loss += lp * weights[i] / batch as f64;
                    }
                }
            }
            loss
        },
        1e-5,
    );
    // And it is not the full gradient (the chain matters here).
    let mut full = new_learner(
        arch,
        params,
        head,
        0.0,
        Truncation::Full,
        vec![0.0; 5],
        batch,
        horizon,
        false,
    );
    full.gradient(&mut env, Actions::<StdRng, _>::Replay(&actions));
    let diff: f64 = full
        .grad()
        .iter()
        .zip(&analytic)
        .map(|(a, b)| (a - b).abs())
        .sum();
    assert!(diff > 1e-6, "one-step and full BPTT gradients coincide");
}

#[test]
fn group_lasso_penalty_gradient() {
    let mut rng = StdRng::seed_from_u64(9);
    let (rows, cols) = (4, 6);
    let w: Vec<f64> = (0..rows * cols)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let lambda = 0.7;
    for (weight, name) in [
        (GroupWeight::SqrtSize, "lambda sqrt(g) ||W||_2,1"),
        (GroupWeight::One, "lambda ||W||_2,1"),
    ] {
        let mut g = vec![0.0; w.len()];
        group_lasso::add_gradient(&w, cols, lambda, weight, &mut g);
        check_gradient(
            name,
            &w,
            &g,
            |p| lambda * group_lasso::weighted(p, cols, weight),
            1e-6,
        );
    }
    // The documented subgradient at a dead row is 0.
    let mut dead = w.clone();
    dead[..cols].iter_mut().for_each(|v| *v = 0.0);
    let mut g = vec![0.0; w.len()];
    group_lasso::add_gradient(&dead, cols, lambda, GroupWeight::SqrtSize, &mut g);
    assert!(g[..cols].iter().all(|&v| v == 0.0));
    let expected = (cols as f64).sqrt()
        * (0..rows)
            .map(|r| {
                w[r * cols..(r + 1) * cols]
                    .iter()
                    .map(|v| v * v)
                    .sum::<f64>()
                    .sqrt()
            })
            .sum::<f64>();
    assert!((group_lasso::value(&w, cols) - expected).abs() < 1e-12);
    let unweighted = group_lasso::weighted(&w, cols, GroupWeight::One);
    assert!((unweighted * (cols as f64).sqrt() - expected).abs() < 1e-12);
}

#[test]
fn action_head_log_prob_gradients() {
    let z = [0.3, -1.2, 0.8, 0.1, -0.4];
    let cat = Categorical { n: 5 };
    for u in 0..5 {
        let mut g = vec![0.0; 5];
        cat.add_grad_log_prob(&z, u, 1.0, &mut g);
        check_gradient(
            &format!("categorical, u = {u}"),
            &z,
            &g,
            |p| cat.log_prob(p, u),
            1e-6,
        );
    }
    // Log-sum-exp keeps beta=100-sized logits finite.
    let big = [1000.0, -1000.0, 999.0, 0.0, 0.0];
    let lp: f64 = cat.log_prob(&big, 2);
    // log p(u=2) = 999 - (1000 + ln(1 + e^-1)) = -1 - ln(1 + e^-1).
    let expected = -1.0 - (1.0 + (-1.0f64).exp()).ln();
    assert!(
        lp.is_finite() && (lp - expected).abs() < 1e-9,
        "log p = {lp}"
    );
    let gauss = maze_gaussian();
    let z = [0.05, -0.7];
    for u in [-3.0, 0.4, 2.5] {
        let mut g = vec![0.0; 2];
        gauss.add_grad_log_prob(&z, u, 1.0, &mut g);
        check_gradient(
            &format!("gaussian, u = {u}"),
            &z,
            &g,
            |p| gauss.log_prob(p, u),
            1e-6,
        );
    }
}

/// A batch shape and when each of its episodes ends.
struct BatchCase {
    batch: usize,
    horizon: usize,
    ends_at: Vec<usize>,
}

impl BatchCase {
    /// 7 x 5 rows, episodes ending at every step; with 3 shards, rows 2-3 are all
    /// finished from step 3.
    fn ragged() -> Self {
        BatchCase {
            batch: 7,
            horizon: 5,
            ends_at: vec![5, 1, 3, 2, 1, 4, 5],
        }
    }

    /// 40 x 20 = 800 rows, more than three weight-gradient blocks of 256: the first
    /// block is all live (every episode runs for 7 to 12 steps), the second mixed, the
    /// last two all finished.
    fn long() -> Self {
        BatchCase {
            batch: 40,
            horizon: 20,
            ends_at: (0..40).map(|i| 7 + (i * 5) % 6).collect(),
        }
    }
}

/// One sampled batch's loss bits, actions and gradient bits with `shards` threads,
/// skipping the steps after an episode ends unless `compute_finished`.
fn sharded_run<R: Real>(
    case: &BatchCase,
    shards: usize,
    compute_finished: bool,
    memory_steps: usize,
) -> (u64, Vec<f64>, Vec<u64>) {
    // Wide enough that the weight-gradient products are split across threads too.
    let arch = Architecture::with_memory_steps(
        4,
        &[(96, Activation::Elu), (64, Activation::Tanh)],
        40,
        Activation::Tanh,
        2,
        memory_steps,
    );
    let head = maze_gaussian();
    let (batch, horizon) = (case.batch, case.horizon);
    let params = arch.init_params::<R>(&mut StdRng::seed_from_u64(21));
    let mut env: ScriptedEnv<f64> = ScriptedEnv::new(batch, horizon, 4, 13);
    env.ends_at = case.ends_at.clone();
    let mut learner = new_learner(
        arch,
        params,
        head,
        0.5,
        Truncation::Full,
        vec![R::ZERO; 40],
        batch,
        horizon,
        false,
    )
    .with_shards(shards);
    if compute_finished {
        learner = learner.computing_finished_episodes();
    }
    let loss = learner.gradient(&mut env, Actions::Sample(&mut StdRng::seed_from_u64(8)));
    let grad = learner
        .grad()
        .iter()
        .map(|g| g.to_f64().to_bits())
        .collect();
    (loss.to_bits(), learner.rollouts().actions.clone(), grad)
}

/// Row shards run the forward and backward passes of one batch on several threads,
/// and the steps after an episode has ended are skipped (in the weight gradients too,
/// block by block): the sampled actions, the loss and the gradient are bit-identical
/// for any shard count and with those steps computed, in f64 and in the f32 that
/// training uses, with one memory matrix or one per step.
#[test]
fn sharded_and_skipping_batches_give_the_same_rollout_and_gradient() {
    for (case, run, memory_steps) in [
        (
            BatchCase::ragged(),
            sharded_run::<f64> as fn(&BatchCase, usize, bool, usize) -> _,
            1,
        ),
        (BatchCase::ragged(), sharded_run::<f32>, 1),
        (BatchCase::long(), sharded_run::<f64>, 1),
        (BatchCase::long(), sharded_run::<f32>, 1),
        (BatchCase::long(), sharded_run::<f32>, 20),
        (BatchCase::ragged(), sharded_run::<f64>, 2),
    ] {
        let one = run(&case, 1, true, memory_steps);
        assert!(one.2.iter().any(|&g| f64::from_bits(g).abs() > 1e-6));
        for (shards, compute) in [(1, false), (2, true), (2, false), (3, true), (3, false)] {
            let how = format!(
                "{} x {} rows, {memory_steps} memory matrices, {shards} shards, finished episodes computed: {compute}",
                case.horizon, case.batch
            );
            let (loss, actions, grad) = run(&case, shards, compute, memory_steps);
            assert_eq!(actions, one.1, "sampled actions differ with {how}");
            assert_eq!(loss, one.0, "loss differs with {how}");
            for (i, (a, b)) in grad.iter().zip(&one.2).enumerate() {
                assert_eq!(a, b, "parameter {i} differs with {how}");
            }
        }
    }
}

/// A tape that skips finished episodes computes the live rows exactly as a full tape
/// does and leaves the finished ones at zero; a full tape computes every row.
#[test]
fn a_skipping_tape_computes_the_live_rows_only() {
    let arch = maze_like_arch();
    let (batch, horizon) = (4, 3);
    let params = arch.init_params::<f32>(&mut StdRng::seed_from_u64(2));
    let mut rng = StdRng::seed_from_u64(3);
    let obs: Vec<f32> = (0..batch * arch.obs_dim)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let live = [
        [true, true, true, true],
        [true, false, true, true],
        [false, false, true, true],
    ];
    let initial = vec![0.0; batch * arch.memory_dim];
    let mut full = Tape::new(&arch, batch, horizon);
    let mut skipping = Tape::new(&arch, batch, horizon);
    skipping.set_skip_finished(&arch, true);
    full.reset(&arch, &params, &initial);
    skipping.reset(&arch, &params, &initial);
    for mask in &live {
        forward_step(&arch, &mut full, &obs, mask);
        forward_step(&arch, &mut skipping, &obs, mask);
    }
    for (t, mask) in live.iter().enumerate() {
        for (i, &alive) in mask.iter().enumerate() {
            let (f, s) = (
                full.memory_row(&arch, t, i),
                skipping.memory_row(&arch, t, i),
            );
            assert!(
                f.iter().any(|&v| v != 0.0),
                "full tape: step {t}, rollout {i}"
            );
            if alive {
                assert_eq!(f, s, "live row: step {t}, rollout {i}");
                assert_eq!(full.head_row(&arch, t, i), skipping.head_row(&arch, t, i));
            } else {
                assert!(
                    s.iter().all(|&v| v == 0.0),
                    "finished row: step {t}, rollout {i}"
                );
            }
        }
    }
}

/// An episode cannot come back once its rows were skipped: there is no memory to
/// continue from, so the tape refuses.
#[test]
#[should_panic(expected = "an episode continued after it had finished")]
fn a_finished_episode_cannot_continue() {
    let arch = maze_like_arch();
    let params = arch.init_params::<f32>(&mut StdRng::seed_from_u64(2));
    let mut tape = Tape::new(&arch, 2, 2);
    tape.set_skip_finished(&arch, true);
    tape.reset(&arch, &params, &vec![0.0; 2 * arch.memory_dim]);
    let obs = vec![0.5; 2 * arch.obs_dim];
    forward_step(&arch, &mut tape, &obs, &[true, false]);
    forward_step(&arch, &mut tape, &obs, &[true, true]);
}

/// `L = sum_t sum_n <c_tn, head_tn>` of one batch replayed from `obs`, the rows of
/// rollout `n` live while `t < ends[n]` (finished rows have `c = 0`, as a learner's
/// head gradient has), on a tape that skips finished rows or computes them.
fn replayed_loss(
    arch: &Architecture,
    params: &[f64],
    obs: &[f64],
    c: &[f64],
    ends: &[usize],
    horizon: usize,
    skip: bool,
) -> (f64, Tape<f64>) {
    let b = ends.len();
    let mut tape = Tape::new(arch, b, horizon);
    tape.set_skip_finished(arch, skip);
    tape.reset(arch, params, &vec![0.1; b * arch.memory_dim]);
    let (nobs, hd) = (arch.obs_dim, arch.head_dim());
    let mut loss = 0.0;
    for t in 0..horizon {
        let live: Vec<bool> = ends.iter().map(|&e| t < e).collect();
        let head = forward_step(
            arch,
            &mut tape,
            &obs[t * b * nobs..(t + 1) * b * nobs],
            &live,
        );
        let ct = &c[t * b * hd..(t + 1) * b * hd];
        loss += head.iter().zip(ct).map(|(h, c)| h * c).sum::<f64>();
    }
    (loss, tape)
}

/// BPTT's gradient with respect to every step's observation, `dL/dy_t`, against
/// finite differences over several steps: an ELU/tanh cell (the maze's shape) and the
/// grid's softmax memory with one matrix per step, each on a full tape and on one that
/// skips finished episodes (some end early), with the exact gradient through the chain.
#[test]
fn bptt_gives_the_gradient_with_respect_to_every_observation() {
    use amr::policy::{backward, observation_gradient, Workspace};
    let archs = [
        maze_like_arch(),
        amr::policy::paper::grid_network_over(4, 5, 2.0, 3, 3),
    ];
    let (b, horizon) = (4, 5);
    let ends = [5, 3, 1, 4];
    for arch in archs {
        for skip in [false, true] {
            let mut rng = StdRng::seed_from_u64(17);
            let params = arch.init_params::<f64>(&mut rng);
            let (nobs, hd) = (arch.obs_dim, arch.head_dim());
            let obs: Vec<f64> = (0..horizon * b * nobs)
                .map(|_| rng.random_range(-1.0..1.0))
                .collect();
            let mut c: Vec<f64> = (0..horizon * b * hd)
                .map(|_| rng.random_range(-1.0..1.0))
                .collect();
            for t in 0..horizon {
                for (n, &e) in ends.iter().enumerate() {
                    if t >= e {
                        c[(t * b + n) * hd..(t * b + n + 1) * hd].fill(0.0);
                    }
                }
            }
            let (_, tape) = replayed_loss(&arch, &params, &obs, &c, &ends, horizon, skip);
            let mut ws = Workspace::new(&arch, b, horizon);
            let mut grad = vec![0.0; arch.num_params];
            backward(&arch, &tape, &c, Truncation::Full, &mut ws, &mut grad);
            let mut dy = vec![0.0; horizon * b * nobs];
            observation_gradient(&arch, &tape, &ws, &mut dy);
            let name = format!(
                "dL/dy_t, {} layers, skip finished {skip}",
                arch.layers.len()
            );
            check_gradient(
                &name,
                &obs,
                &dy,
                |o| replayed_loss(&arch, &params, o, &c, &ends, horizon, skip).0,
                1e-5,
            );
            // Finished rows get exactly zero.
            for t in 0..horizon {
                for (n, &e) in ends.iter().enumerate() {
                    if t >= e {
                        let row = &dy[(t * b + n) * nobs..(t * b + n + 1) * nobs];
                        assert!(row.iter().all(|&v| v == 0.0), "{name}: t {t} row {n}");
                    }
                }
            }
        }
    }
}

/// A convolutional encoder in front of a tanh cell with a two-dimensional Gaussian
/// head: the gradient through the convolutions, the features and 4 steps of the
/// memory chain (episodes ending early, so the skipping tape is exercised) matches
/// finite differences for every parameter, the encoder's included.
#[test]
fn cnn_encoder_in_front_of_the_cell_bptt_over_several_steps() {
    use amr::policy::conv::ConvSpec;
    use amr::policy::GaussianPair;
    let arch = Architecture::new(6, &[(5, Activation::Tanh)], 4, Activation::Tanh, 4)
        .with_cnn(
            [8, 8, 2],
            &[
                ConvSpec {
                    filters: 3,
                    kernel: 3,
                    stride: 2,
                },
                ConvSpec {
                    filters: 2,
                    kernel: 2,
                    stride: 1,
                },
            ],
            Activation::Tanh,
        )
        .unwrap();
    assert_eq!(arch.raw_obs_dim(), 128);
    let cnn = arch.cnn().unwrap().clone();
    assert_eq!(cnn.params.end, arch.num_params);
    let head = vision_head();
    // The authors' tanh-squashed head, with a narrow log-std clip so that outputs can
    // fall outside it; and their split encoder: RGB and depth towers (ReLU features),
    // joined.
    let squashed = GaussianPair {
        squashed: Some([-0.05, 0.05]),
        ..head
    };
    let spec = amr::policy::cnn::CnnSpec {
        convs: cnn.towers[0].stack.convs.iter().map(|c| c.spec).collect(),
        split: amr::policy::cnn::TowerSplit::RgbDepth,
        tower_features: 3,
        activation: Activation::Tanh,
    };
    let towers = Architecture::new(6, &[(5, Activation::Tanh)], 4, Activation::Tanh, 4)
        .with_encoder([8, 8, 4], &spec)
        .unwrap();
    assert_eq!(towers.cnn().unwrap().towers.len(), 2);
    for (name, arch, head) in [
        (
            "CNN encoder + tanh cell + Gaussian pair",
            arch.clone(),
            head,
        ),
        (
            "CNN encoder + tanh cell + squashed Gaussian pair",
            arch,
            squashed,
        ),
        (
            "RGB and depth towers + tanh cell + Gaussian pair",
            towers,
            head,
        ),
    ] {
        let raw = arch.raw_obs_dim();
        let mut env: ScriptedEnv<[f64; 2]> = ScriptedEnv::new(4, 4, raw, 11);
        check_learner(
            &format!("{name}, BPTT over 4 steps, lambda 0.5"),
            arch,
            head,
            &mut env,
            vec![0.0; 4],
            0.5,
            Truncation::Full,
            5,
            false,
        );
    }
}

/// A readout between the memory and the head (dense ReLU, then tanh), without and
/// with an encoder in front: BPTT through it matches finite differences for every
/// parameter.
#[test]
fn a_readout_between_the_memory_and_the_head_bptt_over_several_steps() {
    use amr::policy::conv::ConvSpec;
    let head = vision_head();
    let dense = Architecture::new(6, &[(5, Activation::Tanh)], 4, Activation::Tanh, 4)
        .with_readout(&[(5, Activation::Relu), (3, Activation::Tanh)]);
    let cnn = Architecture::new(6, &[], 4, Activation::Tanh, 4)
        .with_readout(&[(5, Activation::Relu)])
        .with_cnn(
            [8, 8, 2],
            &[ConvSpec {
                filters: 3,
                kernel: 3,
                stride: 2,
            }],
            Activation::Relu,
        )
        .unwrap();
    for (name, arch, obs, episode_seed) in [
        (
            "dense cell + ReLU/tanh readout + Gaussian pair",
            dense,
            6,
            3,
        ),
        (
            "CNN (ReLU features) + tanh memory + ReLU readout + Gaussian pair",
            cnn,
            128,
            11,
        ),
    ] {
        let mut env: ScriptedEnv<[f64; 2]> = ScriptedEnv::new(4, 4, obs, episode_seed);
        check_learner(
            &format!("{name}, BPTT over 4 steps, lambda 0.5"),
            arch,
            head,
            &mut env,
            vec![0.0; 4],
            0.5,
            Truncation::Full,
            5,
            false,
        );
    }
}

/// The vision kind's two-command Gaussian head with tanh means.
fn vision_head() -> amr::policy::GaussianPair {
    amr::policy::GaussianPair {
        mean_scale: 1.0,
        min_variance: 0.01,
        tanh_mean: true,
        squashed: None,
    }
}

#[test]
fn gaussian_pair_log_prob_gradient() {
    use amr::policy::GaussianPair;
    for tanh_mean in [false, true] {
        let head = GaussianPair {
            mean_scale: 0.5,
            min_variance: 0.01,
            tanh_mean,
            squashed: None,
        };
        pair_gradient_matches(&head, &format!("gaussian pair, tanh mean {tanh_mean}"));
    }
}

/// `head`'s log-probability gradient at a fixed output against finite differences,
/// for two actions.
fn pair_gradient_matches(head: &amr::policy::GaussianPair, name: &str) {
    let z = [0.3, -0.8, -0.5, 0.2];
    for u in [[0.1, -2.0], [1.5, 0.4]] {
        let mut g = vec![0.0; 4];
        head.add_grad_log_prob(&z, u, 1.0, &mut g);
        check_gradient(
            &format!("{name}, u = {u:?}"),
            &z,
            &g,
            |p| head.log_prob(p, u),
            1e-6,
        );
    }
}

/// The authors' tanh-squashed Gaussian: its log-probability gradient matches finite
/// differences inside the log-std clip and is zero outside it; its density is that of
/// the command `tanh(u)` (it integrates to one over (-1, 1)) and stays finite where
/// `tanh(u)` rounds to 1.
#[test]
fn squashed_gaussian_pair_log_prob_gradient_and_density() {
    use amr::policy::GaussianPair;
    let head = GaussianPair {
        mean_scale: 7.0,
        min_variance: 3.0,
        tanh_mean: true,
        squashed: Some([-2.0, 0.5]),
    };
    // Log-stds inside the clip: finite differences agree.
    pair_gradient_matches(&head, "squashed gaussian pair");
    // Outside the clip the log-std passes no gradient.
    let mut g = vec![0.0; 4];
    head.add_grad_log_prob(&[0.3, -0.8, -3.0, 0.9], [0.1, -2.0], 1.0, &mut g);
    assert_eq!((g[2], g[3]), (0.0, 0.0), "{g:?}");
    assert!(g[0] != 0.0 && g[1] != 0.0, "{g:?}");
    // The density of the commands a = tanh(u) over (-1, 1)^2, by the midpoint rule in
    // each dimension (the two factor: the mass is S0 S1 / p(c) for any point c). Means
    // 0.35 and -1.05 (mean_scale 7): a density the rule resolves near +-1.
    let z = [0.05f64, -0.15, -0.3, 0.1];
    let n = 40_000;
    let h = 2.0 / n as f64;
    let at = |k: usize| (-1.0 + (k as f64 + 0.5) * h).atanh();
    let c = [0.2, -0.3];
    let p = |u: [f64; 2]| head.log_prob(&z, u).exp();
    let s0: f64 = (0..n).map(|k| p([at(k), c[1]]) * h).sum();
    let s1: f64 = (0..n).map(|k| p([c[0], at(k)]) * h).sum();
    let mass = s0 * s1 / p(c);
    assert!((mass - 1.0).abs() < 1e-3, "mass {mass}");
    assert!(head.log_prob(&z, [40.0, -40.0]).is_finite());
}
