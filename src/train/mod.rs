//! Training: Algorithm 1 (AMR-PG; PG with `lambda = 0`), rollouts, the group-LASSO penalty.

pub mod amr_pg;
pub mod checkpoint;
pub mod group_lasso;
pub mod rollout;

pub use amr_pg::{EpochStats, Learner, LearnerConfig, PhaseTimes};
pub use rollout::{rollout, Actions, Rollouts};
