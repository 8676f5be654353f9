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

#[test]
fn minimisation_merges_states_with_equal_outputs_and_successors() {
    use amr::analysis::{MooreMachine, Node, TraceStep};
    let step = |m: usize, a: &str| TraceStep {
        observation: "y=0".into(),
        memory: m,
        action: a.into(),
        live: true,
    };
    // m1[up] -> m2[right] -> m3[up] -> m2[right] -> m3[up]: m1 and m3 both say up and
    // go to m2 on y=0, so they are one state.
    let trace = [
        step(1, "up"),
        step(2, "right"),
        step(3, "up"),
        step(2, "right"),
        step(3, "up"),
    ];
    let raw = MooreMachine::from_trace(&trace, None);
    assert_eq!(raw.memory_states(), 3);
    let min = raw.minimise();
    assert_eq!(min.memory_states(), 2);
    assert_eq!(min.classes[0], vec![Node::Start]);
    let up = min.class_of(Node::Memory(1)).unwrap();
    assert_eq!(min.class_of(Node::Memory(3)), Some(up));
    assert_ne!(min.class_of(Node::Memory(2)), Some(up));
    let right = min.class_of(Node::Memory(2)).unwrap();
    assert_eq!(min.next(up, "y=0"), Some(right));
    assert_eq!(min.next(right, "y=0"), Some(up));
    assert_eq!(min.outputs[up].as_deref(), Some("up"));
    // Drawn: S -> m_up -> m_right -> m_up ...
    let drawn = min.as_machine(&raw);
    assert_eq!(drawn.memory_states(), 2);
    // Equal outputs but different successors stay apart: m1 -> m2[right], m3 -> m4[left].
    let trace = [
        step(1, "up"),
        step(2, "right"),
        step(3, "up"),
        step(4, "left"),
    ];
    assert_eq!(
        MooreMachine::from_trace(&trace, None)
            .minimise()
            .memory_states(),
        4
    );
}

#[test]
fn a_redundant_machine_minimises_and_its_fidelity_shows_where_it_holds() {
    use amr::analysis::machine_fidelity;
    // S -> m1[up] -> m2[right] -> m3[up] -> m4[right] -> m1 ...: the 2-state machine
    // written with 4 states.
    let (arch, p) = hand_built(
        &[(0, 1), (1, 2), (2, 3), (3, 4), (4, 1)],
        &[(1, 0), (2, 1), (3, 0), (4, 1)],
    );
    let initial = grid_initial_memory(D);
    // Six steps, short of the goal: a machine read off one trace is partial (m4 would
    // also have an edge to T that m2 lacks), and a missing edge keeps states apart.
    let short = GridConfig {
        horizon: 6,
        ..grid()
    };
    let ep = greedy_episode(&short, &arch, &p, &initial);
    assert!(!ep.success && ep.machine.memory_states() == 4);
    let min = ep.machine.minimise();
    assert_eq!(min.memory_states(), 2);
    let full = greedy_episode(&grid(), &arch, &p, &initial);
    assert_eq!(
        full.machine.minimise().memory_states(),
        4,
        "m4 -> T on y=1, m2 has no such edge"
    );
    // The open grid shows y=0 everywhere but at the goal, whatever the actions: the
    // machine meets only observations it knows and never disagrees with the network.
    assert_eq!(
        machine_fidelity(&short, &arch, &p, &initial, &min, 300, 7),
        1.0
    );
    // With walls and obstacles random paths see occupancy bits the greedy path never
    // saw; the machine has no transition for them (the network still acts).
    let walled = GridConfig {
        obstacles: vec![[4, 2], [3, 3]],
        border: Border::Wall,
        ..grid()
    };
    let ep = greedy_episode(&walled, &arch, &p, &initial);
    let f = machine_fidelity(&walled, &arch, &p, &initial, &ep.machine.minimise(), 300, 7);
    assert!(f < 0.9, "fidelity {f}");
}
