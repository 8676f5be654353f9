//! Hard memory reduction: the network without the memory dimensions the cut-off rule
//! removed. `W_m` keeps the rows of the kept dimensions; every layer that reads
//! `m_{t-1}` (the first cell layer) or `m_t` (the head) keeps the matching columns.
//! With tanh memory a dimension whose row of `W_m` is zero outputs exactly 0 at every
//! step, so removing it leaves the policy unchanged up to summation order. An encoder
//! in front of the cell (the vision kind's CNN) is kept whole.

use crate::policy::{Activation, Architecture};

/// A pruned network.
#[derive(Clone, Debug, PartialEq)]
pub struct Pruned {
    /// Its shape: `memory_dim` = the kept dimensions.
    pub arch: Architecture,
    /// Its parameters.
    pub params: Vec<f32>,
    /// The original indices of the kept memory dimensions.
    pub kept: Vec<usize>,
}

/// How much memory a network needs: floats of memory state per episode and parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Footprint {
    /// Memory state floats carried from step to step (D).
    pub memory_floats: usize,
    /// Parameters.
    pub params: usize,
}

impl Footprint {
    /// The footprint of `arch`.
    pub fn of(arch: &Architecture) -> Self {
        Footprint {
            memory_floats: arch.memory_dim,
            params: arch.num_params,
        }
    }
}

/// Removes every memory dimension not in `kept` (ascending original indices).
pub fn prune(arch: &Architecture, params: &[f32], kept: &[usize]) -> Pruned {
    assert_eq!(params.len(), arch.num_params);
    assert!(kept.windows(2).all(|w| w[0] < w[1]) && kept.iter().all(|&k| k < arch.memory_dim));
    let mem = arch.memory_layer();
    let hidden: Vec<(usize, Activation)> = arch.layers[..mem]
        .iter()
        .map(|l| (l.outputs, l.activation))
        .collect();
    let mut small = Architecture::with_memory_steps(
        arch.obs_dim,
        &hidden,
        kept.len(),
        arch.layers[mem].activation,
        arch.head_dim(),
        arch.memory_steps(),
    )
    .with_init(arch.init);
    let readout: Vec<(usize, Activation)> = arch.layers[arch.stages.readout.clone()]
        .iter()
        .map(|l| (l.outputs, l.activation))
        .collect();
    if !readout.is_empty() {
        small = small.with_readout(&readout);
    }
    // An encoder in front is untouched: the same layers, behind the smaller cell's
    // parameters, its weights copied as they are.
    if let Some(cnn) = arch.cnn() {
        small = small
            .with_encoder(cnn.image, &cnn.spec)
            .expect("the encoder fitted this image before");
    }
    let mut out = vec![0.0f32; small.num_params];
    if let (Some(old), Some(new)) = (arch.cnn(), small.cnn()) {
        out[new.params.clone()].copy_from_slice(&params[old.params.clone()]);
    }
    // The layer that reads the memory: the head, or the readout's first.
    let reader = mem + 1;
    for (li, (old, new)) in arch.layers.iter().zip(&small.layers).enumerate() {
        let rows: Vec<usize> = if li == mem {
            kept.to_vec()
        } else {
            (0..old.outputs).collect()
        };
        let cols: Vec<usize> = if li == 0 {
            // [y_t; m_{t-1}]: every observation, the kept memory dimensions.
            (0..arch.obs_dim)
                .chain(kept.iter().map(|&k| arch.obs_dim + k))
                .collect()
        } else if li == reader {
            kept.to_vec()
        } else {
            (0..old.inputs).collect()
        };
        debug_assert_eq!((rows.len(), cols.len()), (new.outputs, new.inputs));
        // A time-varying layer keeps the same columns of every step's matrix.
        let cols: Vec<usize> = (0..old.steps)
            .flat_map(|s| cols.iter().map(move |&c| s * old.inputs + c))
            .collect();
        let (old_width, new_width) = (old.inputs * old.steps, new.inputs * new.steps);
        for (nr, &r) in rows.iter().enumerate() {
            for (nc, &c) in cols.iter().enumerate() {
                out[new.weight_offset + nr * new_width + nc] =
                    params[old.weight_offset + r * old_width + c];
            }
        }
        if let (Some(ob), Some(nb)) = (old.bias_offset, new.bias_offset) {
            for (nr, &r) in rows.iter().enumerate() {
                out[nb + nr] = params[ob + r];
            }
        }
    }
    Pruned {
        arch: small,
        params: out,
        kept: kept.to_vec(),
    }
}
