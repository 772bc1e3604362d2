//! The one error type of the crate.
//!
//! Every variant carries what was wrong: the argument (or model item) by name, what was
//! expected and what was found, and the first offending index where there is one. Each
//! variant belongs to one [`ErrorKind`]: a bad model, a bad array shape, or bad values.
//!
//! The enum is deliberately not `#[non_exhaustive]`: the Python bindings map it with one
//! exhaustive `match`, so a new variant does not compile until it has been mapped.

use std::fmt;

/// The three families of bad input, as the Python package exposes them
/// (`ModelError`, `ShapeError`, `InputError`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// The chain description is not a valid model.
    Model,
    /// An input or output array has the wrong size.
    Shape,
    /// An input has a value outside its domain.
    Input,
    /// The computation was interrupted (not bad input).
    Interrupted,
}

impl fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ErrorKind::Model => "model error",
            ErrorKind::Shape => "shape error",
            ErrorKind::Input => "input error",
            ErrorKind::Interrupted => "interrupted",
        })
    }
}

/// Everything that can go wrong when building a chain or evaluating it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// The chain has no links.
    #[error("links: expected at least one link, found none")]
    NoLinks,

    /// A model number is NaN or infinite.
    #[error("{argument}: expected a finite number, found {found}")]
    NonFinite {
        /// Which model value, e.g. `links[2].mass`.
        argument: String,
        /// The value given.
        found: f64,
    },

    /// A link mass is zero or negative.
    #[error("{argument}: expected a mass > 0 kg, found {found}")]
    NonPositiveMass {
        /// e.g. `links[0].mass`.
        argument: String,
        /// The value given.
        found: f64,
    },

    /// A value that must be positive is zero or negative (a muscle's maximum force).
    #[error("{argument}: expected a value > 0 {unit}, found {found}")]
    NonPositive {
        /// e.g. `muscles[2].max_force`.
        argument: String,
        /// Its unit.
        unit: &'static str,
        /// The value given.
        found: f64,
    },

    /// A joint that static optimisation must balance is spanned by no muscle, and there is no
    /// reserve actuator to take its torque.
    #[error("joints: joint {joint} ({link:?}) is spanned by no muscle and has no reserve actuator (give reserves= or leave the joint out of joints=)")]
    UnactuatedJoint {
        /// The joint (1-based).
        joint: usize,
        /// The link distal to it.
        link: String,
    },

    /// A length, an inertia or the base mass is negative.
    #[error("{argument}: expected a value >= 0, found {found}")]
    Negative {
        /// e.g. `links[1].inertia`.
        argument: String,
        /// The value given.
        found: f64,
    },

    /// A body (link or base) is referred to by a name the chain does not have.
    #[error("{argument}: no body is named {name:?}; the bodies are {known:?}")]
    UnknownBody {
        /// e.g. `muscles[0].origin`.
        argument: String,
        /// The name given.
        name: String,
        /// The names the chain has, base first.
        known: Vec<String>,
    },

    /// A body is referred to by an index outside `0..=n` (0 is the base).
    #[error("{argument}: expected a body index in 0..={max} (0 is the base), found {found}")]
    BodyIndexOutOfRange {
        /// e.g. `contacts[1].link`.
        argument: String,
        /// The largest valid index, n.
        max: usize,
        /// The index given.
        found: usize,
    },

    /// A muscle has both attachments on the same body.
    #[error("muscles[{index}] ({muscle:?}): expected attachments on two different bodies, found both on {body:?}")]
    MuscleOnOneBody {
        /// Position of the muscle in the model.
        index: usize,
        /// Its name.
        muscle: String,
        /// The body both ends are on.
        body: String,
    },

    /// Two items of one kind share a name.
    #[error("{kind}: expected unique names, found {name:?} at positions {first} and {second}")]
    DuplicateName {
        /// `bodies`, `muscles`, `contacts`, `joints`, `joints and links` (a joint named as
        /// another link: that link's position, then the position of the joint's link) or
        /// `joints and bodies` (a joint named as the base: 0, then the joint's link's body).
        kind: &'static str,
        /// The repeated name.
        name: String,
        /// Position of its first use.
        first: usize,
        /// Position of its second use.
        second: usize,
    },

    /// An array has the wrong size or shape.
    #[error("{argument}: expected {expected}{}, found {found}", layout_suffix(layout))]
    Shape {
        /// The array, e.g. `theta_dot`.
        argument: String,
        /// What it should hold.
        expected: Extent,
        /// What it holds.
        found: Extent,
        /// How the expected values are laid out, e.g. `3 samples x 2 links` (may be empty).
        layout: String,
    },

    /// An input the algorithm needs was not given.
    #[error("{argument}: {algorithm} needs it, found none")]
    MissingInput {
        /// e.g. `theta_ddot`.
        argument: &'static str,
        /// e.g. `inverse dynamics`.
        algorithm: &'static str,
    },

    /// An input was given that the algorithm does not use (and would silently ignore).
    #[error("{argument}: expected none for {algorithm}, which does not use it, found {found}")]
    UnusedInput {
        /// e.g. `theta_ddot`.
        argument: &'static str,
        /// e.g. `forward dynamics`.
        algorithm: &'static str,
        /// What was given, e.g. `30 values`.
        found: String,
    },

    /// The mass matrix is singular: a link can turn without moving any mass (no rotational
    /// inertia about its joint), so no acceleration follows from the loads.
    #[error("links[{index}] ({link:?}): the mass matrix is singular{}: {reason}", at_sample(sample))]
    SingularMassMatrix {
        /// Position of the link in the model (link `index + 1`, joint `index + 1`).
        index: usize,
        /// Its name.
        link: String,
        /// The first sample in which it is singular, when it depends on the posture; `None`
        /// when the model is singular in every posture.
        sample: Option<usize>,
        /// Why.
        reason: String,
    },

    /// A muscle tension is negative.
    #[error("muscle_forces: expected tensions >= 0 N, found {found} at sample {sample}, muscle {muscle} ({name:?})")]
    NegativeTension {
        /// First offending sample (flattened batch index).
        sample: usize,
        /// Index of the muscle.
        muscle: usize,
        /// Its name.
        name: String,
        /// The value given.
        found: f64,
    },

    /// A muscle's two attachment points coincide in some sample: its line of action is
    /// undefined.
    #[error("theta: muscle {muscle} ({name:?}) has coincident attachment points at sample {sample} (distance {distance} m, expected > {tolerance} m)")]
    CoincidentAttachments {
        /// First offending sample (flattened batch index).
        sample: usize,
        /// Index of the muscle.
        muscle: usize,
        /// Its name.
        name: String,
        /// The distance between its attachment points in that sample.
        distance: f64,
        /// The smallest distance accepted.
        tolerance: f64,
    },

    /// The contacts held fixed in an induced analysis do not make a valid constraint set: they
    /// leave the chain no freedom, or some of them are redundant (in every posture, or in the
    /// posture of one sample).
    #[error("constraints: expected {expected}, found {found}{}", at_sample(sample))]
    InvalidConstraints {
        /// What a valid constraint set is.
        expected: String,
        /// What was given, naming the contacts.
        found: String,
        /// The first sample in which the set is redundant, when it depends on the posture.
        sample: Option<usize>,
    },

    /// A load was given for a contact that is held fixed (its force is solved for).
    #[error("{argument}: expected 0 for contact {contact} ({name:?}), which is constrained (its load is solved for), found {found} at sample {sample}")]
    ConstrainedContactLoad {
        /// `contact_forces` or `contact_moments`.
        argument: &'static str,
        /// Index of the contact.
        contact: usize,
        /// Its name.
        name: String,
        /// First offending sample (flattened batch index).
        sample: usize,
        /// The value given.
        found: f64,
    },

    /// The batch was stopped by the registered interrupt check (Ctrl-C in Python) before it
    /// finished: the samples before `completed` have been written, the others not.
    #[error("interrupted after {completed} samples")]
    Interrupted {
        /// How many samples (from the first) were written.
        completed: usize,
    },

    /// An option has a value outside its domain.
    #[error("{argument}: expected {expected}, found {found}")]
    InvalidOption {
        /// e.g. `threads`.
        argument: String,
        /// What is accepted.
        expected: String,
        /// What was given.
        found: String,
    },
}

