//! # amr: active memory reduction
//!
//! A sandbox for AMR-PG (Booker and Majumdar, CoRL 2020): REINFORCE on a recurrent
//! policy with a group-LASSO penalty on the incoming weights of the memory layer, so
//! that whole memory dimensions die out.
//!
//! Data flows `scenario -> kinds -> {env, policy, train} -> analysis -> report + record`:
//! [`scenario`] parses a TOML file into a typed [`scenario::Scenario`];
//! [`kinds::run_scenario`] finds its kind ([`kinds::dispatch`]: one folder per kind,
//! [`kinds::grid`], [`kinds::maze`], [`kinds::vision`], each a
//! [`run::driver::ScenarioKind`]) and hands both to the one scenario driver
//! [`run::driver`], which makes one deterministic job per (method, seed) and trains
//! each through the one job driver [`train::job`] (seeded generator, named curves,
//! checkpoints, resume); [`train::fit`] runs a [`train::Learner`] (Algorithm 1: [`train::reinforce`]) on an
//! [`env::Env`] batch with a [`policy`] network; [`analysis`] reads saliency, Moore
//! machines and path classes off the result; [`record`] writes the `.rrd` (it is the
//! only module that knows rerun); [`results`] reads per-seed results back.
//!
//! | paper | code |
//! |---|---|
//! | `y_t`, observation | [`env::Env::observe`] |
//! | `m_t = q^w(y_t, m_{t-1})` | [`policy::forward_step`] (cell layers) |
//! | `W_m` (memory layer, no bias) | [`policy::Architecture::memory_weights`] |
//! | `pi^w(u_t \| m_t)` | [`policy::ActionHead`] ([`policy::Categorical`], [`policy::Gaussian`]) |
//! | `c_t`, `sum_t c_t` | [`env::Env::cost`] |
//! | `\|\|W_m\|\|_{2,1}` (times `sqrt(g)`) | [`train::group_lasso`] |
//! | Algorithm 1 | [`train::reinforce`] ([`train::Learner::epoch`] of [`train::Reinforce`], looped by [`train::fit`]) |
//! | lambda | `train.lambda`, [`train::LearnerConfig::lambda`] |
//! | memory saliency, 100x rule | [`policy::saliency`] |
//! | Moore machine from argmax | [`analysis::moore`] |

pub mod analysis;
pub mod bench;
pub mod cli;
pub mod compare;
pub mod env;
pub mod error;
pub mod fastmath;
pub mod kinds;
pub mod linalg;
pub mod memory_search;
pub mod method;
pub mod policy;
pub mod record;
pub mod rekey;
pub mod results;
pub mod run;
pub mod scenario;
pub mod store;
pub mod sweep;
pub mod train;

pub use error::{Error, Result};

/// What the unit tests share.
#[cfg(test)]
pub(crate) mod testing {
    /// Central differences of `f` at `x`, coordinate by coordinate (step 1e-6).
    pub fn numeric_gradient(f: &dyn Fn(&[f64]) -> f64, x: &[f64]) -> Vec<f64> {
        (0..x.len())
            .map(|i| {
                let (mut a, mut b) = (x.to_vec(), x.to_vec());
                a[i] += 1e-6;
                b[i] -= 1e-6;
                (f(&a) - f(&b)) / 2e-6
            })
            .collect()
    }

    /// Asserts `ours` equals `numeric` to `tolerance`, naming the entry that does not.
    pub fn assert_close(ours: &[f64], numeric: &[f64], tolerance: f64, what: &str) {
        assert_eq!(ours.len(), numeric.len(), "{what}: lengths");
        for (i, (a, b)) in ours.iter().zip(numeric).enumerate() {
            assert!((a - b).abs() < tolerance, "{what}[{i}]: {a} vs {b}");
        }
    }
}
