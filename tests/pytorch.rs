//! Cross-checks against PyTorch, run when the interpreter in `AMR_PYTHON` (default
//! `python3`) imports torch and skipped with a message otherwise: the GRU and LSTM
//! layers against `nn.GRU` / `nn.LSTM` (`benches/reference/torch_cells.py`), and PPO's
//! loss terms on head outputs against cleanrl's (`benches/reference/torch_ppo_loss.py`),
//! values and gradients to 1e-5.

use amr::policy::gated::Gated;
use amr::policy::gru::Gru;
use amr::policy::lstm::Lstm;
use amr::policy::Truncation;
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Uniform};
use std::io::Write;
use std::process::{Command, Stdio};

fn python() -> String {
    std::env::var("AMR_PYTHON").unwrap_or_else(|_| "python3".into())
}

fn has_torch() -> bool {
    Command::new(python())
        .args(["-c", "import torch"])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

fn list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(","))
}

/// The array under `key` in the script's flat JSON object.
fn array(json: &str, key: &str) -> Vec<f64> {
    let at = json.find(&format!("\"{key}\"")).expect("key in the output");
    let open = at + json[at..].find('[').unwrap();
    let close = open + json[open..].find(']').unwrap();
    json[open + 1..close]
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| s.trim().parse().unwrap())
        .collect()
}