/// How many values (or which shape) an array has or should have.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Extent {
    /// Exactly this many values.
    Values(usize),
    /// A whole multiple of this many values.
    MultipleOf(usize),
    /// This shape (an n-dimensional array).
    Shape(Vec<usize>),
    /// Any leading (batch) shape followed by this one.
    Trailing(Vec<usize>),
    /// A scalar, or this shape.
    ScalarOrShape(Vec<usize>),
    /// As many values as a result was computed with (an array changed since).
    AsComputed(usize),
}

impl fmt::Display for Extent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Extent::Values(k) => write!(f, "{k} values"),
            Extent::MultipleOf(k) => write!(f, "a multiple of {k} values"),
            Extent::Shape(s) => write!(f, "shape {}", fmt_shape(s)),
            Extent::Trailing(s) => {
                write!(f, "shape (...{})", s.iter().map(|x| format!(", {x}")).collect::<String>())
            }
            Extent::ScalarOrShape(s) => write!(f, "a scalar or shape {}", fmt_shape(s)),
            Extent::AsComputed(k) => write!(f, "the {k} contiguous values this result was computed with"),
        }
    }
}

/// A shape as Python writes it: `(3,)`, `(3, 2)`, `()`.
pub fn fmt_shape(s: &[usize]) -> String {
    match s {
        [x] => format!("({x},)"),
        _ => format!("({})", s.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

fn layout_suffix(layout: &str) -> String {
    if layout.is_empty() {
        String::new()
    } else {
        format!(" ({layout})")
    }
}

fn at_sample(sample: &Option<usize>) -> String {
    match sample {
        Some(s) => format!(" at sample {s}"),
        None => String::new(),
    }
}

impl Error {
    /// A shape error: `argument` should hold `expected` (laid out as `layout`), holds `found`.
    pub fn shape(argument: impl Into<String>, expected: Extent, found: Extent, layout: impl Into<String>) -> Error {
        Error::Shape { argument: argument.into(), expected, found, layout: layout.into() }
    }

    /// The first sample this error is about, for errors found while evaluating a batch.
    pub fn sample(&self) -> Option<usize> {
        match self {
            Error::NegativeTension { sample, .. }
            | Error::CoincidentAttachments { sample, .. }
            | Error::ConstrainedContactLoad { sample, .. } => Some(*sample),
            Error::SingularMassMatrix { sample, .. } | Error::InvalidConstraints { sample, .. } => *sample,
            _ => None,
        }
    }

    /// The family this error belongs to.
    pub fn kind(&self) -> ErrorKind {
        match self {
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
            | Error::InvalidConstraints { .. } => ErrorKind::Model,
            Error::Shape { .. } => ErrorKind::Shape,
            Error::NegativeTension { .. }
            | Error::CoincidentAttachments { .. }
            | Error::InvalidOption { .. }
            | Error::MissingInput { .. }
            | Error::UnusedInput { .. }
            | Error::ConstrainedContactLoad { .. } => ErrorKind::Input,
            Error::Interrupted { .. } => ErrorKind::Interrupted,
        }
    }
}

/// Of two results, the error of the earlier sample (errors without a sample come last; of
/// two about the same sample, the first). Batched algorithms report this one.
pub fn earliest(a: Result<()>, b: Result<()>) -> Result<()> {
    match (a, b) {
        (Ok(()), r) | (r, Ok(())) => r,
        (Err(x), Err(y)) => {
            let s = |e: &Error| e.sample().unwrap_or(usize::MAX);
            if s(&y) < s(&x) {
                Err(y)
            } else {
                Err(x)
            }
        }
    }
}

/// Result alias of the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
