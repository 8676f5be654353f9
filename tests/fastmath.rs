//! The vectorised f32 activations against f64 references over their whole range.

use amr::fastmath;

/// Distance in units in the last place of `want` (rounded to f32).
fn ulps(got: f32, want: f64) -> f64 {
    let w = want as f32;
    let spacing = (f32::from_bits(w.abs().to_bits() + 1) - w.abs()) as f64;
    (got as f64 - want).abs() / spacing
}

/// Every 97th f32 from -20 to 20, plus the neighbourhood of 0 at all scales.
fn samples() -> Vec<f32> {
    let mut xs: Vec<f32> = (-20_000_000..=20_000_000)
        .step_by(97)
        .map(|i| i as f32 * 1e-6)
        .collect();
    for e in -40..0 {
        let x = 2f32.powi(e) * 1.37;
        xs.push(x);
        xs.push(-x);
    }
    xs
}

// Bounds from the construction, not from the measurement: expm1 is a Cody-Waite
// reduction plus a polynomial whose truncation error is below 1e-8, so its error is
// the rounding of a few operations, within 2 ulp; tanh = t / (t + 2) adds one rounding
// for the sum and one for the quotient: 2 + 0.5 + 0.5 ulp at the most.
const EXPM1_ULP: f64 = 2.0;
const TANH_ULP: f64 = 3.0;

/// Asserts that every `(x, got)` lies within `bound` ulp of `reference(x)`.
fn assert_within(
    name: &str,
    pairs: impl Iterator<Item = (f32, f32)>,
    reference: fn(f64) -> f64,
    bound: f64,
) {
    let (worst, at) = pairs
        .map(|(x, y)| (ulps(y, reference(x as f64)), x))
        .fold((0.0, 0.0f32), |a, b| if b.0 > a.0 { b } else { a });
    eprintln!("{name}: worst {worst} ulp at {at}");
    assert!(worst <= bound, "{name} off by {worst} ulp at {at}");
}

#[test]
fn tanh_is_within_three_ulp_and_saturates_to_one() {
    let xs = samples();
    let mut got = xs.clone();
    fastmath::tanh_in_place(&mut got);
    for (&x, &y) in xs.iter().zip(&got) {
        assert_eq!(y, fastmath::tanh(x), "slice and scalar forms differ at {x}");
    }
    assert_within("tanh", xs.iter().copied().zip(got), f64::tanh, TANH_ULP);
    assert_eq!(fastmath::tanh(30.0), 1.0);
    assert_eq!(fastmath::tanh(-f32::INFINITY), -1.0);
    assert_eq!(fastmath::tanh(0.0), 0.0);
    assert!(
        fastmath::tanh(f32::NAN).is_nan(),
        "NaN must survive for the finiteness checks"
    );
}

#[test]
fn elu_is_within_two_ulp_and_exact_for_positive_inputs() {
    let xs = samples();
    let mut got = xs.clone();
    fastmath::elu_in_place(&mut got);
    for (&x, &y) in xs.iter().zip(&got).filter(|(&x, _)| x > 0.0) {
        assert_eq!(y, x);
    }
    let negative = xs.iter().copied().zip(got).filter(|&(x, _)| x <= 0.0);
    assert_within("elu", negative, f64::exp_m1, EXPM1_ULP);
    assert_eq!(fastmath::elu(-200.0), -1.0);
    assert!(fastmath::elu(f32::NAN).is_nan());
}

#[test]
fn expm1_is_within_two_ulp_between_the_clamps() {
    let pairs = (-87_000..88_000).map(|i| {
        let x = i as f32 * 1e-3 + 3.1e-4;
        (x, fastmath::expm1(x))
    });
    assert_within("expm1", pairs, f64::exp_m1, EXPM1_ULP);
}
