//! Adam against a step computed by hand.

use amr::policy::Adam;

#[test]
fn adam_matches_hand_computed_steps() {
    let mut p = vec![1.0f64, -2.0];
    let mut adam = Adam::new(2, 0.1);
    // Step 1: m_hat = g and v_hat = g^2, so each parameter moves by lr * sign(g).
    adam.step(&mut p, &[0.5, -0.1]);
    // And the step's metric (sqrt(v_hat) + eps) / lr is |g| / lr.
    let metric = adam.metric(0..2);
    assert!(
        (metric[0] - 5.0).abs() < 1e-6 && (metric[1] - 1.0).abs() < 1e-6,
        "{metric:?}"
    );
    assert!((p[0] - 0.9).abs() < 1e-7, "{p:?}");
    assert!((p[1] + 1.9).abs() < 1e-7, "{p:?}");
    // Step 2, second parameter by hand: m = 0.9*(-0.01) + 0.1*0.3 = 0.021,
    // v = 0.999*1e-5 + 0.001*0.09 = 9.999e-5, m_hat = 0.021/0.19, v_hat = 9.999e-5/0.001999,
    // step = 0.1 * 0.1105263 / 0.2236522 = 0.0494190.
    adam.step(&mut p, &[0.5, 0.3]);
    assert!((p[0] - 0.8).abs() < 1e-7, "{p:?}");
    assert!((p[1] + 1.949419).abs() < 1e-6, "{p:?}");
    assert_eq!(adam.steps(), 2);
}

#[test]
fn the_group_soft_threshold_shrinks_rows_and_zeroes_the_small_ones() {
    use amr::train::group_lasso::prox;
    // Rows [3, 4] (norm 5), [0.6, 0.8] (norm 1), [0, 0]; threshold 1.
    let mut w = vec![3.0f64, 4.0, 0.6, 0.8, 0.0, 0.0];
    prox(&mut w, 2, 1.0);
    // 5 -> 4: scaled by 1 - 1/5 = 0.8; norm 1 <= 1: exactly zero; zero stays zero.
    let want = [2.4, 3.2, 0.0, 0.0, 0.0, 0.0];
    for (a, b) in w.iter().zip(want) {
        assert!((a - b).abs() < 1e-12, "{w:?}");
    }
    assert!(w[2..].iter().all(|&v| v == 0.0), "exact zeros: {w:?}");
    let mut w = vec![3.0f64, 4.0];
    prox(&mut w, 2, 6.0);
    assert_eq!(w, [0.0, 0.0]);
}

/// The proximal step in a diagonal metric: equal weights give the soft-threshold with
/// `tau / d`; a row is zero exactly when `||d z|| <= tau`; otherwise the result
/// satisfies the optimality condition `tau w / ||w|| + d (w - z) = 0`.
#[test]
fn the_scaled_group_soft_threshold_solves_its_problem() {
    use amr::train::group_lasso::{prox, prox_scaled};
    // Equal weights d = 2, tau = 2: the soft-threshold with threshold 1.
    let mut a = vec![3.0f64, 4.0, 0.3, 0.4];
    let mut b = a.clone();
    prox_scaled(&mut a, &[2.0; 4], 2, 2.0);
    prox(&mut b, 2, 1.0);
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() < 1e-12, "{a:?} vs {b:?}");
    }
    // ||d z|| = ||[1 * 0.6, 4 * 0.2]|| = 1 <= tau = 1: exactly zero; with tau = 0.99 not.
    let mut w = vec![0.6f64, 0.2];
    prox_scaled(&mut w, &[1.0, 4.0], 2, 1.0);
    assert_eq!(w, [0.0, 0.0]);
    let z = [0.6f64, 0.2];
    let d = [1.0, 4.0];
    let mut w = z.to_vec();
    prox_scaled(&mut w, &d, 2, 0.99);
    assert!(w.iter().all(|&v| v > 0.0), "{w:?}");
    // Unequal weights, a row well away from zero: check the optimality condition.
    let (z, d, tau) = ([3.0f64, -1.0, 0.5], [1.0, 10.0, 0.1], 2.0);
    let mut w = z.to_vec();
    prox_scaled(&mut w, &d, 3, tau);
    let norm = w.iter().map(|v| v * v).sum::<f64>().sqrt();
    for j in 0..3 {
        let residual = tau * w[j] / norm + d[j] * (w[j] - z[j]);
        assert!(residual.abs() < 1e-9, "coordinate {j}: {residual} ({w:?})");
    }
    // A heavier coordinate (d = 10) keeps more of itself than a light one (d = 0.1).
    assert!(w[1] / z[1] > w[2] / z[2], "{w:?}");
}

