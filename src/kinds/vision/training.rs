//! How a vision job trains, as the one job driver ([`crate::train::job`]) asks for it:
//! the CNN in front of the memory, start poses drawn per epoch from the training
//! range, the curves and sampled paths a vision checkpoint stores.

use super::outcome::CURVES;
use crate::env::vision::{draw_starts, Pose, VisionBatch, VisionWorld};
use crate::env::Env;
use crate::policy::cnn::{CnnSpec, TowerSplit};
use crate::policy::conv::ConvSpec;
use crate::policy::{Activation, Architecture, GaussianPair, Init};
use crate::run::Job;
use crate::scenario::{EncoderConfig, InitScheme, Scenario, Towers, VisionConfig};
use crate::train::checkpoint::Checkpoint;
use crate::train::job::{EpochEnd, JobRng, JobSpec, Trainable};
use crate::train::Learner;
use rand::Rng;

/// The network of a vision scenario: `[policy.encoder]`'s convolutions (ReLU) and
/// features (tanh) = `y_t`, then `[y_t; m_{t-1}]` -> `[policy] hidden` (tanh) -> the
/// memory (tanh, no bias) -> a linear head giving both commands' mean and log-variance.
pub fn architecture(scenario: &Scenario, cfg: &VisionConfig) -> Architecture {
    let p = &scenario.policy;
    let enc = p
        .encoder
        .as_ref()
        .expect("the schema gives every vision scenario an encoder");
    let hidden: Vec<(usize, Activation)> =
        p.hidden.iter().map(|&h| (h, Activation::Tanh)).collect();
    let steps = if p.time_varying { cfg.horizon } else { 1 };
    let [w, h] = cfg.camera.resolution;
    let mut arch = Architecture::with_memory_steps(
        enc.features,
        &hidden,
        p.memory_dim,
        Activation::Tanh,
        4,
        steps,
    );
    if !p.readout.is_empty() {
        let readout: Vec<(usize, Activation)> =
            p.readout.iter().map(|&r| (r, Activation::Relu)).collect();
        arch = arch.with_readout(&readout);
    }
    let init = match p.init {
        InitScheme::FanIn => Init::FanIn,
        InitScheme::Glorot => Init::Glorot,
    };
    arch.with_init(init)
        .with_encoder([h, w, 4], &encoder_spec(enc))
        .expect("the preflight checked that the convolutions fit the image")
}

/// The encoder `[policy.encoder]` describes: ReLU convolutions, tanh features.
pub fn encoder_spec(enc: &EncoderConfig) -> CnnSpec {
    CnnSpec {
        convs: enc
            .convs
            .iter()
            .map(|c| ConvSpec {
                filters: c[0],
                kernel: c[1],
                stride: c[2],
            })
            .collect(),
        split: match enc.towers {
            Towers::One => TowerSplit::One,
            Towers::RgbDepth => TowerSplit::RgbDepth,
        },
        tower_features: enc.tower_features,
        activation: Activation::Tanh,
    }
}

/// The action head of a vision scenario.
pub fn head(cfg: &VisionConfig) -> GaussianPair {
    GaussianPair {
        mean_scale: cfg.head.mean_scale,
        min_variance: cfg.head.min_variance,
        tanh_mean: cfg.head.tanh_mean,
        squashed: cfg.head.squashed,
    }
}

/// A vision scenario's training.
pub struct VisionTraining<'a> {
    /// The scenario.
    pub scenario: &'a Scenario,
    /// Its vision section.
    pub cfg: &'a VisionConfig,
    /// The world (training colours).
    pub world: &'a VisionWorld,
}

impl VisionTraining<'_> {
    fn draws_paths(&self, epoch: usize, epochs: usize) -> bool {
        epoch.is_multiple_of(self.scenario.record.sample_every) || epoch + 1 == epochs
    }

    /// The driver's view of `job`: its training key, all epochs, its own seed.
    pub fn spec(&self, job: &Job) -> JobSpec<'_> {
        let s = self.scenario;
        JobSpec::of(
            s,
            super::training_key(s, self.cfg, job.method),
            job.method,
            job.seed,
        )
    }

    fn fixed_start(&self) -> bool {
        let s = &self.cfg.start;
        s.x[0] == s.x[1] && s.y[0] == s.y[1] && s.yaw_deg[0] == s.yaw_deg[1]
    }
}

impl<'a> Trainable for VisionTraining<'a> {
    type Batch = VisionBatch<'a>;
    type Head = GaussianPair;

    fn architecture(&self) -> Architecture {
        architecture(self.scenario, self.cfg)
    }

    fn head(&self) -> GaussianPair {
        head(self.cfg)
    }

    fn shape_initial_params(&self, arch: &Architecture, params: &mut [f32]) {
        let h = &self.cfg.head;
        if let (Some(v), Some(bias)) = (h.initial_variance, arch.head().bias_offset) {
            // The spread outputs (2 and 3) start at the asked variance: log-variances,
            // or the squashed head's log-std.
            let lv = match h.squashed {
                Some(_) => 0.5 * v.ln(),
                None => (v - h.min_variance).max(1e-6).ln(),
            } as f32;
            params[bias + 2] = lv;
            params[bias + 3] = lv;
        }
    }

    fn initial_memory(&self, arch: &Architecture) -> Vec<f32> {
        vec![0.0; arch.memory_dim]
    }

    fn batch(&self, rng: &mut JobRng) -> VisionBatch<'a> {
        let starts = draw_starts(&self.cfg.start, self.scenario.train.rollouts, rng);
        VisionBatch::new(self.world, starts)
    }

    fn curves(&self) -> &'static [(&'static str, &'static str)] {
        &CURVES
    }

    fn before_epoch(
        &self,
        epoch: usize,
        epochs: usize,
        env: &mut VisionBatch<'a>,
        rng: &mut impl Rng,
    ) {
        if self.draws_paths(epoch, epochs) {
            env.trace(self.scenario.record.sample_rollouts);
        }
        if !self.fixed_start() && epoch > 0 {
            let starts = draw_starts(&self.cfg.start, self.scenario.train.rollouts, rng);
            env.set_starts(starts);
        }
    }

    fn after_epoch(
        &self,
        end: &EpochEnd,
        _learner: &impl Learner<f32, GaussianPair>,
        env: &mut VisionBatch<'a>,
        log: &mut Checkpoint,
    ) {
        let n = env.batch();
        let contact = (0..n).filter(|&i| env.log(i).contact_steps > 0).count() as f64 / n as f64;
        let values = [
            -end.stats.mean_cost,
            end.stats.success,
            contact,
            end.stats.group_lasso,
            end.dims as f64,
        ];
        for (curve, v) in log.curves.iter_mut().zip(values) {
            curve.1.push(v);
        }
        if self.draws_paths(end.epoch, end.epochs) {
            let paths = env.traces().iter();
            let paths = paths.map(|p| p.iter().map(Pose::xy).collect()).collect();
            log.training_paths.push((end.epoch as i64, paths));
            env.trace(0);
        }
    }
}
