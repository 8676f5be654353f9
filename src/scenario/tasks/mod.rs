//! The `[tasks]` section of a scenario file: the known-answer memory tasks (T-maze,
//! repeat-previous, repeat-first, parity, counting) as data (which task, its
//! difficulty, what its answer is known to be) and how a trained policy is read
//! (its fixed evaluation episodes, the quantisation of its memory). Typed here, as
//! written in raw.rs, checked with its defaults in check.rs.

mod check;
mod raw;

pub(super) use raw::RawTasks;

/// A `[tasks]` section: the task and how its policies are evaluated.
#[derive(Clone, Debug, PartialEq)]
pub struct TasksConfig {
    /// The task with its difficulty.
    pub task: Task,
    /// The evaluation episodes and the reading of the memory.
    pub evaluate: TasksEvaluate,
}

/// `[tasks.evaluate]`: fixed seeded episodes, and how the carried memory becomes a
/// machine.
#[derive(Clone, Debug, PartialEq)]
pub struct TasksEvaluate {
    /// Episodes of the evaluation suite, drawn from `seed`: success, accuracy and the
    /// machine are read on them.
    pub episodes: usize,
    /// Fresh episodes, drawn from `seed + 1`, on which the machine's fidelity is
    /// measured.
    pub fresh_episodes: usize,
    /// The suite's seed (the same episodes for every method and training seed).
    pub seed: u64,
    /// A live unit's value counts as +1 above this share of its largest magnitude on
    /// the suite, -1 below its negative, and as unsaturated (a third level) between.
    pub threshold: f32,
    /// Partitions the minimisation may try before it settles for a closed one that is
    /// not proven minimal.
    pub budget: usize,
}

/// One task whose minimal memory is known.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Task {
    /// Bakker's T-maze (NIPS 2001): a cue at cell 0, a corridor, a junction at cell
    /// `length` where up or down ends the episode.
    TMaze {
        /// The junction's cell (the corridor is cells 1..length-1).
        length: usize,
    },
    /// Act on the symbol shown `delay` steps earlier (POPGym's repeat-previous).
    RepeatPrevious {
        /// How many steps back.
        delay: usize,
    },
    /// Act on the episode's first symbol (a flag marks step 0).
    RepeatFirst,
    /// Act on the parity of every bit shown so far, this one included.
    Parity,
    /// Act on the number of ones shown so far, modulo `modulo`.
    Count {
        /// n.
        modulo: usize,
    },
}

/// Steps of an episode of the symbol tasks (every task but the T-maze).
pub const SYMBOL_STEPS: usize = 50;

impl Task {
    /// Steps before an episode is cut: `2 L + 10` for the T-maze, [`SYMBOL_STEPS`] else.
    pub fn horizon(&self) -> usize {
        match *self {
            Task::TMaze { length } => 2 * length + 10,
            _ => SYMBOL_STEPS,
        }
    }

    /// Width of one observation (a one-hot vector, the repeat-first flag besides).
    pub fn obs_dim(&self) -> usize {
        match self {
            Task::TMaze { .. } => 4,
            Task::RepeatPrevious { .. } => 4,
            Task::RepeatFirst => 5,
            Task::Parity | Task::Count { .. } => 2,
        }
    }

    /// Number of actions.
    pub fn actions(&self) -> usize {
        match *self {
            Task::TMaze { .. } => 3,
            Task::RepeatPrevious { .. } | Task::RepeatFirst => 4,
            Task::Parity => 2,
            Task::Count { modulo } => modulo,
        }
    }

    /// Symbols an episode draws uniformly (the T-maze's cue: up or down).
    pub fn alphabet(&self) -> usize {
        match self {
            Task::TMaze { .. } => 2,
            Task::RepeatPrevious { .. } | Task::RepeatFirst => 4,
            Task::Parity | Task::Count { .. } => 2,
        }
    }

    /// The smallest number of memory states carried from one step to the next (a Mealy
    /// machine) with which a policy solves the task.
    pub fn minimal_states(&self) -> usize {
        match *self {
            Task::TMaze { .. } => 2,
            Task::RepeatPrevious { delay } => 4usize.pow(delay as u32),
            Task::RepeatFirst => 4,
            Task::Parity => 2,
            Task::Count { modulo } => modulo,
        }
    }

    /// The first step whose carried state counts in the machine: the delay of
    /// repeat-previous (the states of its first steps hold a partial history no
    /// later step needs), 0 for the others.
    pub fn warm_up(&self) -> usize {
        match *self {
            Task::RepeatPrevious { delay } => delay,
            _ => 0,
        }
    }

    /// The task's name as `[tasks] task` spells it.
    pub fn name(&self) -> &'static str {
        match self {
            Task::TMaze { .. } => "tmaze",
            Task::RepeatPrevious { .. } => "repeat-previous",
            Task::RepeatFirst => "repeat-first",
            Task::Parity => "parity",
            Task::Count { .. } => "count",
        }
    }

    /// Its difficulty key and value (`length`, `delay`, `modulo`), if it has one.
    pub fn difficulty(&self) -> Option<(&'static str, usize)> {
        match *self {
            Task::TMaze { length } => Some(("length", length)),
            Task::RepeatPrevious { delay } => Some(("delay", delay)),
            Task::Count { modulo } => Some(("modulo", modulo)),
            Task::RepeatFirst | Task::Parity => None,
        }
    }

    /// The task's name with its difficulty: `tmaze-10`, `repeat-previous-2`, `count-3`.
    pub fn label(&self) -> String {
        match *self {
            Task::TMaze { length } => format!("tmaze-{length}"),
            Task::RepeatPrevious { delay } => format!("repeat-previous-{delay}"),
            Task::RepeatFirst => "repeat-first".into(),
            Task::Parity => "parity".into(),
            Task::Count { modulo } => format!("count-{modulo}"),
        }
    }
}
