//! Analysis of trained policies: memory saliency and effective dimension, Moore
//! machines from greedy rollouts, Mealy machines of the carried memory, path classes, the blind phase of a run's curves and
//! their summary table, summary statistics. Plain data in, plain data out.

pub mod blind;
pub mod carried;
pub mod curves;
pub mod greedy;
pub mod mealy;
pub mod moore;
pub mod prune;
pub mod routes;
pub mod stats;

pub use greedy::{greedy_episode, machine_fidelity, GreedyEpisode};
pub use moore::{MinimalMachine, MooreMachine, Node, TraceStep};
// Saliency is a property of the network's memory layer (the job driver measures it
// every epoch); it is read here too, with the rest of the analysis.
pub use crate::policy::saliency::{effective_dimension, kept_dimensions, saliency};
