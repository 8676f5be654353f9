//! The known-answer memory tasks (T-maze, repeat-previous, repeat-first, parity,
//! counting) as data: which task, its difficulty, and what its answer is known to be.
//! Not yet a section of a scenario file: `env::tasks` runs them.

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
