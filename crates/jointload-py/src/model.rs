//! Bindings of [`jointload::model`]: `Link`, `Base`, `Muscle`, `Contact`, `polar` and the
//! immutable `Chain`.
//!
//! The part classes only check types; every value is validated once, by the core
//! [`jointload::Chain::new`], when the `Chain` is built, so that an error names the item by its
//! position in the chain (`links[2].mass`).

use std::collections::BTreeMap;
use std::sync::Arc;

use jointload::{Attachment, Base, BodyRef, Chain, ChainSpec, Contact, Link, Muscle};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple, PyType};

use crate::error::{invalid_option, or_replace, passes_through, to_py, InputError, ModelError};
use crate::options::{flag, number_option, text, text_option};

/// A point `(x, y)`: any iterable of exactly two real numbers.
fn extract_point(obj: &Bound<'_, PyAny>, argument: &str) -> PyResult<[f64; 2]> {
    let mut values = Vec::with_capacity(2);
    for item in obj.try_iter().map_err(|e| {
        or_replace(e, || {
            PyTypeError::new_err(format!(
                "{argument}: expected a point (x, y) of two numbers, found {}",
                type_name(obj)
            ))
        })
    })? {
        let item = item?;
        let v: f64 = item.extract().map_err(|e| {
            or_replace(e, || {
                PyTypeError::new_err(format!("{argument}: expected a real number, found {}", type_name(&item)))
            })
        })?;
        values.push(v);
        if values.len() > 2 {
            break;
        }
    }
    match values[..] {
        [x, y] => Ok([x, y]),
        _ => Err(ModelError::new_err(format!(
            "{argument}: expected a point (x, y) of 2 numbers, found {}{} values",
            if values.len() > 2 { "more than " } else { "" },
            values.len().min(2)
        ))),
    }
}

pub(crate) fn extract_number(obj: &Bound<'_, PyAny>, argument: &str) -> PyResult<f64> {
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyTypeError::new_err(format!("{argument}: expected a real number, found bool")));
    }
    obj.extract::<f64>().map_err(|e| {
        if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(obj.py()) {
            return InputError::new_err(format!(
                "{argument}: expected a real number, found an int too large for a float"
            ));
        }
        or_replace(e, || PyTypeError::new_err(format!("{argument}: expected a real number, found {}", type_name(obj))))
    })
}

pub(crate) fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "an object".to_owned())
}

/// A body reference as the user gave it: a name, or an index (0 the base, `i` link `i`).
#[derive(Debug, Clone, PartialEq)]
enum Body {
    Name(String),
    Index(i64),
}

impl Body {
    fn extract(obj: &Bound<'_, PyAny>, argument: &str) -> PyResult<Body> {
        if let Ok(s) = obj.cast::<PyString>() {
            return Ok(Body::Name(s.to_cow()?.into_owned()));
        }
        // True is an int to Python, but never a body.
        if obj.is_instance_of::<pyo3::types::PyBool>() {
            return Err(PyTypeError::new_err(format!(
                "{argument}: expected a body name (str) or index (int, 0 is the base), found bool"
            )));
        }
        match obj.extract::<i64>() {
            Ok(i) => Ok(Body::Index(i)),
            Err(e) => Err(or_replace(e, || {
                PyTypeError::new_err(format!(
                    "{argument}: expected a body name (str) or index (int, 0 is the base), found {}",
                    type_name(obj)
                ))
            })),
        }
    }

    /// The core reference; a negative index is a model error (the core only sees `usize`).
    fn to_core(&self, argument: &str, n_links: usize) -> PyResult<BodyRef> {
        match self {
            Body::Name(s) => Ok(BodyRef::Name(s.clone())),
            Body::Index(i) => match usize::try_from(*i) {
                Ok(i) => Ok(BodyRef::Index(i)),
                Err(_) => Err(ModelError::new_err(format!(
                    "{argument}: expected a body index in 0..={n_links} (0 is the base), found {i}"
                ))),
            },
        }
    }

    fn from_core(r: &BodyRef) -> Body {
        match r {
            BodyRef::Name(s) => Body::Name(s.clone()),
            // A validated chain only holds indices 0..=n, far below i64::MAX.
            BodyRef::Index(i) => Body::Index(i64::try_from(*i).unwrap_or(i64::MAX)),
        }
    }

    fn to_object<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(match self {
            Body::Name(s) => s.into_pyobject(py)?.into_any(),
            Body::Index(i) => i.into_pyobject(py)?.into_any(),
        })
    }

    fn repr(&self) -> String {
        match self {
            Body::Name(s) => format!("{s:?}"),
            Body::Index(i) => i.to_string(),
        }
    }
}

/// `(body, (x, y))`.
fn extract_attachment(obj: &Bound<'_, PyAny>, argument: &str) -> PyResult<(Body, [f64; 2])> {
    let items: Vec<Bound<'_, PyAny>> = match obj.try_iter() {
        Ok(it) => it.collect::<PyResult<_>>()?,
        Err(e) if passes_through(&e) => return Err(e),
        Err(_) => Vec::new(),
    };
    match &items[..] {
        [body, point] if !obj.is_instance_of::<PyString>() => {
            Ok((Body::extract(body, argument)?, extract_point(point, &format!("{argument} point"))?))
        }
        _ => Err(PyTypeError::new_err(format!(
            "{argument}: expected a pair (body, (x, y)) with the body a name or an index (0 is the base), found {}",
            type_name(obj)
        ))),
    }
}

fn fmt_point(p: [f64; 2]) -> String {
    format!("({:?}, {:?})", p[0], p[1])
}

/// A rigid link.
///
/// Link(name, length, mass, com, inertia, joint=None)
///
/// name: unique among the bodies. length: l_i = |J_i J_(i+1)| in m (>= 0; the last link's
/// length enters no output). mass: m_i in kg (> 0). com: centre of mass (x, y) in the link
/// frame, m (origin J_i, x axis toward J_(i+1); use `polar(r, angle)` for the paper's polar
/// form). inertia: moment of inertia about the centre of mass, kg m^2 (>= 0). joint: the name
/// of the link's proximal joint J_i ("knee" for the shank), accepted wherever a joint is
/// asked for; None: the link's name stands for it. Values are validated when the Chain is
/// built.
#[pyclass(frozen, eq, module = "jointload._jointload", name = "Link")]
#[derive(Debug, Clone, PartialEq)]
pub struct PyLink {
    /// Unique among the bodies.
    #[pyo3(get)]
    name: String,
    /// l_i, m.
    #[pyo3(get)]
    length: f64,
    /// m_i, kg.
    #[pyo3(get)]
    mass: f64,
    com: [f64; 2],
    /// Moment of inertia about the centre of mass, kg m^2.
    #[pyo3(get)]
    inertia: f64,
    /// The name of the proximal joint, or None (the link's name stands for it).
    #[pyo3(get)]
    joint: Option<String>,
}

