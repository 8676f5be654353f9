//! Watching a run live: a second recording streamed to a Rerun viewer over gRPC while
//! the jobs train (each job's curves epoch by epoch, its sampled training paths as they
//! are drawn), and the final recording sent there too when it is written. The `.rrd`
//! file is written exactly as without a viewer.

use super::{paths, style::method_color, APPLICATION_ID};
use crate::method::Method;
use rerun::external::re_uri;
use rerun::{Color, LineStrips2D, RecordingStream, Scalars, SeriesLines};
use std::sync::{Mutex, OnceLock};
use std::time::Duration;

/// Where the live view goes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Viewer {
    /// Start a viewer (the `rerun` executable on the PATH) and stream to it.
    Spawn,
    /// Stream to a viewer or gRPC server already listening at this URL.
    Connect(String),
}

/// The viewer's default address (what `rerun` listens on when started bare).
pub const DEFAULT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// A job's training so far as the live view reads it: its named curves (a value per
/// epoch) and its sampled training paths `(epoch, polylines)`.
pub struct JobSoFar<'a> {
    /// `(name, value per epoch)`.
    pub curves: &'a [(String, Vec<f64>)],
    /// `(epoch, polylines)`.
    pub training_paths: &'a [(i64, Vec<super::Polyline>)],
}

/// A live stream to a viewer; every method is a no-op once the viewer is gone.
pub struct Live {
    /// The "(training, live)" recording, opened at the first epoch sent: a command
    /// that trains nothing (a sweep's collection, an evaluation) leaves no empty
    /// recording in the viewer.
    rec: OnceLock<Option<RecordingStream>>,
    name: String,
    uri: re_uri::ProxyUri,
    /// The sampled training paths already sent, per `(method, seed)`, so each goes once.
    paths_sent: Mutex<Vec<((Method, u64), usize)>>,
}

impl std::fmt::Debug for Live {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Live({})", self.uri)
    }
}

impl Live {
    /// Opens the live stream for the run `name`, or says once why there is none (no
    /// viewer at the address, no `rerun` to spawn) and returns `None`: the run then
    /// carries on with its file.
    pub fn start(viewer: &Viewer, name: &str) -> Option<Live> {
        match Self::try_start(viewer, name) {
            Ok(live) => Some(live),
            Err(why) => {
                eprintln!(
                    "notice: no live view ({why}); the recording is still written to its file"
                );
                None
            }
        }
    }

    fn try_start(viewer: &Viewer, name: &str) -> Result<Live, String> {
        let url = match viewer {
            Viewer::Spawn => {
                let opts = rerun::SpawnOptions::default();
                rerun::spawn(&opts).map_err(|e| format!("cannot start the viewer: {e}"))?;
                format!("rerun+http://127.0.0.1:{}/proxy", opts.port)
            }
            Viewer::Connect(url) => url.clone(),
        };
        let uri = match url.parse::<re_uri::RedapUri>() {
            Ok(re_uri::RedapUri::Proxy(uri)) => uri,
            _ => {
                return Err(format!(
                    "{url} is not a viewer address; expected e.g. {DEFAULT_URL}"
                ))
            }
        };
        // The gRPC sink would retry in the background and drop the data silently:
        // look for a listener first, so that a wrong address is said at once (a
        // spawned viewer may take a moment to listen).
        let tries = if *viewer == Viewer::Spawn { 50 } else { 1 };
        reachable(&uri, tries)?;
        Ok(Live {
            rec: OnceLock::new(),
            name: name.to_owned(),
            uri,
            paths_sent: Mutex::new(Vec::new()),
        })
    }

    /// The training recording, opened on first use (`None` if it cannot be: said once).
    fn rec(&self) -> Option<&RecordingStream> {
        self.rec
            .get_or_init(|| {
                let rec = rerun::RecordingStreamBuilder::new(APPLICATION_ID)
                    .recording_name(format!("{} (training, live)", self.name))
                    .enabled(true)
                    .set_sinks((rerun::sink::GrpcSink::new(self.uri.clone()),));
                match rec {
                    Ok(rec) => {
                        rec.set_log_time_enabled(false);
                        Some(rec)
                    }
                    Err(e) => {
                        eprintln!("notice: no live training view ({e}); the recording is still written to its file");
                        None
                    }
                }
            })
            .as_ref()
    }

    /// A sink to the same viewer, for the final recording to be written to as well.
    pub fn sink(&self) -> rerun::sink::GrpcSink {
        rerun::sink::GrpcSink::new(self.uri.clone())
    }

    /// Sends what a job has after `epoch`: the last value of every curve, and the
    /// sampled training paths drawn since the last call.
    pub fn epoch(&self, method: Method, seed: u64, epoch: usize, c: &JobSoFar) {
        let Some(rec) = self.rec() else { return };
        rec.set_time_sequence(paths::EPOCH, epoch as i64);
        for (name, values) in c.curves {
            if let Some(&v) = values.last() {
                let _ = rec.log(paths::curve(name, method, seed), &Scalars::single(v));
            }
        }
        self.new_training_paths(rec, method, seed, c);
    }

    /// Sends a resumed job's history at once (its curves and training paths so far).
    pub fn history(&self, method: Method, seed: u64, c: &JobSoFar) {
        let Some(rec) = self.rec() else { return };
        let color = method_color(method);
        for (name, values) in c.curves {
            let entity = paths::curve(name, method, seed);
            let _ = rec.log_static(
                entity.as_str(),
                &SeriesLines::new()
                    .with_names([format!("{} seed {seed}", method.label())])
                    .with_colors([Color::from_rgb(color[0], color[1], color[2])])
                    .with_widths([1.5]),
            );
            for (epoch, &v) in values.iter().enumerate() {
                rec.set_time_sequence(paths::EPOCH, epoch as i64);
                let _ = rec.log(entity.as_str(), &Scalars::single(v));
            }
        }
        self.new_training_paths(rec, method, seed, c);
    }

    fn new_training_paths(&self, rec: &RecordingStream, method: Method, seed: u64, c: &JobSoFar) {
        let mut sent = self.paths_sent.lock().unwrap_or_else(|e| e.into_inner());
        let at = match sent.iter().position(|(k, _)| *k == (method, seed)) {
            Some(i) => i,
            None => {
                sent.push(((method, seed), 0));
                sent.len() - 1
            }
        };
        let color = method_color(method);
        for (epoch, strips) in &c.training_paths[sent[at].1..] {
            rec.set_time_sequence(paths::EPOCH, *epoch);
            let _ = rec.log(
                paths::training_paths(method, seed),
                &LineStrips2D::new(strips.iter().cloned())
                    .with_colors([Color::from_rgb(color[0], color[1], color[2])])
                    .with_radii([0.03]),
            );
        }
        sent[at].1 = c.training_paths.len();
    }
}

/// Whether something listens at the address's host and port, trying `tries` times.
fn reachable(uri: &re_uri::ProxyUri, tries: usize) -> Result<(), String> {
    use std::net::ToSocketAddrs;
    let origin = &uri.origin;
    let addr = format!("{}:{}", origin.host, origin.port);
    let addrs: Vec<_> = addr
        .to_socket_addrs()
        .map_err(|e| format!("cannot resolve {addr}: {e}"))?
        .collect();
    for attempt in 0..tries {
        if attempt > 0 {
            std::thread::sleep(Duration::from_millis(100));
        }
        let open = addrs
            .iter()
            .any(|a| std::net::TcpStream::connect_timeout(a, Duration::from_millis(500)).is_ok());
        if open {
            return Ok(());
        }
    }
    Err(format!("nothing listens at {addr}"))
}
