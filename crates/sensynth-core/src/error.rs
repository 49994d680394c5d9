//! The one error type of the core. Every variant carries the context a user needs to find the
//! offending input; "no winning strategy" is a result, never an error.

use thiserror::Error;

/// Result alias used throughout the core.
pub type Result<T> = std::result::Result<T, Error>;

/// Everything that can go wrong in the core, with the offending values.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum Error {
    /// A state id outside `0..num_states`.
    #[error("{context}: state {id} does not exist (the model has {num_states} states)")]
    UnknownState {
        /// Where the id was found.
        context: String,
        /// The offending id.
        id: i64,
        /// How many states there are.
        num_states: usize,
    },
    /// An action id or name not declared for the player who owns the source state.
    #[error("state {state}: action {action} is not a declared {player} action")]
    UnknownAction {
        /// Source state.
        state: u32,
        /// The action, as given.
        action: String,
        /// Owner of the state ("system" or "environment").
        player: String,
    },
    /// Two transitions for the same (state, action): the arena must be deterministic.
    #[error("state {state}: two transitions for action '{action}' (the transition function must be deterministic)")]
    DuplicateTransition {
        /// Source state.
        state: u32,
        /// Action name.
        action: String,
    },
    /// An observation class that holds states of two owners.
    #[error("observation {obs} holds {first_owner} state {first} and {second_owner} state {second}; the turn must be observable")]
    MixedObservation {
        /// Observation id.
        obs: u32,
        /// A state in it (the system's, when one of the two is).
        first: u32,
        /// Its owner.
        first_owner: &'static str,
        /// A state of another owner in it.
        second: u32,
        /// Its owner.
        second_owner: &'static str,
    },
    /// An owner code other than 1 (system), 2 (environment) or 3 (random).
    #[error("state {state}: owner must be 1 (system), 2 (environment) or 3 (random), got {code}")]
    BadOwner {
        /// The state.
        state: usize,
        /// The code given.
        code: i64,
    },
    /// A transition probability that is not a distribution of a random state: not positive,
    /// given on a state that is not random, given for some of a state's moves only, or not
    /// summing to 1; also a random state without moves.
    #[error("{context}: {msg}")]
    BadProbability {
        /// Where (the transition or the state).
        context: String,
        /// What is wrong.
        msg: String,
    },
    /// An id outside its range (an observation, a sensor key).
    #[error("{what}: {value} is not a valid id (expected 0..{limit})")]
    BadId {
        /// Which array and position.
        what: String,
        /// The value given.
        value: i64,
        /// The exclusive upper bound.
        limit: u64,
    },
    /// The initial set is empty.
    #[error("the set of initial states is empty")]
    EmptyInitial,
    /// Two arrays that must have the same length do not.
    #[error("{what}: expected length {expected}, got {got}")]
    LengthMismatch {
        /// Which array.
        what: String,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A proposition name that the model does not define.
    #[error("unknown proposition '{name}' (known: {known})")]
    UnknownProposition {
        /// The unknown name.
        name: String,
        /// The known names, comma separated.
        known: String,
    },
    /// An automaton with two transitions for one letter, or several initial states.
    #[error("automaton is not deterministic: {detail}")]
    NotDeterministic {
        /// Where the non-determinism is.
        detail: String,
    },
    /// An automaton whose acceptance condition is not Büchi.
    #[error(
        "automaton acceptance '{acceptance}' is not a Büchi condition (expected Inf(0), t or f)"
    )]
    NotBuchi {
        /// The acceptance condition as written.
        acceptance: String,
    },
    /// A syntax error in a HOA document.
    #[error("HOA line {line}: {msg}")]
    HoaParse {
        /// 1-based line.
        line: usize,
        /// What is wrong.
        msg: String,
    },
    /// An observation that no state of the belief can produce.
    #[error("observation {obs} is impossible from belief {belief:?}")]
    ImpossibleObservation {
        /// The last belief (state ids).
        belief: Vec<u32>,
        /// The observation.
        obs: u32,
    },
    /// A size or work budget was exceeded.
    #[error("{what} exceeds the budget of {limit}")]
    BudgetExceeded {
        /// What grew too large.
        what: String,
        /// The limit.
        limit: u64,
    },
    /// A computation that would need more memory than its budget.
    #[error("{what} needs about {}, over the memory budget of {}", gib(*.need), gib(*.limit))]
    MemoryBudget {
        /// What would be built, with its sizes.
        what: String,
        /// Estimated bytes.
        need: u64,
        /// The budget in bytes.
        limit: u64,
    },
    /// A belief where neither f_P nor f_S is defined and allow(B) is empty: no fallback.
    #[error("dead end at belief {belief:?}: no progress action, no sensing strategy, and allow(B) is empty")]
    DeadEnd {
        /// The belief (state ids).
        belief: Vec<u32>,
    },
    /// Two things of one kind with the same name (states, propositions, predicates, sensors).
    #[error("{what} '{name}' is declared twice")]
    DuplicateName {
        /// What kind of name ("sensor", "proposition", "predicate", ...).
        what: String,
        /// The name.
        name: String,
    },
    /// A name that cannot be printed on one line (it holds control characters).
    #[error("{what} {name:?}: a name must not contain control characters (line breaks, tabs)")]
    BadName {
        /// What kind of name.
        what: String,
        /// The name.
        name: String,
    },
    /// A name that refers to nothing the model declares.
    #[error("{context}: unknown {what} '{name}' (known: {known})")]
    UnknownName {
        /// Where the name was used.
        context: String,
        /// What kind of name.
        what: String,
        /// The name.
        name: String,
        /// Known names, comma separated (abbreviated).
        known: String,
    },
    /// A malformed document other than HOA (a sensing cache, a game file read by the core).
    #[error("{what}: {msg}")]
    Format {
        /// Which document.
        what: String,
        /// What is wrong, with the line where known.
        msg: String,
    },
    /// A system action that no state of the belief enables.
    #[error("{context}: action '{action}' is not enabled at any state of the belief {belief:?}")]
    NotEnabled {
        /// The call.
        context: String,
        /// The action name.
        action: String,
        /// The belief (state ids, abbreviated).
        belief: Vec<u32>,
    },
    /// A result used with a model it does not belong to.
    #[error("{context}: the {what} belongs to another game")]
    WrongGame {
        /// The call.
        context: String,
        /// What was passed ("solution", "sensing cache", ...).
        what: String,
    },
    /// A user callback (environment policy, successor function) raised; the caller holds the
    /// original exception.
    #[error("{0}: the callback raised")]
    Callback(String),
    /// A call that makes no sense in the current state of an object, or a bad argument.
    #[error("{0}")]
    InvalidArgument(String),
}