#[pymethods]
impl PyLink {
    #[new]
    #[pyo3(signature = (name, length, mass, com, inertia, joint = None))]
    fn new(
        name: &Bound<'_, PyAny>,
        length: &Bound<'_, PyAny>,
        mass: &Bound<'_, PyAny>,
        com: &Bound<'_, PyAny>,
        inertia: &Bound<'_, PyAny>,
        joint: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let joint = joint.filter(|j| !j.is_none()).map(|j| text(j, "Link.joint", true)).transpose()?;
        Ok(PyLink {
            name: text(name, "Link.name", true)?,
            length: extract_number(length, "Link.length")?,
            mass: extract_number(mass, "Link.mass")?,
            com: extract_point(com, "Link.com")?,
            inertia: extract_number(inertia, "Link.inertia")?,
            joint,
        })
    }

    /// Centre of mass (x, y) in the link frame, m.
    #[getter]
    fn com(&self) -> (f64, f64) {
        (self.com[0], self.com[1])
    }

    fn __repr__(&self) -> String {
        let joint = self.joint.as_ref().map(|j| format!(", joint={j:?}")).unwrap_or_default();
        format!(
            "Link({:?}, length={:?}, mass={:?}, com={}, inertia={:?}{joint})",
            self.name,
            self.length,
            self.mass,
            fmt_point(self.com),
            self.inertia
        )
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyType>, Bound<'py, PyTuple>)> {
        let s = slf.get();
        let args = (s.name.clone(), s.length, s.mass, s.com(), s.inertia, s.joint.clone()).into_pyobject(slf.py())?;
        Ok((slf.get_type(), args))
    }
}

impl PyLink {
    fn to_core(&self) -> Link {
        Link {
            joint: self.joint.clone(),
            ..Link::new(self.name.clone(), self.length, self.mass, self.com, self.inertia)
        }
    }
    fn from_core(l: &Link) -> Self {
        PyLink {
            name: l.name.clone(),
            length: l.length,
            mass: l.mass,
            com: l.com,
            inertia: l.inertia,
            joint: l.joint.clone(),
        }
    }
}

/// The base ("link 0"): fixed, or translating with a given acceleration of joint 1.
///
/// Base(name, mass=0.0, com=(0.0, 0.0))
///
/// Its frame is the world frame (origin J_1); points on the base are world-frame points.
/// mass (kg, >= 0) enters only the proximal formulation; com (world frame, m) enters no output
/// and is kept so that a model file describes the body completely.
#[pyclass(frozen, eq, module = "jointload._jointload", name = "Base")]
#[derive(Debug, Clone, PartialEq)]
pub struct PyBase {
    /// Unique among the bodies.
    #[pyo3(get)]
    name: String,
    /// m_0, kg.
    #[pyo3(get)]
    mass: f64,
    com: [f64; 2],
}

#[pymethods]
impl PyBase {
    #[new]
    #[pyo3(signature = (name, mass = None, com = None), text_signature = "(name, mass=0.0, com=(0.0, 0.0))")]
    fn new(name: &Bound<'_, PyAny>, mass: Option<&Bound<'_, PyAny>>, com: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let name = text(name, "Base.name", true)?;
        let mass = number_option(mass, "Base.mass", 0.0)?;
        let com = match com {
            Some(c) => extract_point(c, "Base.com")?,
            None => [0.0, 0.0],
        };
        Ok(PyBase { name, mass, com })
    }

    /// Centre of mass (x, y) in the world frame, m.
    #[getter]
    fn com(&self) -> (f64, f64) {
        (self.com[0], self.com[1])
    }

    fn __repr__(&self) -> String {
        format!("Base({:?}, mass={:?}, com={})", self.name, self.mass, fmt_point(self.com))
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyType>, Bound<'py, PyTuple>)> {
        let s = slf.get();
        let args = (s.name.clone(), s.mass, s.com()).into_pyobject(slf.py())?;
        Ok((slf.get_type(), args))
    }
}

impl PyBase {
    fn to_core(&self) -> Base {
        Base::new(self.name.clone(), self.mass, self.com)
    }
    fn from_core(b: &Base) -> Self {
        PyBase { name: b.name.clone(), mass: b.mass, com: b.com }
    }
}

/// A muscle: a straight line of action between two attachments on different bodies.
///
/// Muscle(name, origin, insertion, max_force=None)
///
/// origin and insertion are pairs (body, (x, y)): the body by name, or by index with 0 the base
/// and i link i; the point in that body's frame (world frame for the base), m. The order of the
/// two ends does not matter. With tension T >= 0 the force on each attached body has magnitude
/// T and points toward the other attachment; the muscle spans every joint between its bodies.
/// max_force: the maximum isometric force F_max (N, > 0), the scale of the activation in
/// static_optimization; None when unknown.
#[pyclass(frozen, eq, module = "jointload._jointload", name = "Muscle")]
#[derive(Debug, Clone, PartialEq)]
pub struct PyMuscle {
    /// Unique among the muscles.
    #[pyo3(get)]
    name: String,
    origin: (Body, [f64; 2]),
    insertion: (Body, [f64; 2]),
    /// The maximum isometric force F_max, N, or None.
    #[pyo3(get)]
    max_force: Option<f64>,
}

#[pymethods]
impl PyMuscle {
    #[new]
    #[pyo3(signature = (name, origin, insertion, max_force = None))]
    fn new(
        name: &Bound<'_, PyAny>,
        origin: &Bound<'_, PyAny>,
        insertion: &Bound<'_, PyAny>,
        max_force: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let name = text(name, "Muscle.name", true)?;
        let max_force = match max_force.filter(|f| !f.is_none()) {
            None => None,
            Some(f) => {
                let x: f64 = f.extract().map_err(|e| {
                    crate::error::or_replace(e, || {
                        pyo3::exceptions::PyTypeError::new_err(format!(
                            "Muscle.max_force: expected None or a number (N), found {}",
                            type_name(f)
                        ))
                    })
                })?;
                if !(x.is_finite() && x > 0.0) {
                    return Err(crate::error::ModelError::new_err(format!(
                        "Muscle.max_force: expected a finite value > 0 N, found {x}"
                    )));
                }
                Some(x)
            }
        };
        Ok(PyMuscle {
            name,
            origin: extract_attachment(origin, "Muscle.origin")?,
            insertion: extract_attachment(insertion, "Muscle.insertion")?,
            max_force,
        })
    }

