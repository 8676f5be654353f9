//! How a network's initial weights are drawn.

/// How initial weights are drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Init {
    /// Weights and biases ~ U(-1/sqrt(fan_in), 1/sqrt(fan_in)): PyTorch's default for
    /// linear layers, which the authors' grid and maze code use.
    #[default]
    FanIn,
    /// Weights ~ U(-sqrt(6 / (fan_in + fan_out)), +..), biases 0: Keras's default,
    /// which the authors' vision code uses (for a convolution the fans count kernel
    /// positions: `k k c_in` and `k k filters`).
    Glorot,
}

impl Init {
    /// The bound of the uniform draw of a weight with these fans.
    pub fn bound(self, fan_in: usize, fan_out: usize) -> f64 {
        match self {
            Init::FanIn => 1.0 / (fan_in as f64).sqrt(),
            Init::Glorot => (6.0 / (fan_in + fan_out) as f64).sqrt(),
        }
    }
}