fn torch(script: &str, case: &str) -> String {
    let mut child = Command::new(python())
        .arg(format!("benches/reference/{script}"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(case.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "the reference script failed");
    String::from_utf8(out.stdout).unwrap()
}

fn close(ours: &[f64], theirs: &[f64], what: &str) {
    assert_eq!(ours.len(), theirs.len(), "{what}: lengths");
    for (i, (a, b)) in ours.iter().zip(theirs).enumerate() {
        assert!((a - b).abs() < 1e-5, "{what}[{i}]: ours {a}, PyTorch {b}");
    }
}

#[test]
fn gru_and_lstm_equal_pytorchs_states_and_gradients() {
    if !has_torch() {
        eprintln!(
            "skipped: {} does not import torch (set AMR_PYTHON to one that does)",
            python()
        );
        return;
    }
    let (ni, nh, b, t) = (3, 4, 2, 6);
    let mut rng = StdRng::seed_from_u64(11);
    let u = Uniform::new(-1.0, 1.0).unwrap();
    let mut draw = |n: usize| -> Vec<f64> { (0..n).map(|_| u.sample(&mut rng)).collect() };
    let (x, h0, c0, w) = (
        draw(t * b * ni),
        draw(b * nh),
        draw(b * nh),
        draw(t * b * nh),
    );
    let case = |cell: &str, params: &[f64]| {
        format!(
            "{{\"cell\":\"{cell}\",\"inputs\":{ni},\"hidden\":{nh},\"batch\":{b},\"steps\":{t},\"params\":{},\"x\":{},\"h0\":{},\"c0\":{},\"w\":{}}}",
            list(params),
            list(&x),
            list(&h0),
            list(&c0),
            list(&w)
        )
    };

    let gru = Gru {
        inputs: ni,
        hidden: nh,
    };
    let p: Vec<f64> = gru.init_params(&mut StdRng::seed_from_u64(1));
    let tape = gru.forward(&p, &x, &h0, b, t);
    let (mut grad, mut dx) = (vec![0.0; p.len()], vec![0.0; x.len()]);
    let dh0 = gru.backward(&p, (&x, &tape), &w, Truncation::Full, (&mut grad, &mut dx));
    let out = torch("torch_cells.py", &case("gru", &p));
    close(&tape.h[b * nh..], &array(&out, "h"), "GRU states");
    close(&grad, &array(&out, "grad"), "GRU parameter gradient");
    close(&dx, &array(&out, "dx"), "GRU dL/dx");
    close(&dh0, &array(&out, "dh0"), "GRU dL/dh0");

    let lstm = Lstm {
        inputs: ni,
        hidden: nh,
    };
    let p: Vec<f64> = lstm.init_params(&mut StdRng::seed_from_u64(2));
    let tape = lstm.forward(&p, &x, (&h0, &c0), b, t);
    let (mut grad, mut dx) = (vec![0.0; p.len()], vec![0.0; x.len()]);
    let (dh0, _) = lstm.backward(&p, (&x, &tape), &w, Truncation::Full, (&mut grad, &mut dx));
    let out = torch("torch_cells.py", &case("lstm", &p));
    close(&tape.h[b * nh..], &array(&out, "h"), "LSTM states");
    close(&grad, &array(&out, "grad"), "LSTM parameter gradient");
    close(&dx, &array(&out, "dx"), "LSTM dL/dx");
    close(&dh0, &array(&out, "dh0"), "LSTM dL/dh0");
}

#[test]
fn ppos_loss_terms_and_gradients_equal_cleanrls() {
    use amr::policy::{ActionHead, Categorical};
    use amr::train::ppo_loss::{clipped_surrogate, value_loss};
    if !has_torch() {
        eprintln!(
            "skipped: {} does not import torch (set AMR_PYTHON to one that does)",
            python()
        );
        return;
    }
    let (n, na) = (24, 5);
    let (clip, ent_coef, vf_coef) = (0.2, 0.01, 0.5);
    let mut rng = StdRng::seed_from_u64(4);
    let u = Uniform::new(-1.0, 1.0).unwrap();
    let z: Vec<f64> = (0..n * na).map(|_| 2.0 * u.sample(&mut rng)).collect();
    let head = Categorical { n: na };
    let actions: Vec<usize> = (0..n).map(|k| (k * 7 + 3) % na).collect();
    // Old log-probabilities spread so that some ratios leave the clip range each way.
    let old_logp: Vec<f64> = (0..n)
        .map(|k| head.log_prob(&z[k * na..(k + 1) * na], actions[k]) + 0.6 * u.sample(&mut rng))
        .collect();
    let adv: Vec<f64> = (0..n).map(|_| u.sample(&mut rng)).collect();
    let v: Vec<f64> = (0..n).map(|_| u.sample(&mut rng)).collect();
    let old_v: Vec<f64> = v.iter().map(|x| x + 0.4 * u.sample(&mut rng)).collect();
    let returns: Vec<f64> = (0..n).map(|_| u.sample(&mut rng)).collect();
    let counted = vec![true; n];

    let mut dz = vec![0.0; n * na];
    let s = clipped_surrogate(
        &head,
        &z,
        &actions,
        (&old_logp, &adv, &counted),
        clip,
        1.0,
        &mut dz,
    );
    let mut dv = vec![0.0; n];
    let vl = value_loss(
        &v,
        (&old_v, &returns, &counted),
        Some(clip),
        vf_coef,
        &mut dv,
    );
    let mut entropy = 0.0;
    for k in 0..n {
        let zk = &z[k * na..(k + 1) * na];
        entropy += head.entropy(zk) / n as f64;
        head.add_grad_entropy(zk, -ent_coef / n as f64, &mut dz[k * na..(k + 1) * na]);
    }
    assert!(
        s.clip_fraction > 0.1 && s.clip_fraction < 0.9,
        "{}",
        s.clip_fraction
    );

    let case = format!(
        "{{\"n\":{n},\"actions_n\":{na},\"clip\":{clip},\"ent_coef\":{ent_coef},\"vf_coef\":{vf_coef},\"z\":{},\"v\":{},\"actions\":[{}],\"old_logp\":{},\"adv\":{},\"returns\":{},\"old_v\":{}}}",
        list(&z),
        list(&v),
        actions.iter().map(|a| a.to_string()).collect::<Vec<_>>().join(","),
        list(&old_logp),
        list(&adv),
        list(&returns),
        list(&old_v)
    );
    let out = torch("torch_ppo_loss.py", &case);
    close(&[s.loss], &array(&out, "pg"), "policy loss");
    close(&[vl], &array(&out, "v"), "value loss");
    close(&[entropy], &array(&out, "entropy"), "entropy");
    close(&[s.approx_kl], &array(&out, "approx_kl"), "approximate KL");
    close(
        &[s.clip_fraction],
        &array(&out, "clipfrac"),
        "clip fraction",
    );
    close(&dz, &array(&out, "dz"), "d loss / d z");
    // Ours is the gradient of vf_coef * v_loss, as the total loss weighs it.
    close(&dv, &array(&out, "dv"), "d loss / d v");
}
