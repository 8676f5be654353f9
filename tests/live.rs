//! Watching a run live: `amr run --connect URL` streams to a real gRPC receiver (rerun's
//! own server, hosted here) while the jobs train, and the `.rrd` file it writes holds
//! what a run without a viewer writes.

use crate::common::TempDir;
use amr::record::reader::entities;
use rerun::external::re_grpc_server::{self, shutdown, ServerOptions};
use std::net::{SocketAddr, TcpListener};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// What the live training recording's name ends with, as the messages show it.
const TRAINING_STORE: &str = "(training, live)";

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn grid() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/grid.toml")
        .display()
        .to_string()
}

#[test]
fn a_run_streams_its_curves_to_a_grpc_receiver_while_it_trains_and_writes_the_same_file() {
    let dir = TempDir::new("live");
    let d = dir.path();
    let runtime = tokio::runtime::Runtime::new().unwrap();
    let (mut next, url) = receiver(&runtime);
    let started = Instant::now();
    let watched = d.join("watched.rrd");
    let mut child = Command::new(env!("CARGO_BIN_EXE_amr"))
        .args(["run", &grid(), "--seeds", "6", "--quiet", "--threads", "1"])
        .args(["--out", &watched.display().to_string(), "--connect", &url])
        .current_dir(d)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // (curve messages while training was still on, any message of the final recording)
    let (mut live_curves, mut final_results, mut training_store) = (0usize, false, false);
    let mut ended_at = None;
    loop {
        if let Some(text) = next(Duration::from_millis(100)) {
            // A message's entity path is in its Arrow batch's metadata, which its
            // Debug text shows ("rerun:entity_path": "/curves/sampled_cost/pg/seed_00").
            let running = ended_at.is_none() && !watched.exists();
            if running && text.contains("/curves/sampled_cost/") {
                live_curves += 1;
            }
            final_results |= text.contains("/results/");
            training_store |= text.contains(TRAINING_STORE);
        }
        match ended_at {
            None => {
                if child.try_wait().unwrap().is_some() {
                    ended_at = Some(Instant::now());
                }
            }
            // What the run flushed at its end may still be on its way.
            Some(t) if t.elapsed() > Duration::from_secs(3) => break,
            Some(_) => {}
        }
        assert!(
            started.elapsed() < Duration::from_secs(300),
            "the run did not end"
        );
    }
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        live_curves > 0,
        "no curve reached the receiver before the recording was written"
    );
    assert!(
        final_results,
        "the final recording did not reach the receiver"
    );
    assert!(training_store, "no message named the training recording");

    // The same run without a viewer writes the same recording.
    let alone = d.join("alone.rrd");
    let st = Command::new(env!("CARGO_BIN_EXE_amr"))
        .args(["run", &grid(), "--seeds", "6", "--quiet", "--threads", "1"])
        .args(["--out", &alone.display().to_string()])
        .current_dir(d)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(st.success());
    assert_eq!(entities(&watched).unwrap(), entities(&alone).unwrap());
    let rows =
        |p: &Path| amr::results::render(&amr::results::read(p).unwrap(), amr::results::Format::Csv);
    assert_eq!(rows(&watched), rows(&alone));
}

/// `amr run` on one grid seed for 5 epochs, writing `r.rrd`.
fn short_grid_run() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_amr"));
    c.args([
        "run",
        &grid(),
        "--seeds",
        "1",
        "--epochs",
        "5",
        "--out",
        "r.rrd",
    ]);
    c
}

#[test]
fn without_a_viewer_at_the_address_the_run_says_so_once_and_writes_its_file() {
    let dir = TempDir::new("live-absent");
    let d = dir.path();
    let url = format!("rerun+http://127.0.0.1:{}/proxy", free_port());
    let out = short_grid_run()
        .args(["--connect", &url])
        .current_dir(d)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert_eq!(stderr.matches("no live view").count(), 1, "{stderr}");
    assert!(stderr.contains("nothing listens at 127.0.0.1"), "{stderr}");
    assert!(d.join("r.rrd").exists());

    let out = Command::new(env!("CARGO_BIN_EXE_amr"))
        .args([
            "run",
            &grid(),
            "--epochs",
            "5",
            "--out",
            "r.rrd",
            "--connect",
            "http://x",
        ])
        .current_dir(d)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("not a viewer address"), "{stderr}");
}

