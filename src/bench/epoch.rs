//! Timing paper-config maze epochs by phase through the shared epoch loop, with the
//! resident memory and a fingerprint of the final parameters.

use super::secs;
use crate::env::maze::MazeSets;
use crate::env::MazeBatch;
use crate::error::Result;
use crate::policy::paper::maze_head;
use crate::policy::Gaussian;
use crate::scenario::Scenario;
use crate::train::{fit, EpochStats, Learner, Observer, PhaseTimes, Reinforce, StopFlag};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::time::Instant;

/// A `/proc/self/status` memory figure (`VmHWM`: peak, `VmRSS`: now) in MB.
pub(super) fn status_mb(field: &str) -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(field))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// What [`time_epochs`] measured.
#[derive(Default)]
pub(super) struct Timed {
    pub(super) phases: Vec<PhaseTimes>,
    pub(super) totals: Vec<f64>,
    /// Per timed epoch, the fraction of `batch x horizon` steps whose episode was still running.
    pub(super) live: Vec<f64>,
    /// The bits of the parameters after the last epoch, hashed.
    pub(super) fingerprint: u64,
    /// Resident MB after the warm-up epoch and after the last one.
    pub(super) rss: (Option<f64>, Option<f64>),
}

/// Times every epoch after the first (the warm-up), and reads the resident memory
/// after the warm-up.
pub(super) struct EpochTimer {
    started: Instant,
    timed: Timed,
}

impl<'w> Observer<MazeBatch<'w>, f32, Gaussian> for EpochTimer {
    fn before_epoch(&mut self, _epoch: usize, _env: &mut MazeBatch<'w>, _rng: &mut impl Rng) {
        self.started = Instant::now();
    }

    fn after_epoch(
        &mut self,
        epoch: usize,
        stats: &EpochStats,
        learner: &impl Learner<f32, Gaussian>,
        _env: &mut MazeBatch<'w>,
    ) {
        let t = &mut self.timed;
        if epoch == 0 {
            t.rss.0 = status_mb("VmRSS:");
            return;
        }
        t.totals.push(secs(self.started.elapsed()));
        t.phases.push(stats.times);
        let live = &learner.rollouts().live;
        t.live
            .push(live.iter().filter(|&&l| l).count() as f64 / live.len() as f64);
    }
}

/// One warm-up epoch, then `reps` timed ones, of a fresh learner with `shards` row
/// shards (skipping the steps of finished episodes or not); also the resident memory
/// after the warm-up and after the last epoch.
pub(super) fn time_epochs(
    s: &Scenario,
    cfg: &crate::scenario::MazeConfig,
    arch: &crate::policy::Architecture,
    sets: &MazeSets,
    shards: usize,
    skip_finished: bool,
    reps: usize,
) -> Result<Timed> {
    let (batch, horizon) = (s.train.rollouts, cfg.horizon);
    let mut rng = StdRng::seed_from_u64(0);
    let params = arch.init_params::<f32>(&mut rng);
    let mut learner = Reinforce::new(
        arch.clone(),
        params,
        maze_head(cfg.robot.mean_scale),
        crate::train::job::learner_config(&s.train, crate::scenario::Method::Amr),
        vec![0.0; arch.memory_dim],
        batch,
        horizon,
    )
    .with_shards(shards);
    if !skip_finished {
        learner = learner.computing_finished_episodes();
    }
    let starts = crate::env::maze::draw_starts(&cfg.start, batch, &mut rng);
    let mut env = MazeBatch::new(
        cfg,
        &sets.train_worlds,
        crate::env::maze::palette(cfg, None),
        starts,
    );
    let mut timer = EpochTimer {
        started: Instant::now(),
        timed: Timed::default(),
    };
    fit(
        &mut learner,
        &mut env,
        &mut rng,
        0..reps + 1,
        "bench",
        &mut timer,
        &StopFlag::manual(),
    )?;
    let Timed {
        phases: times,
        totals,
        live,
        rss: (warm, _),
        ..
    } = timer.timed;
    Ok(Timed {
        phases: times,
        totals,
        live,
        fingerprint: {
            use std::hash::{Hash, Hasher};
            let mut h = std::collections::hash_map::DefaultHasher::new();
            learner.params.iter().for_each(|p| p.to_bits().hash(&mut h));
            h.finish()
        },
        rss: (warm, status_mb("VmRSS:")),
    })
}
