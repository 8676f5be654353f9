//! The policy: a recurrent network with hand-written BPTT, action heads, and Adam.
//!
//! This module knows nothing about environments: it maps observation batches to
//! action-distribution parameters and gradients back to parameters.

pub mod adam;
pub mod heads;
pub mod network;

pub use adam::Adam;
pub use heads::{ActionHead, Categorical, Gaussian};
pub use network::{Activation, Architecture, GradientReach, Tape, Workspace};
