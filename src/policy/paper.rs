//! The networks of the paper's two examples (section 5 and its appendix), built from
//! plain sizes so that the policy module stays independent of scenario files.

use super::architecture::{Activation, Architecture};
use super::heads::Gaussian;

/// Section 5.1: `[y; m] -> softmax(beta W_m [y; m]) = m -> linear -> softmax`.
pub fn grid_network(obs_dim: usize, memory_dim: usize, beta: f64, actions: usize) -> Architecture {
    grid_network_over(obs_dim, memory_dim, beta, actions, 1)
}

/// [`grid_network`] with `memory_steps` memory matrices `W_m_t` (section 4's
/// time-varying memory; 1: time-invariant).
pub fn grid_network_over(
    obs_dim: usize,
    memory_dim: usize,
    beta: f64,
    actions: usize,
    memory_steps: usize,
) -> Architecture {
    Architecture::with_memory_steps(
        obs_dim,
        &[],
        memory_dim,
        Activation::Softmax { beta },
        actions,
        memory_steps,
    )
}

/// The grid's `m_{-1}`: one-hot on memory state 0, the start state S.
pub fn grid_initial_memory(memory_dim: usize) -> Vec<f32> {
    let mut m = vec![0.0; memory_dim];
    m[0] = 1.0;
    m
}

/// The appendix's maze network: `[y; m] -> ELU -> tanh -> tanh (W_m, no bias) = m ->
/// Gaussian`, with the first hidden layer ELU and the others tanh.
pub fn maze_network(obs_dim: usize, hidden: &[usize], memory_dim: usize) -> Architecture {
    maze_network_over(obs_dim, hidden, memory_dim, 1)
}

/// [`maze_network`] with `memory_steps` memory matrices `W_m_t` (section 4's
/// time-varying memory; 1: time-invariant).
pub fn maze_network_over(
    obs_dim: usize,
    hidden: &[usize],
    memory_dim: usize,
    memory_steps: usize,
) -> Architecture {
    let hidden: Vec<(usize, Activation)> = hidden
        .iter()
        .enumerate()
        .map(|(i, &w)| {
            (
                w,
                if i == 0 {
                    Activation::Elu
                } else {
                    Activation::Tanh
                },
            )
        })
        .collect();
    Architecture::with_memory_steps(
        obs_dim,
        &hidden,
        memory_dim,
        Activation::Tanh,
        2,
        memory_steps,
    )
}

/// The maze's Gaussian turn-command head: mean `mean_scale x z_0`, variance `exp(z_1) + 1e-3`.
pub fn maze_head(mean_scale: f64) -> Gaussian {
    Gaussian {
        mean_scale,
        min_variance: 1e-3,
    }
}
