//! What the kinds with evaluation suites do after training, as `[maze.evaluate]` /
//! `[vision.evaluate]` and `[maze.prune]` / `[vision.prune]` write it: how a trained
//! policy is evaluated, and whether its memory is reduced for real.

use super::check::Checker;
use super::Method;
use crate::error::Result;
use serde::Deserialize;

/// How evaluation chooses actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EvalActions {
    /// The distribution's mode (the maze's mean command).
    Greedy,
    /// Drawn from the policy, as the authors' `test_policy.py` does.
    Sampled,
}

/// How trained policies are evaluated on the suites.
#[derive(Clone, Debug, PartialEq)]
pub struct EvaluateConfig {
    /// Greedy or sampled actions.
    pub actions: EvalActions,
    /// Episodes per maze (or start) of a suite (sampled actions; greedy runs one).
    pub episodes_per_maze: usize,
}

/// Hard memory reduction of trained policies.
#[derive(Clone, Debug, PartialEq)]
pub struct PruneConfig {
    /// Whether the cut dimensions are removed and the smaller network evaluated again.
    pub enabled: bool,
    /// Whose policies (default AMR-PG's).
    pub methods: Vec<Method>,
    /// Epochs of PG (no penalty) that train the pruned network further (0: none).
    pub fine_tune_epochs: usize,
    /// Which dimensions the pruned network keeps.
    pub keep: PruneKeep,
    /// The saliency cut-off of `keep = "salient"` when it is not the analysis one
    /// (`[analysis] saliency_cutoff`, which also shapes the stored curves and so the
    /// training key): a stricter cut of the same trained policies.
    pub cutoff: Option<f64>,
    /// The largest change of a suite's mean cost, as a fraction of the full policy's,
    /// at which the pruned policy still counts as the full one.
    pub cost_tolerance: f64,
}

/// Which memory dimensions a pruned network keeps (`[maze.prune] keep`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PruneKeep {
    /// Those the saliency cut-off keeps (the effective dimensions).
    Salient,
    /// Every dimension whose row of `W_m` is not exactly zero (with a proximal
    /// penalty: the pruned network then acts as the full one up to rounding).
    Nonzero,
}

/// `[<kind>.evaluate]` as written.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawEvaluate {
    actions: Option<EvalActions>,
    episodes_per_maze: Option<usize>,
}

/// `[<kind>.prune]` as written.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPrune {
    enabled: Option<bool>,
    methods: Option<Vec<Method>>,
    fine_tune_epochs: Option<usize>,
    keep: Option<PruneKeep>,
    cutoff: Option<f64>,
    cost_tolerance: Option<f64>,
}

/// The memory search's default tolerance too: one notion of "as good" for a smaller memory.
pub(super) const COST_TOLERANCE: f64 = 0.05;

impl Checker<'_> {
    /// `[{kind}.evaluate]`, every default filled in.
    pub(super) fn evaluate(&self, kind: &str, e: Option<RawEvaluate>) -> Result<EvaluateConfig> {
        let e = e.unwrap_or_default();
        let actions = e.actions.unwrap_or(EvalActions::Greedy);
        let key = format!("{kind}.evaluate.episodes_per_maze");
        let episodes_per_maze = self.at_least(&key, e.episodes_per_maze.unwrap_or(1), 1)?;
        if actions == EvalActions::Greedy && episodes_per_maze != 1 {
            return self.fail(
                &key,
                format!("greedy actions give the same episode every time: use 1, or actions = \"sampled\" (got {episodes_per_maze})"),
            );
        }
        Ok(EvaluateConfig {
            actions,
            episodes_per_maze,
        })
    }

    /// `[{kind}.prune]`; without the section, no pruning.
    pub(super) fn prune(&self, kind: &str, p: Option<RawPrune>) -> Result<PruneConfig> {
        let enabled = p.is_some();
        let p = p.unwrap_or_default();
        let cutoff = match (p.cutoff, p.keep) {
            (None, _) => None,
            (Some(_), Some(PruneKeep::Nonzero)) => {
                return self.fail(
                    &format!("{kind}.prune.cutoff"),
                    "applies only to keep = \"salient\" (keep = \"nonzero\" keeps every row that is not exactly zero)",
                )
            }
            (Some(c), _) if !(c.is_finite() && c >= 1.0) => {
                return self.fail(
                    &format!("{kind}.prune.cutoff"),
                    format!("must be a finite factor >= 1 (a row is kept unless it is that many times smaller than the largest), got {c}"),
                )
            }
            (Some(c), _) => Some(c),
        };
        Ok(PruneConfig {
            enabled: p.enabled.unwrap_or(enabled),
            methods: p.methods.unwrap_or_else(|| vec![Method::Amr]),
            fine_tune_epochs: p.fine_tune_epochs.unwrap_or(0),
            keep: p.keep.unwrap_or(PruneKeep::Salient),
            cutoff,
            cost_tolerance: self.non_negative(
                &format!("{kind}.prune.cost_tolerance"),
                p.cost_tolerance.unwrap_or(COST_TOLERANCE),
            )?,
        })
    }
}
