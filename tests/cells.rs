//! The GRU and LSTM layers against PyTorch's `nn.GRU` / `nn.LSTM` on the same weights
//! and batch (`benches/reference/torch_cells.py`): states and gradients to 1e-5. Run
//! when the interpreter in `AMR_PYTHON` (default `python3`) imports torch; skipped with
//! a message otherwise.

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

fn torch(case: &str) -> String {
    let mut child = Command::new(python())
        .arg("benches/reference/torch_cells.py")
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
    let out = torch(&case("gru", &p));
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
    let out = torch(&case("lstm", &p));
    close(&tape.h[b * nh..], &array(&out, "h"), "LSTM states");
    close(&grad, &array(&out, "grad"), "LSTM parameter gradient");
    close(&dx, &array(&out, "dx"), "LSTM dL/dx");
    close(&dh0, &array(&out, "dh0"), "LSTM dL/dh0");
}
