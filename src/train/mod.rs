//! Training: Algorithm 1 (AMR-PG; PG with `lambda = 0`), the epoch loop, rollouts,
//! the group-LASSO penalty and trained-policy checkpoints.

pub mod amr_pg;
pub mod checkpoint;
pub mod fit;
pub mod group_lasso;
pub mod job;
pub mod key;
pub mod rollout;
pub mod stop;

pub use amr_pg::{EpochStats, Learner, LearnerConfig, NonFinite, PhaseTimes, Returns};
pub use fit::{fit, Fitted, Observer};
pub use rollout::{rollout, Actions, Rollouts};
pub use stop::StopFlag;
