//! The paper's two methods: plain PG and AMR-PG (PG with the memory penalty).

use serde::Deserialize;

/// Which learner a run trains: the paper's two columns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Plain REINFORCE: AMR-PG with `lambda = 0`.
    Pg,
    /// REINFORCE with the group-LASSO memory penalty.
    Amr,
}

impl Method {
    /// Both methods, PG first.
    pub const ALL: [Method; 2] = [Method::Pg, Method::Amr];

    /// The method named `key` (see [`Method::key`]).
    pub fn from_key(key: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.key() == key)
    }

    /// Name used in scenario files, entity paths and checkpoints (`pg`, `amr`).
    pub fn key(self) -> &'static str {
        match self {
            Method::Pg => "pg",
            Method::Amr => "amr",
        }
    }

    /// Name for people (`PG`, `AMR-PG`).
    pub fn label(self) -> &'static str {
        match self {
            Method::Pg => "PG",
            Method::Amr => "AMR-PG",
        }
    }
}