    /// (body, (x, y)) of one end.
    #[getter]
    fn origin<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        attachment_to_object(py, &self.origin)
    }

    /// (body, (x, y)) of the other end.
    #[getter]
    fn insertion<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        attachment_to_object(py, &self.insertion)
    }

    fn __repr__(&self) -> String {
        let max = self.max_force.map(|f| format!(", max_force={f:?}")).unwrap_or_default();
        format!(
            "Muscle({:?}, origin=({}, {}), insertion=({}, {}){max})",
            self.name,
            self.origin.0.repr(),
            fmt_point(self.origin.1),
            self.insertion.0.repr(),
            fmt_point(self.insertion.1)
        )
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyType>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let s = slf.get();
        let args = (s.name.clone(), s.origin(py)?, s.insertion(py)?, s.max_force).into_pyobject(py)?;
        Ok((slf.get_type(), args))
    }
}

fn attachment_to_object<'py>(py: Python<'py>, a: &(Body, [f64; 2])) -> PyResult<Bound<'py, PyTuple>> {
    (a.0.to_object(py)?, (a.1[0], a.1[1])).into_pyobject(py)
}

impl PyMuscle {
    fn to_core(&self, index: usize, n_links: usize) -> PyResult<Muscle> {
        let end = |(body, point): &(Body, [f64; 2]), which: &str| -> PyResult<Attachment> {
            Ok(Attachment { link: body.to_core(&format!("muscles[{index}].{which}"), n_links)?, point: *point })
        };
        Ok(Muscle {
            name: self.name.clone(),
            origin: end(&self.origin, "origin")?,
            insertion: end(&self.insertion, "insertion")?,
            max_force: self.max_force,
        })
    }
    fn from_core(m: &Muscle) -> Self {
        PyMuscle {
            name: m.name.clone(),
            origin: (Body::from_core(&m.origin.link), m.origin.point),
            insertion: (Body::from_core(&m.insertion.link), m.insertion.point),
            max_force: m.max_force,
        }
    }
}

/// A named contact on a body.
///
/// Contact(name, link, point=(0.0, 0.0))
///
/// link: the body by name, or by index with 0 the base and i link i. point: default
/// application point in that body's frame (world frame for the base), m. Per sample the
/// contact carries a world-frame force, optionally its own point and a free moment.
#[pyclass(frozen, eq, module = "jointload._jointload", name = "Contact")]
#[derive(Debug, Clone, PartialEq)]
pub struct PyContact {
    /// Unique among the contacts.
    #[pyo3(get)]
    name: String,
    link: Body,
    point: [f64; 2],
}

#[pymethods]
impl PyContact {
    #[new]
    #[pyo3(signature = (name, link, point = None), text_signature = "(name, link, point=(0.0, 0.0))")]
    fn new(name: &Bound<'_, PyAny>, link: &Bound<'_, PyAny>, point: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let name = text(name, "Contact.name", true)?;
        let point = match point {
            Some(p) => extract_point(p, "Contact.point")?,
            None => [0.0, 0.0],
        };
        Ok(PyContact { name, link: Body::extract(link, "Contact.link")?, point })
    }

    /// The body it acts on (name or index, as given).
    #[getter]
    fn link<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.link.to_object(py)
    }

    /// Default application point (x, y) in the body's frame, m.
    #[getter]
    fn point(&self) -> (f64, f64) {
        (self.point[0], self.point[1])
    }

    fn __repr__(&self) -> String {
        format!("Contact({:?}, link={}, point={})", self.name, self.link.repr(), fmt_point(self.point))
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyType>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let s = slf.get();
        let args = (s.name.clone(), s.link(py)?, s.point()).into_pyobject(py)?;
        Ok((slf.get_type(), args))
    }
}

impl PyContact {
    fn to_core(&self, index: usize, n_links: usize) -> PyResult<Contact> {
        Ok(Contact {
            name: self.name.clone(),
            link: self.link.to_core(&format!("contacts[{index}].link"), n_links)?,
            point: self.point,
        })
    }
    fn from_core(c: &Contact) -> Self {
        PyContact { name: c.name.clone(), link: Body::from_core(&c.link), point: c.point }
    }
}

/// A point given in polar form: (r cos(angle), r sin(angle)).
///
/// The paper's (l_Ci, eps_Ci) description of a centre of mass in a link frame: distance r (m)
/// from the frame origin, angle (rad) counter-clockwise from the frame's x axis.
#[pyfunction]
pub fn polar(r: f64, angle: f64) -> (f64, f64) {
    let p = jointload::polar(r, angle);
    (p[0], p[1])
}

fn items<'py, T: pyo3::PyClass>(
    obj: Option<&Bound<'py, PyAny>>,
    argument: &str,
    class: &str,
) -> PyResult<Vec<Bound<'py, T>>> {
    let Some(obj) = obj else { return Ok(Vec::new()) };
    let iter = obj.try_iter().map_err(|e| {
        or_replace(e, || {
            PyTypeError::new_err(format!("{argument}: expected an iterable of {class}, found {}", type_name(obj)))
        })
    })?;
    let mut out = Vec::new();
    for (i, item) in iter.enumerate() {
        let item = item?;
        let t = item.cast_into::<T>().map_err(|e| {
            PyTypeError::new_err(format!(
                "{argument}[{i}]: expected a jointload.{class}, found {}",
                type_name(e.into_inner().as_any())
            ))
        })?;
        out.push(t);
    }
    Ok(out)
}