#[test]
fn proximal_penalty_gives_exact_zero_rows_that_stay_counted_the_same() {
    use amr::kinds::run_scenario;
    use amr::run::RunOptions;
    use amr::scenario;
    use amr::train::group_lasso::Penalty;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/grid.toml");
    let mut s = scenario::load(&path).unwrap();
    let dir = crate::common::TempDir::new("prox");
    s.record.path = dir.path().join("g.rrd");
    s.train.methods = vec![amr::scenario::Method::Amr];
    s.train.lambda = 1.0;
    s.train.penalty = Penalty::Proximal;
    s.seeds = amr::scenario::Seeds { start: 0, count: 2 };
    let options = RunOptions {
        verbosity: amr::run::Verbosity::Silent,
        ..Default::default()
    };
    run_scenario(&s, &options).unwrap();
    let curves =
        amr::record::reader::read_scalars(&s.record.path, "curves/effective_dims", "epoch")
            .unwrap();
    let mut checked = 0;
    for (entity, values) in curves {
        if !entity.contains("seed_") {
            continue;
        }
        // With exact zeros the 100x count stops moving once rows have died.
        let last: Vec<f64> = values.iter().rev().take(20).map(|(_, v)| *v).collect();
        assert!(last.iter().all(|&v| v == last[0]), "{entity}: {last:?}");
        assert!(last[0] < 10.0, "{entity}: some rows died ({})", last[0]);
        checked += 1;
    }
    assert_eq!(checked, 2);
}

/// The averaged zero test by hand (tau = 1, rows of two): a dead row comes back only
/// when the mean of its gradients since it died exceeds tau, and a row that is alive
/// before the step forgets its sum.
#[test]
fn a_dead_row_revives_only_when_its_mean_gradient_since_death_exceeds_the_threshold() {
    use amr::train::group_lasso::DeadRows;
    let mut dead = DeadRows::new(3, 2);
    let zero = [0.0f64; 6];
    // Row 0: gradient norm 3 > 1, and the prox moved it: revived, its sum forgotten.
    // Row 1: gradient norm exactly 1: held at zero although the prox moved it.
    // Row 2: alive before the step: untouched, no sum.
    let before = [0.0, 0.0, 0.0, 0.0, 0.7, 0.1];
    let mut w = [0.5, 0.0, 0.2, 0.2, 0.6, 0.1];
    dead.hold(&before, &mut w, &[3.0, 0.0, 0.6, 0.8, 9.0, 9.0], 1.0);
    assert_eq!(w, [0.5, 0.0, 0.0, 0.0, 0.6, 0.1]);
    assert_eq!(dead.state().1, [0, 1, 0]);
    assert_eq!(dead.state().0, [0.0, 0.0, 0.6, 0.8, 0.0, 0.0]);
    // Row 1 again, gradient [2, 0]: mean [1.3, 0.4], norm 1.36 > 1: revived.
    let mut w = [0.0, 0.0, 0.1, 0.1, 0.6, 0.1];
    let before = [0.0, 0.0, 0.0, 0.0, 0.6, 0.1];
    dead.hold(&before, &mut w, &[0.0, 0.0, 2.0, 0.0, 0.0, 0.0], 1.0);
    assert_eq!(w, [0.0, 0.0, 0.1, 0.1, 0.6, 0.1]);
    assert_eq!(dead.state().1, [1, 0, 0]);
    // Nine quiet epochs (0.1 each) on row 0, then one batch five times the threshold:
    // the mean (0.9 + 5) / 10 = 0.59 keeps it dead, where Adam's average would not.
    let mut dead = DeadRows::new(1, 2);
    for _ in 0..9 {
        let mut w = [0.3, 0.0];
        dead.hold(&zero[..2], &mut w, &[0.1, 0.0], 1.0);
        assert_eq!(w, [0.0, 0.0]);
    }
    let mut w = [0.3, 0.0];
    dead.hold(&zero[..2], &mut w, &[5.0, 0.0], 1.0);
    assert_eq!(w, [0.0, 0.0]);
    assert_eq!(dead.state().1, [10]);
    assert!((dead.state().0[0] - 5.9).abs() < 1e-12);
    // Where the prox itself kept the row at zero, the sum keeps growing.
    let mut w = [0.0, 0.0];
    dead.hold(&zero[..2], &mut w, &[30.0, 0.0], 1.0);
    assert_eq!((w, dead.state().1[0]), ([0.0, 0.0], 11));
    // Restoring checks the shape.
    let (sum, count) = (dead.state().0.to_vec(), dead.state().1.to_vec());
    let mut other = DeadRows::new(1, 2);
    other.restore(sum.clone(), count.clone()).unwrap();
    assert_eq!(other, dead);
    assert!(DeadRows::new(2, 2).restore(sum, count).is_err());
}

