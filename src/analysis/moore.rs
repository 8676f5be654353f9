//! Reading a Moore machine off a greedy rollout (paper section 5.1): the memory state
//! at step t is `argmax m_t`, the state's output is the greedy action.

/// A node of the recovered machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Node {
    /// `S`: the initial memory `m_{-1}`, which the network does not produce.
    Start,
    /// `m_i`: memory dimension `i` is the argmax.
    Memory(usize),
    /// `T`: the episode is over (goal observed).
    Terminal,
}

/// One step of a greedy episode as the machine sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct TraceStep {
    /// Label of the observation `y_t` that led into this step's state.
    pub observation: String,
    /// `argmax m_t`.
    pub memory: usize,
    /// The greedy action's name.
    pub action: String,
    /// False when the episode was already over and the action forced.
    pub live: bool,
}

/// A recovered Moore machine.
#[derive(Clone, Debug, PartialEq)]
pub struct MooreMachine {
    /// Visited nodes in order, starting with `S` (and ending with `T` if the goal was observed).
    pub sequence: Vec<Node>,
    /// The action output of each memory state (the first one seen, if it varied).
    pub outputs: Vec<(usize, String)>,
    /// Distinct transitions `(from, observation, to)` in order of first use.
    pub transitions: Vec<(Node, String, Node)>,
    /// True if some memory state emitted different actions at different steps, i.e.
    /// the argmax does not capture the policy and this is not a proper Moore machine.
    pub inconsistent: bool,
}

impl MooreMachine {
    /// Builds the machine from a greedy trace; `goal_observation` labels the edge into `T`.
    pub fn from_trace(trace: &[TraceStep], goal_observation: Option<&str>) -> Self {
        let mut sequence = vec![Node::Start];
        let mut outputs: Vec<(usize, String)> = Vec::new();
        let mut transitions: Vec<(Node, String, Node)> = Vec::new();
        let mut inconsistent = false;
        let add = |from: Node, obs: &str, to: Node, transitions: &mut Vec<(Node, String, Node)>| {
            if !transitions
                .iter()
                .any(|(f, o, t)| *f == from && o == obs && *t == to)
            {
                transitions.push((from, obs.to_owned(), to));
            }
        };
        for step in trace.iter().filter(|s| s.live) {
            let node = Node::Memory(step.memory);
            let from = *sequence.last().expect("sequence starts with S");
            add(from, &step.observation, node, &mut transitions);
            sequence.push(node);
            match outputs.iter().find(|(m, _)| *m == step.memory) {
                Some((_, a)) => inconsistent |= *a != step.action,
                None => outputs.push((step.memory, step.action.clone())),
            }
        }
        if let Some(obs) = goal_observation {
            let from = *sequence.last().expect("sequence starts with S");
            add(from, obs, Node::Terminal, &mut transitions);
            sequence.push(Node::Terminal);
        }
        MooreMachine {
            sequence,
            outputs,
            transitions,
            inconsistent,
        }
    }

    /// Number of memory states used (S and T excluded).
    pub fn memory_states(&self) -> usize {
        self.outputs.len()
    }

    /// Display name of a node: `S`, `T`, or `m4[up]`.
    pub fn node_label(&self, node: Node) -> String {
        match node {
            Node::Start => "S".into(),
            Node::Terminal => "T".into(),
            Node::Memory(i) => {
                let action = self
                    .outputs
                    .iter()
                    .find(|(m, _)| *m == i)
                    .map(|(_, a)| a.as_str())
                    .unwrap_or("?");
                format!("m{i}[{action}]")
            }
        }
    }

    /// The visited sequence, e.g. `S -> m4[up] -> m7[right] -> ... -> T`.
    pub fn sequence_string(&self) -> String {
        self.sequence
            .iter()
            .map(|&n| self.node_label(n))
            .collect::<Vec<_>>()
            .join(" -> ")
    }
}