/// A validated, immutable planar chain of n links on a base.
///
/// Chain(links, base=None, muscles=(), contacts=(), gravity=(0.0, -9.81))
///
/// Bodies are numbered as in Biscarini (2021): 0 is the base, 1..n the links from the base
/// outward; joint k joins body k-1 and link k at J_k, J_1 is the world origin, and joint k is
/// stored at index k-1 of every output. Angles are absolute (from the world X axis,
/// counter-clockwise positive); link i's frame has origin J_i and x axis toward J_(i+1).
/// base=None gives Base("base"). gravity is a world-frame vector, m/s^2.
///
/// Raises ModelError for non-finite numbers, link masses <= 0, negative lengths, inertias or
/// base mass, unknown body names or indices, a muscle with both ends on one body, and
/// duplicate names. The chain is picklable and round-trips through to_json()/from_json().
/// `metadata=`: None or a mapping of str to str.
fn extract_metadata(metadata: Option<&Bound<'_, PyAny>>) -> PyResult<BTreeMap<String, String>> {
    let mut out = BTreeMap::new();
    let Some(m) = metadata.filter(|m| !m.is_none()) else {
        return Ok(out);
    };
    let Ok(d) = m.cast::<PyDict>() else {
        return Err(PyTypeError::new_err(format!(
            "metadata: expected a dict of str to str or None, found {}",
            type_name(m)
        )));
    };
    for (k, v) in d.iter() {
        let (Ok(k), Ok(v)) = (k.extract::<String>(), v.extract::<String>()) else {
            return Err(PyTypeError::new_err(format!(
                "metadata: expected a dict of str to str, found the item {}: {}",
                k.repr().map(|r| r.to_string()).unwrap_or_else(|_| type_name(&k)),
                v.repr().map(|r| r.to_string()).unwrap_or_else(|_| type_name(&v)),
            )));
        };
        out.insert(k, v);
    }
    Ok(out)
}

#[pyclass(frozen, module = "jointload._jointload", name = "Chain")]
pub struct PyChain {
    pub(crate) inner: Arc<Chain>,
}

