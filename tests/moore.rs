//! Moore-machine recovery on hand-built grid policies.

use amr::analysis::greedy_episode;
use amr::policy::paper::grid_initial_memory;
use amr::policy::{Activation, Architecture};
use amr::scenario::{Border, GridConfig};

const D: usize = 10;
const OBS: usize = 5;

fn grid() -> GridConfig {
    crate::common::paper_grid()
}

/// A network whose memory follows `next[state]` from S = 0 and whose head emits
/// `action[state]`: W_m(j, OBS + i) = 1 routes state i to j, the head picks the action.
fn hand_built(next: &[(usize, usize)], action: &[(usize, usize)]) -> (Architecture, Vec<f32>) {
    let arch = Architecture::new(OBS, &[], D, Activation::Softmax { beta: 100.0 }, 5);
    let mut p = vec![0.0f32; arch.num_params];
    let wm = arch.memory_weights();
    let cols = OBS + D;
    for &(from, to) in next {
        p[wm.start + to * cols + OBS + from] = 1.0;
    }
    let head = arch.head();
    for &(state, a) in action {
        p[head.weight_offset + a * D + state] = 5.0;
    }
    (arch, p)
}

#[test]
fn two_state_machine_alternating_up_right() {
    // S -> m4 (up) -> m7 (right) -> m4 ...
    let (arch, p) = hand_built(&[(0, 4), (4, 7), (7, 4)], &[(4, 0), (7, 1)]);
    let ep = greedy_episode(&grid(), &arch, &p, &grid_initial_memory(D));
    assert!(ep.success, "the alternating policy reaches the goal");
    assert_eq!(ep.machine.memory_states(), 2);
    assert!(!ep.machine.inconsistent);
    assert_eq!(
        ep.cost,
        36.0 / 8.0,
        "every monotone path costs (8+7+...+0)/8"
    );
    assert_eq!(
        ep.machine.sequence_string(),
        "S -> m4[up] -> m7[right] -> m4[up] -> m7[right] -> m4[up] -> m7[right] -> m4[up] -> m7[right] -> T"
    );
    assert_eq!(
        ep.machine.transitions.len(),
        4,
        "S->m4, m4->m7, m7->m4, m7->T"
    );
}

#[test]
fn four_state_machine_up_up_right_right() {
    let (arch, p) = hand_built(
        &[(0, 1), (1, 2), (2, 3), (3, 4), (4, 1)],
        &[(1, 0), (2, 0), (3, 1), (4, 1)],
    );
    let ep = greedy_episode(&grid(), &arch, &p, &grid_initial_memory(D));
    assert!(ep.success);
    assert_eq!(ep.machine.memory_states(), 4);
    assert_eq!(
        ep.machine.sequence_string(),
        "S -> m1[up] -> m2[up] -> m3[right] -> m4[right] -> m1[up] -> m2[up] -> m3[right] -> m4[right] -> T"
    );
}

#[test]
fn states_after_a_collision_do_not_count() {
    // m1 (left) walks off the grid at once; the forced stops that follow choose nothing.
    let (arch, p) = hand_built(&[(0, 1), (1, 2), (2, 3), (3, 1)], &[(1, 3), (2, 0), (3, 1)]);
    let walled = GridConfig {
        border: Border::Wall,
        ..grid()
    };
    let ep = greedy_episode(&walled, &arch, &p, &grid_initial_memory(D));
    assert!(!ep.success);
    assert_eq!(ep.cost, 9.0, "stuck at the start for all 9 cost terms");
    assert_eq!(ep.machine.memory_states(), 1);
    assert_eq!(ep.machine.sequence_string(), "S -> m1[left]");
}