/// A receiver hosted in the test on a free port: a function that waits up to a given
/// time for its next message and gives the message's Debug text (which shows its
/// entity paths), and the receiver's address.
fn receiver(runtime: &tokio::runtime::Runtime) -> (impl FnMut(Duration) -> Option<String>, String) {
    let _inside = runtime.enter();
    let port = free_port();
    let addr = SocketAddr::from(([127, 0, 0, 1], port));
    let (rx, proxy) =
        re_grpc_server::spawn_with_recv(addr, ServerOptions::default(), shutdown::never());
    let started = Instant::now();
    while std::net::TcpStream::connect(addr).is_err() {
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "the receiver never listened"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let next = move |wait: Duration| {
        let _serving = &proxy;
        rx.recv_timeout(wait)
            .ok()
            .map(|msg| format!("{:?}", msg.data()))
    };
    (next, format!("rerun+http://127.0.0.1:{port}/proxy"))
}

#[test]
fn a_collected_sweep_streams_its_recording_to_the_viewer_and_writes_the_same_file() {
    let dir = TempDir::new("live-collect");
    let d = dir.path();
    let sweep = d.join("s.toml");
    std::fs::write(
        &sweep,
        format!(
            "base = {:?}\nname = \"s\"\ndescription = \"d\"\n[train]\nepochs = 10\n[sweep]\nseeds = 2\ncells = [{{}}, {{ \"train.lambda\" = 0.5 }}]\n",
            grid()
        ),
    )
    .unwrap();
    let sweep = sweep.display().to_string();
    let amr = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_amr"))
            .arg("sweep")
            .arg(&sweep)
            .args(args)
            .current_dir(d)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        assert!(out.status.success(), "{args:?}: {stderr}");
        stderr
    };
    amr(&["--quiet", "--threads", "1", "--out", "alone"]);
    let runtime = tokio::runtime::Runtime::new().unwrap();
    let (mut next, url) = receiver(&runtime);
    std::fs::create_dir_all(d.join("watched")).unwrap();
    for entry in std::fs::read_dir(d.join("alone")).unwrap() {
        let p = entry.unwrap().path();
        let to = d.join("watched").join(p.file_name().unwrap());
        if p.is_dir() {
            std::fs::create_dir_all(&to).unwrap();
            for f in std::fs::read_dir(&p).unwrap() {
                let f = f.unwrap().path();
                std::fs::copy(&f, to.join(f.file_name().unwrap())).unwrap();
            }
        }
    }
    let stderr = amr(&["--collect", "--out", "watched", "--connect", &url]);
    assert!(!stderr.contains("no live view"), "{stderr}");
    let started = Instant::now();
    let (mut by_cell, mut training_store) = (false, false);
    while started.elapsed() < Duration::from_secs(20) {
        match next(Duration::from_millis(100)) {
            Some(text) => {
                by_cell |= text.contains("/sweep/by_cell/");
                training_store |= text.contains(TRAINING_STORE);
            }
            // Quiet after the collected recording: everything sent has arrived.
            None if by_cell => break,
            None => {}
        }
    }
    assert!(
        !training_store,
        "a collection trains nothing, yet opened a training recording"
    );
    assert!(
        by_cell,
        "the collected recording did not reach the receiver"
    );
    let collected = |out: &str| d.join(out).join("s.rrd");
    assert_eq!(
        entities(&collected("watched")).unwrap(),
        entities(&collected("alone")).unwrap()
    );
    assert_eq!(
        std::fs::read_to_string(d.join("watched/s.csv")).unwrap(),
        std::fs::read_to_string(d.join("alone/s.csv")).unwrap()
    );
}

/// `--spawn` starts the `rerun` executable on the PATH with the viewer's port; a
/// stand-in that never listens leaves the run to say so once and write its file.
#[cfg(unix)]
#[test]
fn spawn_starts_the_viewer_on_the_path_and_carries_on_without_one() {
    use std::os::unix::fs::PermissionsExt;
    let dir = TempDir::new("live-spawn");
    let d = dir.path();
    let bin = d.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let fake = bin.join("rerun");
    std::fs::write(
        &fake,
        format!(
            "#!/bin/sh\necho \"$@\" >> {:?}\n",
            d.join("calls").display().to_string()
        ),
    )
    .unwrap();
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let out = short_grid_run()
        .arg("--spawn")
        .env("PATH", path)
        .current_dir(d)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert_eq!(stderr.matches("no live view").count(), 1, "{stderr}");
    let calls = std::fs::read_to_string(d.join("calls")).unwrap_or_default();
    assert!(
        calls.contains("--port=9876"),
        "the viewer was not started: {calls:?}"
    );
    assert!(d.join("r.rrd").exists());
}
