//! Analysis of trained policies: memory saliency and effective dimension, Moore
//! machines, summary statistics. Plain data in, plain data out.

pub mod moore;
pub mod paths;
pub mod saliency;
pub mod stats;

pub use moore::{MooreMachine, Node, TraceStep};
pub use saliency::{effective_dimension, kept_dimensions, saliency};
