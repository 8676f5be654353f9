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

/// A machine with its equivalent states merged (Moore's partition refinement).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MinimalMachine {
    /// The classes of equivalent nodes, each sorted; the class of `S` first.
    pub classes: Vec<Vec<Node>>,
    /// Each class's output: the action of its memory states (`S` and `T` have none).
    pub outputs: Vec<Option<String>>,
    /// Transitions between classes `(from, observation, to)`, without repeats.
    pub transitions: Vec<(usize, String, usize)>,
}

impl MinimalMachine {
    /// Memory states left (classes of memory nodes).
    pub fn memory_states(&self) -> usize {
        self.outputs.iter().filter(|o| o.is_some()).count()
    }

    /// The class holding `node`.
    pub fn class_of(&self, node: Node) -> Option<usize> {
        self.classes.iter().position(|c| c.contains(&node))
    }

    /// The node standing for class `c`: `S` or `T` if it holds them, else `m_c`.
    pub fn node(&self, c: usize) -> Node {
        let class = &self.classes[c];
        if class.contains(&Node::Start) {
            Node::Start
        } else if class.contains(&Node::Terminal) {
            Node::Terminal
        } else {
            Node::Memory(c)
        }
    }

    /// This machine in the form of the one it came from (states `m_c` named by class),
    /// walking the original's visited sequence, for drawing.
    pub fn as_machine(&self, original: &MooreMachine) -> MooreMachine {
        let node = |n: Node| self.node(self.class_of(n).expect("classified"));
        let mut sequence: Vec<Node> = original.sequence.iter().map(|&n| node(n)).collect();
        sequence.dedup();
        MooreMachine {
            sequence,
            outputs: self
                .outputs
                .iter()
                .enumerate()
                .filter_map(|(c, o)| o.clone().map(|a| (c, a)))
                .collect(),
            transitions: self
                .transitions
                .iter()
                .map(|(f, o, t)| (self.node(*f), o.clone(), self.node(*t)))
                .collect(),
            inconsistent: original.inconsistent,
        }
    }

    /// Where class `from` goes on `observation`, if the machine says.
    pub fn next(&self, from: usize, observation: &str) -> Option<usize> {
        self.transitions
            .iter()
            .find(|(f, o, _)| *f == from && o == observation)
            .map(|t| t.2)
    }
}

impl MooreMachine {
    /// The equivalent machine with fewest states: nodes start in classes by output
    /// (`S`, `T` and each action apart), and a class splits until every node in it has,
    /// for every observation, successors in the same classes (an undefined successor
    /// counts as its own class).
    pub fn minimise(&self) -> MinimalMachine {
        let mut nodes: Vec<Node> = self.sequence.clone();
        for (f, _, t) in &self.transitions {
            nodes.push(*f);
            nodes.push(*t);
        }
        nodes.sort();
        nodes.dedup();
        let output = |n: Node| -> String {
            match n {
                Node::Start => "S".into(),
                Node::Terminal => "T".into(),
                Node::Memory(i) => self
                    .outputs
                    .iter()
                    .find(|(m, _)| *m == i)
                    .map(|(_, a)| format!("out {a}"))
                    .unwrap_or_default(),
            }
        };
        let mut observations: Vec<&str> = self.transitions.iter().map(|t| t.1.as_str()).collect();
        observations.sort();
        observations.dedup();
        let successors = |n: Node, o: &str| -> Vec<Node> {
            let mut s: Vec<Node> = self
                .transitions
                .iter()
                .filter(|(f, ob, _)| *f == n && ob == o)
                .map(|t| t.2)
                .collect();
            s.sort();
            s
        };
        // class[i] of nodes[i]; refine until the number of classes stops growing.
        let mut class = relabel(nodes.iter().map(|&n| output(n)).collect());
        loop {
            let index = |n: Node| nodes.iter().position(|&m| m == n).expect("known node");
            let keys: Vec<String> = nodes
                .iter()
                .enumerate()
                .map(|(i, &n)| {
                    let mut k = format!("{}", class[i]);
                    for o in &observations {
                        let to: Vec<usize> = successors(n, o)
                            .into_iter()
                            .map(|t| class[index(t)])
                            .collect();
                        k += &format!("|{o}:{to:?}");
                    }
                    k
                })
                .collect();
            let refined = relabel(keys);
            let done = refined.iter().max() == class.iter().max();
            class = refined;
            if done {
                break;
            }
        }
        let count = class.iter().max().map_or(0, |m| m + 1);
        let mut classes: Vec<Vec<Node>> = vec![Vec::new(); count];
        for (i, &n) in nodes.iter().enumerate() {
            classes[class[i]].push(n);
        }
        // The start's class first, the rest in order of first node.
        classes.sort_by_key(|c| (c[0] != Node::Start, c[0]));
        let class_of = |n: Node| {
            classes
                .iter()
                .position(|c| c.contains(&n))
                .expect("classified")
        };
        let outputs = classes
            .iter()
            .map(|c| match c[0] {
                Node::Memory(i) => self
                    .outputs
                    .iter()
                    .find(|(m, _)| *m == i)
                    .map(|(_, a)| a.clone()),
                _ => None,
            })
            .collect();
        let mut transitions: Vec<(usize, String, usize)> = Vec::new();
        for (f, o, t) in &self.transitions {
            let e = (class_of(*f), o.clone(), class_of(*t));
            if !transitions.contains(&e) {
                transitions.push(e);
            }
        }
        MinimalMachine {
            classes,
            outputs,
            transitions,
        }
    }
}

/// Each key's class: equal keys share one, numbered in order of first appearance
/// (the step of partition refinement that names the classes of a round).
pub(super) fn relabel<K: PartialEq>(keys: Vec<K>) -> Vec<usize> {
    let mut seen: Vec<K> = Vec::new();
    keys.into_iter()
        .map(|k| match seen.iter().position(|s| *s == k) {
            Some(i) => i,
            None => {
                seen.push(k);
                seen.len() - 1
            }
        })
        .collect()
}
