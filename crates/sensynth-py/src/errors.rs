//! The one mapping from core errors to Python exceptions (classes defined in
//! `sensynth/errors.py`, so that they can also inherit the fitting built-in).

use pyo3::prelude::*;
use sensynth_core::Error;

fn class_of(e: &Error) -> &'static str {
    // Exhaustive on purpose: a new core variant must be given a class here.
    match e {
        Error::UnknownState { .. }
        | Error::UnknownAction { .. }
        | Error::DuplicateTransition { .. }
        | Error::MixedObservation { .. }
        | Error::EmptyInitial
        | Error::BadOwner { .. }
        | Error::BadProbability { .. }
        | Error::BadId { .. }
        | Error::LengthMismatch { .. }
        | Error::DuplicateName { .. }
        | Error::BadName { .. }
        | Error::UnknownName { .. } => "ModelError",
        Error::UnknownProposition { .. }
        | Error::NotDeterministic { .. }
        | Error::NotBuchi { .. } => "SpecError",
        Error::HoaParse { .. } | Error::Format { .. } => "FormatError",
        Error::ImpossibleObservation { .. } => "ObservationError",
        Error::BudgetExceeded { .. } | Error::MemoryBudget { .. } => "BudgetError",
        Error::DeadEnd { .. } => "DeadEndError",
        Error::InvalidArgument(_)
        | Error::NotEnabled { .. }
        | Error::WrongGame { .. }
        | Error::Callback(_) => "InvalidArgumentError",
    }
}

/// An instance of the `sensynth.errors` class `class` with message `msg`.
pub fn error_of_class(class: &str, msg: String) -> PyErr {
    Python::attach(
        |py| match py.import("sensynth.errors").and_then(|m| m.getattr(class)) {
            Ok(cls) => match cls.call1((msg.clone(),)) {
                Ok(inst) => PyErr::from_value(inst),
                Err(err) => err,
            },
            Err(err) => err,
        },
    )
}

/// Convert a core error into the matching `sensynth.errors` exception.
pub fn to_py(e: Error) -> PyErr {
    error_of_class(class_of(&e), e.to_string())
}

/// `Result` extension: `.py()?` maps a core error.
pub trait IntoPy<T> {
    /// Map the error.
    fn py(self) -> PyResult<T>;
}

impl<T> IntoPy<T> for sensynth_core::Result<T> {
    fn py(self) -> PyResult<T> {
        self.map_err(to_py)
    }
}
