//! Python exceptions of `jointload` and the mapping from [`jointload::Error`].
//!
//! ```text
//! ValueError
//! └── JointloadError
//!     ├── ModelError   bad chain description (at construction)
//!     ├── ShapeError   an array of the wrong shape
//!     └── InputError   a value outside its domain (tension < 0, coincident attachments, options)
//! ```
//!
//! The message is the core error's `Display`: it names the argument, what was expected, what
//! was found and the first offending index. Sample indices are flat C-order indices into the
//! batch shape (`numpy.unravel_index(sample, batch_shape)` gives the position).

use jointload::{Error, Extent};
use pyo3::exceptions::{PyException, PyMemoryError, PyValueError};
use pyo3::{PyErr, Python};

pyo3::create_exception!(
    jointload,
    JointloadError,
    PyValueError,
    "Base class of every jointload error; a subclass of ValueError."
);
pyo3::create_exception!(
    jointload,
    ModelError,
    JointloadError,
    "The chain is not a valid model for what is asked: a bad description (raised when the chain is built), a mass matrix that is singular (raised by mass_matrix, forward_dynamics and induced), or constraints that leave no freedom or are redundant (induced)."
);
pyo3::create_exception!(jointload, ShapeError, JointloadError, "An input array has the wrong shape.");
pyo3::create_exception!(
    jointload,
    InputError,
    JointloadError,
    "An input has a value outside its domain (negative tension, coincident muscle attachments, bad option)."
);

thread_local! {
    /// The exception a signal handler raised during a detached batch ([`interrupted`]), to be
    /// raised when the batch has stopped.
    static PENDING: std::cell::RefCell<Option<PyErr>> = const { std::cell::RefCell::new(None) };
}

/// The core's interrupt check (registered at import): runs Python's signal handlers, on the
/// thread that started the batch, while a long batch runs (between its parts on one thread,
/// every 50 ms at most while several threads work); a handler that raises
/// (Ctrl-C: KeyboardInterrupt) stops the batch, and that exception is raised once it has.
pub fn interrupted() -> bool {
    Python::attach(|py| match py.check_signals() {
        Ok(()) => false,
        Err(e) => {
            PENDING.with(|p| *p.borrow_mut() = Some(e));
            true
        }
    })
}

/// The Python exception for a core error. One exhaustive `match` over the variants, with no
/// wildcard arm: a new variant does not compile until it is mapped here.
pub fn to_py(err: Error) -> PyErr {
    let message = err.to_string();
    match err {
        Error::NoLinks
        | Error::NonFinite { .. }
        | Error::NonPositiveMass { .. }
        | Error::NonPositive { .. }
        | Error::UnactuatedJoint { .. }
        | Error::Negative { .. }
        | Error::UnknownBody { .. }
        | Error::BodyIndexOutOfRange { .. }
        | Error::MuscleOnOneBody { .. }
        | Error::DuplicateName { .. }
        | Error::SingularMassMatrix { .. }
        | Error::InvalidConstraints { .. } => ModelError::new_err(message),
        Error::Shape { .. } => ShapeError::new_err(message),
        Error::NegativeTension { .. }
        | Error::CoincidentAttachments { .. }
        | Error::InvalidOption { .. }
        | Error::MissingInput { .. }
        | Error::UnusedInput { .. }
        | Error::ConstrainedContactLoad { .. } => InputError::new_err(message),
        Error::Interrupted { .. } => PENDING
            .with(|p| p.borrow_mut().take())
            .unwrap_or_else(|| pyo3::exceptions::PyKeyboardInterrupt::new_err(message)),
    }
}

/// Whether an error raised by user code during a conversion (`__array__`, `__float__`,
/// `__index__`, `__iter__`) must pass through untouched instead of being reported as a bad
/// argument: the `BaseException`s that are not `Exception`s (KeyboardInterrupt, SystemExit,
/// GeneratorExit) and MemoryError.
pub fn passes_through(e: &PyErr) -> bool {
    Python::attach(|py| !e.is_instance_of::<PyException>(py) || e.is_instance_of::<PyMemoryError>(py))
}

/// `e` itself if it [`passes_through`], else the error `replace` makes.
pub fn or_replace(e: PyErr, replace: impl FnOnce() -> PyErr) -> PyErr {
    if passes_through(&e) {
        e
    } else {
        replace()
    }
}

/// An [`InputError`] for an option given a value outside its domain, worded like the core's
/// [`Error::InvalidOption`].
pub fn invalid_option(argument: &str, expected: &str, found: impl std::fmt::Display) -> PyErr {
    to_py(Error::InvalidOption {
        argument: argument.to_owned(),
        expected: expected.to_owned(),
        found: found.to_string(),
    })
}

/// A [`ShapeError`]: the core's [`Error::Shape`] (`argument` should be `expected`, laid out
/// as `layout`, and is `found`).
pub fn shape(argument: &str, expected: Extent, found: Extent, layout: impl Into<String>) -> PyErr {
    to_py(Error::shape(argument, expected, found, layout))
}
