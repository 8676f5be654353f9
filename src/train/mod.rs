//! Training: the learner trait and REINFORCE (Algorithm 1, AMR-PG; PG with `lambda =
//! 0`), the epoch loop, rollouts, the group-LASSO penalty and trained-policy checkpoints.

pub mod checkpoint;
pub mod fit;
pub mod gae;
pub mod group_lasso;
pub mod job;
pub mod key;
pub mod learner;
pub mod ppo;
pub mod ppo_loss;
pub mod reinforce;
pub mod rollout;
pub mod stop;

pub use fit::{fit, Fitted, Observer};
pub use learner::{EpochStats, Learner, NonFinite, OptimiserState, PhaseTimes};
pub use ppo::{Ppo, PpoStats};
pub use reinforce::{LearnerConfig, Reinforce, Returns};
pub use rollout::{rollout, Actions, Actor, Rollouts};
pub use stop::StopFlag;