#[pymethods]
impl PyChain {
    #[new]
    #[pyo3(
        signature = (links, base = None, muscles = None, contacts = None, gravity = None, metadata = None),
        text_signature = "(links, base=None, muscles=(), contacts=(), gravity=(0.0, -9.81), metadata=None)"
    )]
    fn new(
        links: &Bound<'_, PyAny>,
        base: Option<&Bound<'_, PyAny>>,
        muscles: Option<&Bound<'_, PyAny>>,
        contacts: Option<&Bound<'_, PyAny>>,
        gravity: Option<&Bound<'_, PyAny>>,
        metadata: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let links = items::<PyLink>(Some(links), "links", "Link")?;
        let n = links.len();
        let base = match base {
            None => Base::default(),
            Some(b) => match b.cast::<PyBase>() {
                Ok(b) => b.get().to_core(),
                Err(_) => {
                    return Err(PyTypeError::new_err(format!(
                        "base: expected a jointload.Base or None, found {}",
                        type_name(b)
                    )))
                }
            },
        };
        let muscles = items::<PyMuscle>(muscles, "muscles", "Muscle")?
            .iter()
            .enumerate()
            .map(|(i, m)| m.get().to_core(i, n))
            .collect::<PyResult<Vec<_>>>()?;
        let contacts = items::<PyContact>(contacts, "contacts", "Contact")?
            .iter()
            .enumerate()
            .map(|(i, c)| c.get().to_core(i, n))
            .collect::<PyResult<Vec<_>>>()?;
        let gravity = match gravity {
            Some(g) => extract_point(g, "gravity")?,
            None => jointload::DEFAULT_GRAVITY,
        };
        let metadata = extract_metadata(metadata)?;
        let spec = ChainSpec {
            links: links.iter().map(|l| l.get().to_core()).collect(),
            base,
            muscles,
            contacts,
            gravity,
            metadata,
        };
        Ok(PyChain { inner: Arc::new(Chain::new(spec).map_err(to_py)?) })
    }

    /// Number of links n (the base not counted).
    #[getter]
    fn n_links(&self) -> usize {
        self.inner.n_links()
    }

    /// Number of muscles M.
    #[getter]
    fn n_muscles(&self) -> usize {
        self.inner.n_muscles()
    }

    /// Number of contacts C.
    #[getter]
    fn n_contacts(&self) -> usize {
        self.inner.n_contacts()
    }

    /// Link names, proximal to distal (the base excluded).
    #[getter]
    fn link_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, self.inner.link_names())
    }

    /// Joint names, proximal to distal (joint k at index k - 1): each link's `joint`, or its
    /// name when it has none.
    #[getter]
    fn joint_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, self.inner.joint_names())
    }

    /// The base's name.
    #[getter]
    fn base_name(&self) -> &str {
        self.inner.base_name()
    }

    /// Muscle names, in the order their tensions are given.
    #[getter]
    fn muscle_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, self.inner.muscle_names())
    }

    /// Contact names, in the order their loads are given.
    #[getter]
    fn contact_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, self.inner.contact_names())
    }

    /// World-frame gravity, m/s^2.
    #[getter]
    fn gravity(&self) -> (f64, f64) {
        let g = self.inner.gravity();
        (g[0], g[1])
    }

    /// The chain's labels (a dict of str to str; empty unless given): the presets of
    /// `jointload.models` record which preset and which side they are, which is how
    /// `jointload.analyze` knows the coordinate columns of a saved model.
    #[getter]
    fn metadata<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in &self.inner.spec().metadata {
            d.set_item(k, v)?;
        }
        Ok(d)
    }

    /// The links, as given.
    #[getter]
    fn links<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let v = self.inner.spec().links.iter().map(PyLink::from_core).collect::<Vec<_>>();
        PyTuple::new(py, v)
    }

    /// The base.
    #[getter]
    fn base(&self) -> PyBase {
        PyBase::from_core(&self.inner.spec().base)
    }

    /// The muscles, as given.
    #[getter]
    fn muscles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let v = self.inner.spec().muscles.iter().map(PyMuscle::from_core).collect::<Vec<_>>();
        PyTuple::new(py, v)
    }

    /// The contacts, as given.
    #[getter]
    fn contacts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let v = self.inner.spec().contacts.iter().map(PyContact::from_core).collect::<Vec<_>>();
        PyTuple::new(py, v)
    }

    /// The joints a muscle spans, as 1-based joint numbers (joint k joins body k-1 and link k
    /// and is stored at index k-1 of the outputs). The muscle is given by name or by its
    /// position in `muscles`.
    fn spanned_joints<'py>(&self, py: Python<'py>, muscle: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyTuple>> {
        let m = self.inner.n_muscles();
        let expected = format!(
            "a muscle name in {} or an index in 0..{m}",
            jointload::model::name_list(&self.inner.muscle_names())
        );
        let index = if let Ok(s) = muscle.cast::<PyString>() {
            let s = s.to_cow()?;
            let s: &str = &s;
            self.inner.muscle_index(s).ok_or_else(|| invalid_option("muscle", &expected, format!("{s:?}")))?
        } else if let Ok(i) = muscle.extract::<i64>() {
            usize::try_from(i).ok().filter(|&i| i < m).ok_or_else(|| invalid_option("muscle", &expected, i))?
        } else {
            return Err(PyTypeError::new_err(format!(
                "muscle: expected a muscle name (str) or index (int), found {}",
                type_name(muscle)
            )));
        };
        PyTuple::new(py, self.inner.spanned_joints(index).into_iter().flatten().collect::<Vec<usize>>())
    }

    /// The chain as JSON (its description, as written by users). indent=None gives one line.
    #[pyo3(signature = (indent = None))]
    fn to_json(&self, indent: Option<&Bound<'_, PyAny>>) -> PyResult<String> {
        let indent = match indent.filter(|i| !i.is_none()) {
            None => None,
            Some(i) if i.is_instance_of::<pyo3::types::PyBool>() => {
                return Err(PyTypeError::new_err("indent: expected None or a whole number >= 0, found bool"))
            }
            Some(i) => match i.extract::<i64>() {
                Ok(k) if k >= 0 => Some(k as usize),
                Ok(k) => return Err(invalid_option("indent", "None or a whole number >= 0", k)),
                Err(e) if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(i.py()) => {
                    return Err(invalid_option("indent", "None or a whole number >= 0 (at most 64 is used)", i.repr()?))
                }
                Err(e) => {
                    return Err(or_replace(e, || {
                        PyTypeError::new_err(format!(
                            "indent: expected None or a whole number >= 0, found {}",
                            type_name(i)
                        ))
                    }))
                }
            },
        };
        let bytes = match indent {
            None => serde_json::to_vec(&*self.inner),
            Some(k) => {
                let pad = vec![b' '; k.min(64)];
                let mut buf = Vec::new();
                let fmt = serde_json::ser::PrettyFormatter::with_indent(&pad);
                let mut ser = serde_json::Serializer::with_formatter(&mut buf, fmt);
                serde::Serialize::serialize(&*self.inner, &mut ser).map(|()| buf)
            }
        }
        .map_err(|e| InputError::new_err(format!("to_json: {e}")))?;
        String::from_utf8(bytes).map_err(|e| InputError::new_err(format!("to_json: {e}")))
    }

    /// A chain from the JSON of `to_json()`; validated like the constructor (ModelError).
    #[classmethod]
    fn from_json(_cls: &Bound<'_, PyType>, s: &Bound<'_, PyAny>) -> PyResult<Self> {
        let s = text(s, "json", true)?;
        let spec: ChainSpec = serde_json::from_str(&s).map_err(|e| match e.classify() {
            // Valid JSON that is not a model: serde's message says what was expected and found.
            serde_json::error::Category::Data => ModelError::new_err(format!("json: {e}")),
            _ => ModelError::new_err(format!("json: expected a chain description, {e}")),
        })?;
        Ok(PyChain { inner: Arc::new(Chain::new(spec).map_err(to_py)?) })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let from_json = slf.get_type().getattr("from_json")?;
        Ok((from_json, (slf.get().to_json(None)?,)))
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        match other.cast::<PyChain>() {
            Ok(o) => self.inner.spec() == o.get().inner.spec(),
            Err(_) => false,
        }
    }

    fn __repr__(&self) -> String {
        let spec = self.inner.spec();
        let mut s = String::from("Chain(\n    links=[\n");
        for l in &spec.links {
            s += &format!("        {},\n", PyLink::from_core(l).__repr__());
        }
        s += "    ],\n";
        s += &format!("    base={},\n", PyBase::from_core(&spec.base).__repr__());
        s += "    muscles=[";
        if !spec.muscles.is_empty() {
            s += "\n";
            for (i, m) in spec.muscles.iter().enumerate() {
                // i < n_muscles: the spec's muscles are the chain's, in order.
                let spans: Vec<usize> = self.inner.spanned_joints(i).into_iter().flatten().collect();
                s += &format!("        {},  # spans joints {spans:?}\n", PyMuscle::from_core(m).__repr__());
            }
            s += "    ";
        }
        s += "],\n    contacts=[";
        if !spec.contacts.is_empty() {
            s += "\n";
            for c in &spec.contacts {
                s += &format!("        {},\n", PyContact::from_core(c).__repr__());
            }
            s += "    ";
        }
        s += &format!("],\n    gravity={},\n", fmt_point(spec.gravity));
        if !spec.metadata.is_empty() {
            let items: Vec<String> = spec.metadata.iter().map(|(k, v)| format!("{k:?}: {v:?}")).collect();
            s += &format!("    metadata={{{}}},\n", items.join(", "));
        }
        s += ")";
        s
    }

    /// Joint torques and joint reaction forces of a batch of samples.
    ///
    /// theta, theta_dot, theta_ddot: (..., n) absolute link angles (rad) and their first and
    /// second time derivatives; any leading batch shape, returned unchanged (an empty batch
    /// works). Optional inputs default to zero and must share theta's batch shape:
    /// muscle_forces (..., M) tensions >= 0 in N; contact_forces (..., C, 2) world-frame
    /// forces in N; contact_points (..., C, 2) application points in m, in each contact's body
    /// frame (contact_point_frame="link") or the world frame ("world"), defaulting to the
    /// model's points; contact_moments (..., C) free moments in N m, counter-clockwise
    /// positive; base_acceleration (..., 2) world-frame acceleration of J_1 in m/s^2 (the base
    /// translates without rotating; same as gravity - base_acceleration everywhere).
    ///
    /// formulation: "distal" (Eqs. 9 and 23: loads on the links distal to each joint; the base
    /// load is never used) or "proximal" (Eqs. 10 and 24: the base load and the links
    /// proximal to the joint for the joint force).
    ///
    /// contributions: True also splits joint_torque, joint_force and muscle_torque into the
    /// exact part of each source (result.sources, in this order: gravity of the base and
    /// of each link, each contact, each muscle, each link's angular acceleration, each link's
    /// angular velocity, the base acceleration), in the same call and formulation:
    /// joint_torque_contributions (..., J, S), joint_force_contributions (..., J, S, 2),
    /// muscle_torque_contributions (..., J, M). joints: which joints get contribution rows, as
    /// a sequence of 1-based joint numbers (or link names: link k means joint k, at its
    /// proximal end), in the order given; None (default) is every joint 1..n. Selecting joints
    /// saves memory on long chains: the contributions take N x J x (3 S + M) values. Only
    /// with contributions=True.
    ///
    /// outputs: None (default) computes all 8 outputs; a sequence of output names (e.g.
    /// ("joint_torque", "joint_force")) computes and allocates only those, the others are None
    /// on the result. For large batches the evaluation is bound by memory traffic, so writing
    /// 3 values per link and sample instead of 11 is correspondingly faster.
    ///
    /// out: None (default), or a dict from output names to numpy arrays the outputs are written
    /// into instead of new arrays: float64 in native byte order, C-contiguous, aligned,
    /// writeable, of the output's exact shape (e.g. (N, n) for joint_torque, (N, n, 2) for
    /// joint_force), sharing no memory with the inputs or each other; each name must be among
    /// the outputs computed. The result's attribute is then that same array (left writeable):
    /// the result is a view of it, and its methods (joint_force_in_link_frame(),
    /// contributions_table()'s totals) read it when called. When joint_force is one of them
    /// and contributions=False, the result also refers to the theta the call read instead of
    /// copying it (the caller's array itself when it was float64 and C-contiguous, else the
    /// converted copy): joint_force_in_link_frame() reads it when called, so change these
    /// arrays in place only once done with the result. Reusing buffers across calls saves the
    /// allocation and first touch of fresh memory, which for large batches is a good part of a
    /// call's time. If the call raises for coincident muscle attachments, the arrays have
    /// been written for the whole batch (that muscle adding nothing where it has no line of
    /// action). Raises TypeError (not a dict, a key not a str, a value not an array),
    /// InputError (another dtype or layout, read-only, shared memory, an unknown or uncomputed
    /// name) or ShapeError (wrong shape).
    ///
    /// threads: None uses one thread per logical CPU the process may use, 1 the calling thread
    /// only, k > 1 that many threads but at most one per logical CPU (a larger k, up to
    /// MAX_THREADS, runs on as many threads as there are CPUs: more would only compete for
    /// them). Only the pool of the default size is kept between calls, and a child process
    /// made by fork starts its own. Batches of up to a few hundred samples always run on the
    /// calling thread.
    /// The GIL is released during the computation.
    ///
    /// Inputs may be any array-like convertible to float64 (lists, float32, C or Fortran order,
    /// strided views). A NaN or infinity in one sample makes only that sample's outputs NaN.
    /// Raises ShapeError for a wrong shape, InputError for a negative tension, coincident
    /// muscle attachments in a sample or a bad option (formulation, contact_point_frame,
    /// joints, outputs, out, threads).
    #[pyo3(
        signature = (
            theta, theta_dot, theta_ddot, *, muscle_forces = None, contact_forces = None, contact_points = None,
            contact_point_frame = None, contact_moments = None, base_acceleration = None, formulation = None,
            contributions = None, joints = None, outputs = None, out = None, threads = None
        ),
        text_signature = "($self, theta, theta_dot, theta_ddot, *, muscle_forces=None, contact_forces=None, \
            contact_points=None, contact_point_frame='link', contact_moments=None, base_acceleration=None, \
            formulation='distal', contributions=False, joints=None, outputs=None, out=None, threads=None)"
    )]
    #[allow(clippy::too_many_arguments)] // The keyword arguments of inverse dynamics, one Rust argument each.
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        theta: &Bound<'py, PyAny>,
        theta_dot: &Bound<'py, PyAny>,
        theta_ddot: &Bound<'py, PyAny>,
        muscle_forces: Option<&Bound<'py, PyAny>>,
        contact_forces: Option<&Bound<'py, PyAny>>,
        contact_points: Option<&Bound<'py, PyAny>>,
        contact_point_frame: Option<&Bound<'py, PyAny>>,
        contact_moments: Option<&Bound<'py, PyAny>>,
        base_acceleration: Option<&Bound<'py, PyAny>>,
        formulation: Option<&Bound<'py, PyAny>>,
        contributions: Option<&Bound<'py, PyAny>>,
        joints: Option<&Bound<'py, PyAny>>,
        outputs: Option<&Bound<'py, PyAny>>,
        out: Option<&Bound<'py, PyAny>>,
        threads: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<crate::inverse_dynamics::PyInverseDynamics> {
        let contact_point_frame = &text_option(contact_point_frame, "contact_point_frame", "link")?;
        let formulation = &text_option(formulation, "formulation", "distal")?;
        let contributions = flag(contributions, "contributions", false)?;
        let args = crate::inverse_dynamics::Arguments {
            theta,
            theta_dot,
            theta_ddot,
            muscle_forces,
            contact_forces,
            contact_points,
            contact_point_frame,
            contact_moments,
            base_acceleration,
            formulation,
            contributions,
            joints,
            outputs,
            out,
            threads,
        };
        crate::inverse_dynamics::inverse_dynamics(py, &self.inner, &args)
    }

    /// The mass matrix of every sample: (..., n, n), symmetric positive semi-definite (definite
    /// except in the singular postures described below).
    ///
    /// theta: (..., n) absolute link angles (rad), any batch shape. coordinates="absolute"
    /// (default): the matrix M of the kinetic energy T = 1/2 theta_dot^T M theta_dot in the
    /// absolute angles; its entries are the theta_ddot coefficients of the generalised forces
    /// Q_k = tau_k - tau_(k+1) of the joint torques (the paper's Eqs. 17-21), so that the
    /// equations of motion read M theta_ddot + h = Q. "relative": the same energy in the
    /// relative joint angles q_k = theta_k - theta_(k-1) (q_1 = theta_1), M_q = T^T M T with
    /// theta = T q: what Pinocchio's crba returns for the chain of revolute joints. kg m^2.
    ///
    /// Raises ModelError when some link has no rotational inertia about its joint (inertia
    /// 0, centre of mass on the joint and nothing distal, or length 0 with links beyond):
    /// its mass matrix is singular in every posture. A sample with a NaN or infinite angle
    /// is NaN. threads as in inverse_dynamics.
    #[pyo3(
        signature = (theta, coordinates = None, *, threads = None),
        text_signature = "($self, theta, coordinates='absolute', *, threads=None)"
    )]
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        theta: &Bound<'py, PyAny>,
        coordinates: Option<&Bound<'py, PyAny>>,
        threads: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Py<numpy::PyArrayDyn<f64>>> {
        let coordinates = text_option(coordinates, "coordinates", "absolute")?;
        crate::dynamics::mass_matrix(py, &self.inner, theta, &coordinates, threads)
    }

    /// The moment arms of every muscle about every joint: (..., n, M), in m.
    ///
    /// R[..., k-1, m] is the counter-clockwise moment about J_k of a unit tension of muscle m
    /// on the links distal to joint k (the paper's Eq. 22 per unit tension): the muscle torque
    /// of inverse dynamics is R @ tensions. It equals the virtual-work moment arm -dL_m/da_k
    /// (L_m the muscle's length, a_k the relative angle of joint k), and is exactly 0.0 where
    /// m does not span k. theta: (..., n) absolute link angles. Raises InputError when a
    /// muscle's attachment points coincide in a sample (no line of action). A sample with a
    /// NaN or infinite angle is NaN.
    #[pyo3(signature = (theta, *, threads = None))]
    fn moment_arms<'py>(
        &self,
        py: Python<'py>,
        theta: &Bound<'py, PyAny>,
        threads: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Py<numpy::PyArrayDyn<f64>>> {
        crate::dynamics::moment_arms(py, &self.inner, theta, threads)
    }

    /// The angular accelerations that the loads, muscle tensions and applied joint torques
    /// produce: a ForwardDynamics result with theta_ddot (..., n), rad/s^2.
    ///
    /// theta, theta_dot: (..., n) absolute link angles and angular velocities. joint_torque:
    /// (..., n) torques of ideal actuators at the joints (tau_k, the counter-clockwise moment
    /// about J_k on links k..n, as inverse_dynamics' joint_torque), default 0. The muscles act
    /// through their tensions (muscle_forces); contacts, free moments and the base
    /// acceleration as in inverse_dynamics. The accelerations returned are those for which
    /// inverse_dynamics(theta, theta_dot, theta_ddot, same loads).residual_torque equals
    /// joint_torque; in particular, without muscle forces,
    /// forward_dynamics(theta, theta_dot, inverse_dynamics(theta, theta_dot, a).joint_torque)
    /// gives back a. Computed as M theta_ddot = Q - h with the mass matrix M and the
    /// inverse dynamics at theta_ddot = 0 (distal form) and, per sample, an O(n) Cholesky
    /// solve of the chain's mass matrix, whose structure lets it be factored without being
    /// formed.
    ///
    /// Raises ModelError for a chain whose mass matrix is singular (see mass_matrix), or for
    /// the first sample in a posture where it is; ShapeError and InputError as
    /// inverse_dynamics. A sample with a NaN or infinite input is NaN.
    #[pyo3(
        signature = (
            theta, theta_dot, joint_torque = None, *, muscle_forces = None, contact_forces = None,
            contact_points = None, contact_point_frame = None, contact_moments = None, base_acceleration = None,
            threads = None
        ),
        text_signature = "($self, theta, theta_dot, joint_torque=None, *, muscle_forces=None, contact_forces=None, \
            contact_points=None, contact_point_frame='link', contact_moments=None, base_acceleration=None, \
            threads=None)"
    )]
    #[allow(clippy::too_many_arguments)] // The keyword arguments of forward dynamics, one Rust argument each.
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        theta: &Bound<'py, PyAny>,
        theta_dot: &Bound<'py, PyAny>,
        joint_torque: Option<&Bound<'py, PyAny>>,
        muscle_forces: Option<&Bound<'py, PyAny>>,
        contact_forces: Option<&Bound<'py, PyAny>>,
        contact_points: Option<&Bound<'py, PyAny>>,
        contact_point_frame: Option<&Bound<'py, PyAny>>,
        contact_moments: Option<&Bound<'py, PyAny>>,
        base_acceleration: Option<&Bound<'py, PyAny>>,
        threads: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<crate::dynamics::PyForwardDynamics> {
        let contact_point_frame = &text_option(contact_point_frame, "contact_point_frame", "link")?;
        let args = crate::dynamics::Arguments {
            theta,
            theta_dot,
            joint_torque,
            muscle_forces,
            contact_forces,
            contact_points,
            contact_point_frame,
            contact_moments,
            base_acceleration,
            threads,
        };
        crate::dynamics::forward_dynamics(py, &self.inner, &args)
    }

    /// Induced accelerations and induced joint loads: how each source loads each joint through
    /// the accelerations it produces, spanning the joint or not. Returns an Induced result.
    ///
    /// Each source alone (sources: each link's weight "gravity:<link>", each contact with a
    /// prescribed load "contact:<contact>", each muscle "muscle:<muscle>", each applied joint
    /// torque "torque:<link>" (the joint proximal to that link), each link's angular velocity
    /// "angular_velocity:<link>" (its theta_dot_i^2 terms), "base_acceleration") produces the
    /// accelerations M^-1 Q_s through the mass matrix, and so a joint force: its own direct
    /// term plus the inertial forces of those accelerations. A muscle therefore loads the
    /// joints it does not span whenever it accelerates the links, which the
    /// inverse-dynamics contributions (exactly 0 there) cannot show.
    ///
    /// theta, theta_dot, joint_torque and the loads as in forward_dynamics. constraints: None
    /// or contact names whose points are held fixed in the inertial frame during these samples
    /// (a foot flat on the floor, a hand on a handle; with a base acceleration the point moves
    /// with minus it relative to J_1). Their forces are unknown and solved with the
    /// accelerations (constraint_force), and each is split among the sources
    /// (constraint_force_contributions). A constraint assumes the point does not move at all —
    /// no slip, no lift-off, any force transmitted (no friction cone, no unilateral check) —
    /// and cannot represent a foot rolling or a centre of pressure travelling within a sample;
    /// a point given per sample (contact_points) is held where it is in that sample. Give no
    /// load for a constrained contact (its contact_forces and contact_moments entries must be
    /// 0: InputError otherwise). joints: the joints whose forces are computed (numbers or link
    /// names; all by default). threads as in inverse_dynamics.
    ///
    /// Raises ModelError for a singular mass matrix (see mass_matrix) and for a constraint set
    /// that leaves the chain no freedom (each point fixes two coordinates: at most (n - 1) / 2
    /// constraints) or is redundant (a contact on the base or on link 1, two on one body, the
    /// j-th constrained body from the base proximal to link 2j, or a sample whose posture
    /// aligns the joints and a point); InputError for an unknown contact name. A sample with a
    /// NaN or infinite input is NaN.
    #[pyo3(
        signature = (
            theta, theta_dot, joint_torque = None, *, muscle_forces = None, contact_forces = None,
            contact_points = None, contact_point_frame = None, contact_moments = None, base_acceleration = None,
            constraints = None, joints = None, threads = None
        ),
        text_signature = "($self, theta, theta_dot, joint_torque=None, *, muscle_forces=None, contact_forces=None, \
            contact_points=None, contact_point_frame='link', contact_moments=None, base_acceleration=None, \
            constraints=None, joints=None, threads=None)"
    )]
    #[allow(clippy::too_many_arguments)] // The keyword arguments of the analysis, one Rust argument each.
    fn induced<'py>(
        &self,
        py: Python<'py>,
        theta: &Bound<'py, PyAny>,
        theta_dot: &Bound<'py, PyAny>,
        joint_torque: Option<&Bound<'py, PyAny>>,
        muscle_forces: Option<&Bound<'py, PyAny>>,
        contact_forces: Option<&Bound<'py, PyAny>>,
        contact_points: Option<&Bound<'py, PyAny>>,
        contact_point_frame: Option<&Bound<'py, PyAny>>,
        contact_moments: Option<&Bound<'py, PyAny>>,
        base_acceleration: Option<&Bound<'py, PyAny>>,
        constraints: Option<&Bound<'py, PyAny>>,
        joints: Option<&Bound<'py, PyAny>>,
        threads: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<crate::induced::PyInduced> {
        let contact_point_frame = &text_option(contact_point_frame, "contact_point_frame", "link")?;
        let args = crate::induced::Arguments {
            theta,
            theta_dot,
            joint_torque,
            muscle_forces,
            contact_forces,
            contact_points,
            contact_point_frame,
            contact_moments,
            base_acceleration,
            constraints,
            joints,
            threads,
        };
        crate::induced::induced(py, &self.inner, &args)
    }

    /// Muscle forces by static optimisation: per sample, the tensions that meet the joint
    /// torques of the motion at the least activation cost. Returns a StaticOptimization result.
    ///
    /// minimise sum_m w_m (F_m / F_max,m)^p + sum_k (r_k / rho_k)^2 subject to
    /// sum_m R_km F_m + r_k = tau_k at each joint k of `joints` (default: all) and
    /// 0 <= F_m <= F_max,m. tau: the joint torques of inverse_dynamics (distal form) for
    /// theta, theta_dot, theta_ddot and the external loads (contacts, free moments, base
    /// acceleration, as in inverse_dynamics; no muscle forces: they are estimated). R: the
    /// chain's moment arms (moment_arms), or moment_arms= (..., n, M) given (e.g. exported from
    /// OpenSim for muscles with via points and wrapping). max_forces: None (every muscle's
    /// max_force), (M,) or (..., M) per sample (force-length-velocity scaling is the caller's).
    /// exponent: p >= 1 (2: a strictly convex QP, solved exactly; 1: a linear cost, solved by
    /// proximal steps and then exactly on the active set they reach; when several force sets
    /// cost the same, one of them: on one joint whose muscles all cost the same per unit of
    /// torque, the p = 2 optimum). weights: None or (M,) > 0.
    /// reserves: None (no reserve actuators), a scalar or (n,) optimal torques rho_k > 0, N m.
    ///
    /// The solver works on the dual (one multiplier per joint): Newton's method with a line
    /// search, which for p = 2 is an active-set method that ends at the exact optimum; samples
    /// of a trajectory start from the previous sample's multipliers. A sample whose torques
    /// the bounded muscles cannot produce (no reserves) is "infeasible" (proved by a
    /// certificate whose margin exceeds 1e-9 of the terms it compares), one that does not
    /// converge, is infeasible by less than that, or asks exactly the most its muscles can
    /// give, is "max_iterations"; both have NaN
    /// forces, and the batch goes on. Raises
    /// ModelError when a chosen joint is spanned by no muscle and there are no reserves.
    /// Joint loads from the estimates: inverse_dynamics(..., muscle_forces=so.muscle_forces).
    ///
    /// out: None, or a dict from "muscle_forces", "activation", "reserve_torque",
    /// "joint_torque" or "objective" to writeable, C-contiguous float64 arrays of the result's
    /// shapes, which the call writes instead of new ones (to reuse memory over many trials);
    /// the result holds those arrays. An interrupted call (KeyboardInterrupt) has written the
    /// samples before the point it stopped at and left the rest as they were.
    #[pyo3(
        signature = (
            theta, theta_dot, theta_ddot, *, contact_forces = None, contact_points = None,
            contact_point_frame = None, contact_moments = None, base_acceleration = None, max_forces = None,
            exponent = None, weights = None, reserves = None, moment_arms = None, joints = None, threads = None,
            out = None
        ),
        text_signature = "($self, theta, theta_dot, theta_ddot, *, contact_forces=None, contact_points=None, \
            contact_point_frame='link', contact_moments=None, base_acceleration=None, max_forces=None, \
            exponent=2.0, weights=None, reserves=None, moment_arms=None, joints=None, threads=None, out=None)"
    )]
    #[allow(clippy::too_many_arguments)] // The keyword arguments of the analysis, one Rust argument each.
    fn static_optimization<'py>(
        &self,
        py: Python<'py>,
        theta: &Bound<'py, PyAny>,
        theta_dot: &Bound<'py, PyAny>,
        theta_ddot: &Bound<'py, PyAny>,
        contact_forces: Option<&Bound<'py, PyAny>>,
        contact_points: Option<&Bound<'py, PyAny>>,
        contact_point_frame: Option<&Bound<'py, PyAny>>,
        contact_moments: Option<&Bound<'py, PyAny>>,
        base_acceleration: Option<&Bound<'py, PyAny>>,
        max_forces: Option<&Bound<'py, PyAny>>,
        exponent: Option<&Bound<'py, PyAny>>,
        weights: Option<&Bound<'py, PyAny>>,
        reserves: Option<&Bound<'py, PyAny>>,
        moment_arms: Option<&Bound<'py, PyAny>>,
        joints: Option<&Bound<'py, PyAny>>,
        threads: Option<&Bound<'py, PyAny>>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<crate::optimisation::PyStaticOptimization> {
        let contact_point_frame = &text_option(contact_point_frame, "contact_point_frame", "link")?;
        let exponent = number_option(exponent, "exponent", 2.0)?;
        let args = crate::optimisation::Arguments {
            theta,
            theta_dot,
            theta_ddot,
            contact_forces,
            contact_points,
            contact_point_frame,
            contact_moments,
            base_acceleration,
            max_forces,
            exponent,
            weights,
            reserves,
            moment_arms,
            joints,
            threads,
            out,
        };
        crate::optimisation::static_optimization(py, &self.inner, &args)
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyLink>()?;
    m.add_class::<PyBase>()?;
    m.add_class::<PyMuscle>()?;
    m.add_class::<PyContact>()?;
    m.add_class::<PyChain>()?;
    m.add_function(wrap_pyfunction!(polar, m)?)?;
    Ok(())
}
