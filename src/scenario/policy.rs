//! Validation of `[policy]`: the network's widths, its encoder and its readout, with
//! the defaults each kind implies.

use super::check::{Checker, Defaults};
use super::raw::RawPolicy;
use super::{EnvConfig, PolicyConfig};
use crate::error::Result;

impl Checker<'_> {
    /// `[policy]` (and `[policy.encoder]`), with the widths and the encoder that the
    /// environment's kind implies where the file says nothing.
    pub(super) fn policy(
        &self,
        p: RawPolicy,
        env: &EnvConfig,
        d: &Defaults,
    ) -> Result<PolicyConfig> {
        let memory_dim =
            self.at_least("policy.memory_dim", p.memory_dim.unwrap_or(d.memory_dim), 1)?;
        let hidden = match (env, p.hidden) {
            (EnvConfig::Grid(_), None) => Vec::new(),
            (EnvConfig::Grid(_), Some(_)) => {
                return self.fail(
                    "policy.hidden",
                    "the grid's cell has no hidden layers (paper 5.1)",
                )
            }
            // The authors' widths: as wide as the cell input [y; m].
            (EnvConfig::Maze(m), None) => vec![m.obs_dim() + memory_dim; 2],
            (EnvConfig::Maze(_), Some(h)) => h,
            // The paper's vision cell: m_t = tanh([y_t; m_{t-1}] K), no hidden layer.
            (EnvConfig::Vision(_), h) => h.unwrap_or_default(),
            // The tasks' cell: m_t = tanh(W_m [y_t; m_{t-1}]), unless a file adds layers.
            (EnvConfig::Tasks(_), h) => h.unwrap_or_default(),
        };
        let encoder = match (env, p.encoder) {
            (EnvConfig::Vision(_), e) => {
                let e = e.unwrap_or_default();
                let (convs, features) = (e.convs, e.features);
                let convs = convs.unwrap_or_else(|| Defaults::CONVS.to_vec());
                if convs.iter().any(|c| c.contains(&0)) {
                    return self.fail(
                        "policy.encoder.convs",
                        format!("each convolution is [filters, kernel, stride], all >= 1, got {convs:?}"),
                    );
                }
                let features = self.at_least(
                    "policy.encoder.features",
                    features.unwrap_or(Defaults::FEATURES),
                    1,
                )?;
                let towers = e.towers.unwrap_or_default();
                if e.tower_features.is_some() && towers == super::Towers::One {
                    return self.fail(
                        "policy.encoder.tower_features",
                        "is the width of each tower: it needs policy.encoder.towers = \"rgb-depth\"",
                    );
                }
                let tower_features = self.at_least(
                    "policy.encoder.tower_features",
                    e.tower_features.unwrap_or(features),
                    1,
                )?;
                Some(super::EncoderConfig {
                    convs,
                    features,
                    towers,
                    tower_features,
                })
            }
            (_, Some(_)) => {
                return self.fail(
                    "policy.encoder",
                    "exists only for [vision] scenarios (the grid's and the maze's y_t is the observation itself)",
                )
            }
            (_, None) => None,
        };
        let readout = match (env, p.readout) {
            (EnvConfig::Vision(_), r) => r.unwrap_or_default(),
            (_, Some(_)) => {
                return self.fail(
                    "policy.readout",
                    "exists only for [vision] scenarios (the grid's and the maze's head reads the memory, as in the paper)",
                )
            }
            (_, None) => Vec::new(),
        };
        let init = match (env, p.init) {
            (EnvConfig::Vision(_), i) => i.unwrap_or_default(),
            (_, Some(_)) => {
                return self.fail(
                    "policy.init",
                    "exists only for [vision] scenarios (the authors' grid and maze code draw PyTorch's default, as this sandbox does)",
                )
            }
            (_, None) => Default::default(),
        };
        for (key, widths) in [("policy.hidden", &hidden), ("policy.readout", &readout)] {
            if widths.contains(&0) {
                return self.fail(key, format!("layer widths must be >= 1, got {widths:?}"));
            }
        }
        Ok(PolicyConfig {
            memory_dim,
            beta: self.positive("policy.beta", p.beta.unwrap_or(Defaults::BETA))?,
            hidden,
            time_varying: p.time_varying.unwrap_or(false),
            encoder,
            readout,
            init,
        })
    }
}