/// Bytes in GiB (or MiB, KiB for small sizes) with three significant digits, never "0.0 GiB".
pub fn gib(bytes: u64) -> String {
    let sig3 = |x: f64, unit: &str| {
        let decimals = (2 - x.log10().floor() as i32).clamp(0, 3) as usize;
        format!("{x:.decimals$} {unit}")
    };
    let b = bytes as f64;
    if b >= 0.1 * (1u64 << 30) as f64 {
        sig3(b / (1u64 << 30) as f64, "GiB")
    } else if bytes >= 1 << 20 {
        sig3(b / (1u64 << 20) as f64, "MiB")
    } else {
        sig3(b.max(1.0) / 1024.0, "KiB")
    }
}

impl Error {
    /// Shorthand for [`Error::InvalidArgument`].
    pub fn invalid(msg: impl Into<String>) -> Self {
        Error::InvalidArgument(msg.into())
    }

    /// [`Error::UnknownName`] with the known names listed (at most 20).
    pub fn unknown_name<'a>(
        context: impl Into<String>,
        what: &str,
        name: &str,
        known: impl IntoIterator<Item = &'a str>,
    ) -> Self {
        let all: Vec<&str> = known.into_iter().collect();
        let mut list = all.iter().take(20).copied().collect::<Vec<_>>().join(", ");
        if all.len() > 20 {
            list.push_str(", ...");
        }
        if all.is_empty() {
            list = "none".into();
        }
        Error::UnknownName {
            context: context.into(),
            what: what.into(),
            name: name.into(),
            known: list,
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn sizes_read_at_a_glance() {
        assert_eq!(super::gib(3 << 30), "3.00 GiB");
        assert_eq!(super::gib(103_600_000), "98.8 MiB");
        assert_eq!(super::gib(12 << 30), "12.0 GiB");
        assert_eq!(super::gib(2048), "2.00 KiB");
        assert_eq!(super::gib(50 << 20), "50.0 MiB");
    }
}
