//! Adam against a step computed by hand.

use amr::policy::Adam;

#[test]
fn adam_matches_hand_computed_steps() {
    let mut p = vec![1.0f64, -2.0];
    let mut adam = Adam::new(2, 0.1);
    // Step 1: m_hat = g and v_hat = g^2, so each parameter moves by lr * sign(g).
    adam.step(&mut p, &[0.5, -0.1]);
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
