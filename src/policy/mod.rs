//! The policy: a recurrent network with hand-written BPTT, action heads, and Adam.
//!
//! This module knows nothing about environments: it maps observation batches to
//! action-distribution parameters and gradients back to parameters. A batch goes
//! [`Tape::reset`] -> [`forward_step`] per time step -> [`backward`]; the layer
//! table is an [`Architecture`]; [`paper`] holds the networks of the paper's examples.

pub mod activation;
pub mod adam;
pub mod architecture;
pub mod bptt;
pub mod cnn;
pub mod conv;
pub mod forward;
pub mod gated;
pub mod groups;
pub mod gru;
pub mod heads;
pub mod init;
pub mod layer;
pub mod lstm;
pub mod paper;
mod patches;
pub mod saliency;
pub mod tape;

pub use adam::Adam;
pub use architecture::{Activation, Architecture, Encoder, Layer, Memory, Stages};
pub use bptt::{backward, observation_gradient, Truncation, Workspace};
pub use forward::forward_step;
pub use groups::MemoryGroups;
pub use heads::{ActionHead, Categorical, Gaussian, GaussianPair};
pub use init::Init;
pub use tape::Tape;