/// The penalty acts on a unit's group wherever its parameters lie: a unit owning two
/// scattered ranges is shrunk or zeroed as a whole, the same as the row-wise
/// routines on its gathered row, and the parameters outside every group are left alone.
#[test]
fn the_penalty_acts_on_scattered_groups_as_on_their_gathered_rows() {
    use amr::policy::MemoryGroups;
    use amr::train::group_lasso::{self, GroupLasso, GroupWeight, Penalty};
    // Unit 0: parameters 0..2 and 6; unit 1: 2..4 and 7. Parameters 4, 5 and 8 are not grouped.
    let groups = MemoryGroups::new(vec![vec![0..2, 6..7], vec![2..4, 7..8]]).unwrap();
    let params: Vec<f64> = vec![0.3, -0.4, 2.0, 1.0, 9.0, 9.0, 0.0, 2.0, 9.0];
    let mut lasso = GroupLasso::new(0.1, Penalty::Proximal, GroupWeight::One, groups.clone());
    let mut adam = Adam::new(params.len(), 1.0);
    let zero = vec![0.0; params.len()];
    let mut p = params.clone();
    // A zero gradient leaves Adam's step at zero: only the proximal step moves `p`.
    adam.step(&mut p, &zero);
    assert_eq!(p, params);
    lasso.after_step(&mut p, &zero, &adam, None);
    // Unit 0's norm is 0.5 > 0.1: shrunk by 1 - 0.1 / 0.5; unit 1's norm 3: by 1 - 0.1 / 3.
    let mut row = groups.gather(&params);
    group_lasso::prox(&mut row, 3, 0.1);
    assert_eq!(groups.gather(&p), row);
    assert!((p[0] - 0.3 * 0.8).abs() < 1e-12 && (p[7] - 2.0 * (1.0 - 0.1 / 3.0)).abs() < 1e-12);
    assert_eq!((p[4], p[5], p[8]), (9.0, 9.0, 9.0));
    // A threshold above unit 0's norm zeroes every one of its parameters, in both ranges.
    let mut strong = GroupLasso::new(0.6, Penalty::Proximal, GroupWeight::One, groups.clone());
    let mut q = params.clone();
    strong.after_step(&mut q, &zero, &adam, None);
    assert_eq!((q[0], q[1], q[6]), (0.0, 0.0, 0.0));
    assert!(q[2] != 0.0 && q[7] != 0.0);
    // The subgradient reaches every range of a group, and only those.
    let sub = GroupLasso::new(0.1, Penalty::Subgradient, GroupWeight::One, groups);
    let mut grad = vec![0.0; params.len()];
    sub.add_subgradient(&params, &mut grad);
    assert!((grad[0] - 0.1 * 0.3 / 0.5).abs() < 1e-12 && (grad[7] - 0.1 * 2.0 / 3.0).abs() < 1e-12);
    assert_eq!((grad[4], grad[5], grad[8]), (0.0, 0.0, 0.0));
    assert!((sub.value(&params) - 0.1 * 3.5).abs() < 1e-12);
}
