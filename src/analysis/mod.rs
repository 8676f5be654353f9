//! Analysis of trained policies: memory saliency and effective dimension, Moore
//! machines from greedy rollouts, path classes, summary statistics. Plain data in,
//! plain data out.

pub mod greedy;
pub mod moore;
pub mod paths;
pub mod prune;
pub mod saliency;
pub mod stats;

pub use greedy::{greedy_episode, machine_fidelity, GreedyEpisode};
pub use moore::{MinimalMachine, MooreMachine, Node, TraceStep};
pub use saliency::{effective_dimension, kept_dimensions, saliency};
