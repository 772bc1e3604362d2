//! Bindings of [`jointload::batch`], [`jointload::contributions`] and [`jointload::frames`]:
//! `Chain.inverse_dynamics` and its result.
//!
//! While attached to the interpreter: every argument is converted to a C-contiguous, aligned
//! float64 array (without a copy when it already is one), its shape is checked against
//! theta's batch shape, the options are parsed, and the outputs asked for are created as
//! zeroed numpy arrays of their final shape (`calloc`: large ones are not written twice), or
//! taken from the caller's `out=` arrays (checked and borrowed for writing). Then the
//! interpreter is released (`Python::detach`) for the whole batch: the core writes the totals
//! ([`jointload::inverse_dynamics_into`]) and, when asked, the per-source contributions
//! ([`jointload::contributions_into`]) straight into those arrays, reading zero-copy views of
//! the inputs. The arrays made by the call are then made read-only and returned: no copy of
//! any output.
//!
//! The fixed cost of a call is kept to a few microseconds: arrays that are already C-ordered,
//! aligned, native float64 are used as they are (no `numpy.asarray` call), error messages are
//! only formatted on error, each output is one numpy object (no Rust buffer wrapped in a
//! second one), and small batches never touch a thread pool (the core runs batches of up to
//! one chunk on the calling thread).

use std::sync::Arc;

use jointload::frames::{resolve_joint_forces, Side};
use jointload::{
    contributions_into, inverse_dynamics_into, source_labels, sources, Chain, ContributionsMut, Formulation, Inputs,
    Options, OutputsMut, Parallelism, PointFrame, Source,
};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::prelude::*;
use numpy::{PyArrayDyn, PyReadonlyArrayDyn, PyReadwriteArrayDyn};
use pyo3::exceptions::{PyMemoryError, PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyModule, PyString, PyTuple};

use crate::error::{invalid_option, shape, to_py, InputError};
use crate::model::type_name;

/// Largest thread count accepted by `threads` (each count has its own pool of that size).
pub const MAX_THREADS: usize = 1024;

/// The outputs of SPEC §3, in the order of [`OutputsMut`]'s fields.
pub const OUTPUT_NAMES: [&str; 8] = [
    "joint_torque",
    "joint_force",
    "spanning_muscle_force",
    "intersegmental_force",
    "muscle_torque",
    "residual_torque",
    "force_residual",
    "com_acceleration",
];

/// `out[name]` for each of [`OUTPUT_NAMES`]: the argument named in errors about out= arrays.
const OUT_ARGUMENTS: [&str; 8] = [
    "out[\"joint_torque\"]",
    "out[\"joint_force\"]",
    "out[\"spanning_muscle_force\"]",
    "out[\"intersegmental_force\"]",
    "out[\"muscle_torque\"]",
    "out[\"residual_torque\"]",
    "out[\"force_residual\"]",
    "out[\"com_acceleration\"]",
];

/// Per-sample trailing shape of output `i` of [`OUTPUT_NAMES`] for an `n`-link chain.
fn output_tail(i: usize, n: usize) -> Vec<usize> {
    match i {
        0 | 4 | 5 => vec![n],
        6 => vec![2],
        _ => vec![n, 2],
    }
}

/// The Python arguments of `Chain.inverse_dynamics`, as received.
pub struct Arguments<'a, 'py> {
    pub theta: &'a Bound<'py, PyAny>,
    pub theta_dot: &'a Bound<'py, PyAny>,
    pub theta_ddot: &'a Bound<'py, PyAny>,
    pub muscle_forces: Option<&'a Bound<'py, PyAny>>,
    pub contact_forces: Option<&'a Bound<'py, PyAny>>,
    pub contact_points: Option<&'a Bound<'py, PyAny>>,
    pub contact_point_frame: &'a str,
    pub contact_moments: Option<&'a Bound<'py, PyAny>>,
    pub base_acceleration: Option<&'a Bound<'py, PyAny>>,
    pub formulation: &'a str,
    pub contributions: bool,
    pub joints: Option<&'a Bound<'py, PyAny>>,
    pub outputs: Option<&'a Bound<'py, PyAny>>,
    pub out: Option<&'a Bound<'py, PyAny>>,
    pub threads: Option<&'a Bound<'py, PyAny>>,
}

fn numpy(py: Python<'_>) -> PyResult<&Bound<'_, PyModule>> {
    static NUMPY: PyOnceLock<Py<PyModule>> = PyOnceLock::new();
    NUMPY.get_or_try_init(py, || Ok::<_, PyErr>(py.import("numpy")?.unbind())).map(|m| m.bind(py))
}

/// `obj` as a C-contiguous, aligned float64 array: `obj` itself when it already is one (native
/// byte order), else `numpy.asarray(obj, dtype=float64, order="C")`, plus a copy for the rare
/// contiguous but misaligned buffer.
pub(crate) fn as_f64_array<'py>(
    py: Python<'py>,
    obj: &Bound<'py, PyAny>,
    argument: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    // The fast path: no Python-level call. The cast only accepts the native float64 dtype.
    if let Ok(array) = obj.cast::<PyArrayDyn<f64>>() {
        if usable(array) {
            return Ok(array.clone());
        }
    }
    let np = numpy(py)?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", numpy::dtype::<f64>(py))?;
    kwargs.set_item("order", "C")?;
    let converted = np.call_method("asarray", (obj,), Some(&kwargs)).map_err(|e| {
        // Running out of memory is not bad input: let it through as it is.
        if e.is_instance_of::<pyo3::exceptions::PyMemoryError>(py) {
            return e;
        }
        let err = InputError::new_err(format!(
            "{argument}: expected an array-like of real numbers, found {} ({})",
            type_name(obj),
            e.value(py)
        ));
        err.set_cause(py, Some(e));
        err
    })?;
    let mut array = converted
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|e| PyTypeError::new_err(format!("{argument}: numpy.asarray did not give a float64 array ({e})")))?;
    if !usable(&array) {
        array = array.call_method1("copy", ("C",))?.cast_into::<PyArrayDyn<f64>>().map_err(PyErr::from)?;
    }
    if !usable(&array) {
        return Err(PyRuntimeError::new_err(format!("{argument}: could not make a contiguous float64 copy")));
    }
    Ok(array)
}

/// C-contiguous and aligned: viewable as a slice.
fn usable(a: &Bound<'_, PyArrayDyn<f64>>) -> bool {
    a.is_c_contiguous() && a.is_aligned()
}

pub(crate) fn fmt_shape(s: &[usize]) -> String {
    match s {
        [x] => format!("({x},)"),
        _ => format!("({})", s.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

fn parse_threads(threads: Option<&Bound<'_, PyAny>>) -> PyResult<Parallelism> {
    let Some(t) = threads else { return Ok(Parallelism::AllCores) };
    if t.is_none() {
        return Ok(Parallelism::AllCores);
    }
    let expected = || format!("None or an integer in 1..={MAX_THREADS}");
    // bool is an int subclass in Python; threads=True is almost surely a mistake.
    if t.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyTypeError::new_err(format!("threads: expected None or an int, found {}", type_name(t))));
    }
    let k = match t.extract::<i64>() {
        Ok(k) => k,
        Err(_) => match t.extract::<f64>() {
            // An integer too large for i64, or not an integer at all.
            Ok(_) if t.is_instance_of::<pyo3::types::PyInt>() => return Err(invalid_option("threads", &expected(), t)),
            _ => return Err(PyTypeError::new_err(format!("threads: expected None or an int, found {}", type_name(t)))),
        },
    };
    match usize::try_from(k) {
        Ok(1) => Ok(Parallelism::Sequential),
        Ok(k) if (2..=MAX_THREADS).contains(&k) => Ok(Parallelism::Threads(k)),
        _ => Err(invalid_option("threads", &expected(), k)),
    }
}

/// `outputs=`: None (all of them), one name, or an iterable of names of [`OUTPUT_NAMES`].
fn parse_outputs(outputs: Option<&Bound<'_, PyAny>>) -> PyResult<[bool; 8]> {
    let Some(obj) = outputs.filter(|o| !o.is_none()) else { return Ok([true; 8]) };
    let mut selected = [false; 8];
    let mut add = |item: &Bound<'_, PyAny>| -> PyResult<()> {
        let name = item.cast::<PyString>().map_err(|_| {
            PyTypeError::new_err(format!("outputs: expected output names (str), found {}", type_name(item)))
        })?;
        let name = name.to_cow()?;
        match OUTPUT_NAMES.iter().position(|&o| o == name) {
            Some(i) => selected[i] = true,
            None => {
                let known = OUTPUT_NAMES.map(|o| format!("{o:?}")).join(", ");
                return Err(invalid_option(
                    "outputs",
                    &format!("None or output names among {known}"),
                    format!("{name:?}"),
                ));
            }
        }
        Ok(())
    };
    if obj.is_instance_of::<PyString>() {
        add(obj)?;
    } else {
        let items = obj.try_iter().map_err(|_| {
            PyTypeError::new_err(format!(
                "outputs: expected None or a sequence of output names, found {}",
                type_name(obj)
            ))
        })?;
        for item in items {
            add(&item?)?;
        }
    }
    Ok(selected)
}

/// `out=`: None, or a mapping from names of [`OUTPUT_NAMES`] (each among the outputs computed)
/// to the caller's arrays to write them into. Only the names and the arrays' kind are checked
/// here; their shapes are checked against the batch by the caller.
fn parse_out<'py>(
    out: Option<&Bound<'py, PyAny>>,
    selected: &[bool; 8],
) -> PyResult<[Option<Bound<'py, PyArrayDyn<f64>>>; 8]> {
    let mut arrays: [Option<Bound<'py, PyArrayDyn<f64>>>; 8] = Default::default();
    let Some(obj) = out.filter(|o| !o.is_none()) else { return Ok(arrays) };
    let map = obj.cast::<pyo3::types::PyMapping>().map_err(|_| {
        PyTypeError::new_err(format!(
            "out: expected None or a dict of output names to numpy arrays, found {}",
            type_name(obj)
        ))
    })?;
    for item in map.items()?.iter() {
        let (key, value): (Bound<'py, PyAny>, Bound<'py, PyAny>) = item.extract()?;
        let name = key.cast::<PyString>().map_err(|_| {
            PyTypeError::new_err(format!("out: expected output names (str) as keys, found {}", type_name(&key)))
        })?;
        let name = name.to_cow()?;
        let Some(i) = OUTPUT_NAMES.iter().position(|&o| o == name) else {
            let known = OUTPUT_NAMES.map(|o| format!("{o:?}")).join(", ");
            return Err(invalid_option("out", &format!("keys among {known}"), format!("{name:?}")));
        };
        if !selected[i] {
            return Err(invalid_option(
                "out",
                "keys among the outputs computed (outputs=)",
                format!("{name:?}, which outputs= leaves out"),
            ));
        }
        let argument = OUT_ARGUMENTS[i];
        // No conversion: results written into a converted copy would be lost.
        let array = value.cast::<PyArrayDyn<f64>>().map_err(|_| match value.getattr("dtype") {
            // An array of another dtype: a value outside the domain; anything else: a wrong type.
            Ok(d) => InputError::new_err(format!(
                "{argument}: expected a numpy.ndarray of dtype float64 (native byte order), found {} of dtype {d}",
                type_name(&value)
            )),
            Err(_) => PyTypeError::new_err(format!(
                "{argument}: expected a numpy.ndarray of dtype float64, found {}",
                type_name(&value)
            )),
        })?;
        if !usable(array) || !writeable(array) {
            return Err(InputError::new_err(format!(
                "{argument}: expected a writeable, C-contiguous, aligned array, found one that is {}",
                [
                    (!writeable(array)).then_some("read-only"),
                    (!array.is_c_contiguous()).then_some("not C-contiguous"),
                    (!array.is_aligned()).then_some("not aligned"),
                ]
                .into_iter()
                .flatten()
                .collect::<Vec<_>>()
                .join(" and ")
            )));
        }
        arrays[i] = Some(array.clone());
    }
    Ok(arrays)
}

/// The byte range of a slice's data.
fn span(s: &[f64]) -> std::ops::Range<usize> {
    let start = s.as_ptr() as usize;
    start..start + std::mem::size_of_val(s)
}

/// A joint given as its 1-based number, or as a link's name (link k: joint k, the joint at the
/// link's proximal end).
pub(crate) fn joint_number(chain: &Chain, obj: &Bound<'_, PyAny>, argument: &str) -> PyResult<usize> {
    let n = chain.n_links();
    let expected = || format!("a joint number in 1..={n} or a link name in {:?} (link k: joint k)", chain.link_names());
    if let Ok(s) = obj.cast::<PyString>() {
        let s = s.to_cow()?;
        return match chain.body_index(&s) {
            Some(k) if k >= 1 => Ok(k),
            Some(_) => {
                Err(invalid_option(argument, &expected(), format!("{s:?} (the base: no joint is proximal to it)")))
            }
            None => Err(invalid_option(argument, &expected(), format!("{s:?}"))),
        };
    }
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "{argument}: expected a joint number (int) or a link name (str), found {}",
            type_name(obj)
        )));
    }
    match obj.extract::<i64>() {
        Ok(k) => usize::try_from(k)
            .ok()
            .filter(|k| (1..=n).contains(k))
            .ok_or_else(|| invalid_option(argument, &expected(), k)),
        Err(_) => Err(PyTypeError::new_err(format!(
            "{argument}: expected a joint number (int) or a link name (str), found {}",
            type_name(obj)
        ))),
    }
}

/// `joints=`: which joints the contribution rows are computed for (Some iff contributions).
fn parse_joints(chain: &Chain, joints: Option<&Bound<'_, PyAny>>, contributions: bool) -> PyResult<Option<Vec<usize>>> {
    let given = joints.filter(|j| !j.is_none());
    if !contributions {
        return match given {
            None => Ok(None),
            Some(j) => Err(invalid_option(
                "joints",
                "None unless contributions=True (joints selects the rows of the contribution arrays)",
                j.repr().map(|r| r.to_string()).unwrap_or_else(|_| type_name(j)),
            )),
        };
    }
    let Some(obj) = given else { return Ok(Some((1..=chain.n_links()).collect())) };
    if obj.is_instance_of::<PyString>() || obj.try_iter().is_err() {
        return Ok(Some(vec![joint_number(chain, obj, "joints")?]));
    }
    let mut out = Vec::new();
    for item in obj.try_iter()? {
        out.push(joint_number(chain, &item?, "joints")?);
    }
    Ok(Some(out))
}

/// Read-only guard of an input, so that its slice can cross `detach`.
fn guard<'py>(a: &Bound<'py, PyArrayDyn<f64>>) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    a.try_readonly().map_err(PyErr::from)
}

fn slice<'a>(g: &'a PyReadonlyArrayDyn<'_, f64>) -> PyResult<&'a [f64]> {
    g.as_slice().map_err(PyErr::from)
}

/// A zeroed, C-ordered float64 numpy array of this shape (`numpy.zeros`), for the core to
/// write an output into. A request too large for memory (e.g. the contributions of 10^6
/// samples of a long chain) raises MemoryError, with a hint.
fn zeros<'py>(
    py: Python<'py>,
    shape: &[usize],
    what: &str,
    hint: &dyn Fn() -> String,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let mut dims = shape.iter().map(|&d| numpy::npyffi::npy_intp::try_from(d).unwrap_or(-1)).collect::<Vec<_>>();
    // SAFETY: PyArray_Zeros takes the dimensions and steals the dtype reference, as in the numpy
    // crate's own `PyArray::zeros`; a null result carries a Python error (too large, no memory).
    let array = unsafe {
        let ptr = numpy::PY_ARRAY_API.PyArray_Zeros(
            py,
            dims.len() as std::os::raw::c_int,
            dims.as_mut_ptr(),
            numpy::dtype::<f64>(py).into_dtype_ptr(),
            0,
        );
        Bound::from_owned_ptr_or_err(py, ptr)
    };
    array
        .map_err(|e| {
            let n: f64 = shape.iter().map(|&d| d as f64).product();
            let err = PyMemoryError::new_err(format!(
                "{what}: could not allocate {} float64 values ({:.1} GiB, shape {}){}",
                n,
                n * 8.0 / 1073741824.0,
                fmt_shape(shape),
                hint()
            ));
            err.set_cause(py, Some(e));
            err
        })
        // SAFETY: PyArray_Zeros with the float64 dtype returns a float64 ndarray.
        .map(|a| unsafe { a.cast_into_unchecked::<PyArrayDyn<f64>>() })
}

/// The contribution arrays: joint torque (..., J, S), joint force (..., J, S, 2), muscle torque
/// (..., J, M).
type ContributionArrays<'py> = [Bound<'py, PyArrayDyn<f64>>; 3];

/// An output array's data, to be written by the core while detached.
struct Raw {
    ptr: *mut f64,
    len: usize,
}

// SAFETY: a `Raw` is either the only handle on the data of an array created by `zeros` and not
// yet shown to Python, or the data of a caller's `out=` array borrowed exclusively for writing
// (its numpy-crate guard is held until the core is done, and it was checked to share no memory
// with the inputs or the other outputs);
// it is written on one thread at a time (inside `detach`, through the slice of `Raw::slice`),
// and the array outlives that (it is held by the caller). As for the inputs, Python code on
// another thread that writes the same arrays during the call races with the core, as it would
// with a numpy ufunc's `out=`.
unsafe impl Send for Raw {}

impl Raw {
    fn of(a: &Bound<'_, PyArrayDyn<f64>>) -> Raw {
        Raw { ptr: a.data(), len: a.len() }
    }

    /// SAFETY: the array must be alive, C-contiguous, and not read or written elsewhere while
    /// the slice lives.
    unsafe fn slice<'a>(&mut self) -> &'a mut [f64] {
        if self.len == 0 {
            return &mut [];
        }
        // SAFETY: by the caller's contract; numpy's data pointer is aligned for f64.
        unsafe { std::slice::from_raw_parts_mut(self.ptr, self.len) }
    }
}

/// numpy's PyArray_ISWRITEABLE.
fn writeable(a: &Bound<'_, PyArrayDyn<f64>>) -> bool {
    // SAFETY: reads the flags of a live array object.
    unsafe {
        (*numpy::npyffi::objects::_PyArray_GET_ITEM_DATA(a.as_array_ptr())).flags & numpy::npyffi::NPY_ARRAY_WRITEABLE
            != 0
    }
}

/// Make an array read-only (numpy's PyArray_CLEARFLAGS(a, NPY_ARRAY_WRITEABLE)).
fn freeze(a: Bound<'_, PyArrayDyn<f64>>) -> Py<PyArrayDyn<f64>> {
    // SAFETY: the array was created here and has not been handed out: no borrow of it exists.
    // (The numpy crate's safe route, `readwrite().make_nonwriteable()`, costs a round trip
    // through its borrow table per array.)
    unsafe {
        (*numpy::npyffi::objects::_PyArray_GET_ITEM_DATA(a.as_array_ptr())).flags &=
            !numpy::npyffi::NPY_ARRAY_WRITEABLE;
    }
    a.unbind()
}

/// Evaluate a batch: validate while attached, compute detached, wrap the outputs.
pub fn inverse_dynamics<'py>(
    py: Python<'py>,
    chain: &Arc<Chain>,
    a: &Arguments<'_, 'py>,
) -> PyResult<PyInverseDynamics> {
    let formulation = match a.formulation {
        "distal" => Formulation::Distal,
        "proximal" => Formulation::Proximal,
        other => return Err(invalid_option("formulation", "\"distal\" or \"proximal\"", format!("{other:?}"))),
    };
    let frame = match a.contact_point_frame {
        "link" => PointFrame::Link,
        "world" => PointFrame::World,
        other => return Err(invalid_option("contact_point_frame", "\"link\" or \"world\"", format!("{other:?}"))),
    };
    let joints = parse_joints(chain, a.joints, a.contributions)?;
    let selected = parse_outputs(a.outputs)?;
    let given = parse_out(a.out, &selected)?;
    let parallelism = parse_threads(a.threads)?;

    let n = chain.n_links();
    let m = chain.n_muscles();
    let c = chain.n_contacts();

    let theta = as_f64_array(py, a.theta, "theta")?;
    let batch: Vec<usize> = match theta.shape().split_last() {
        Some((&last, lead)) if last == n => lead.to_vec(),
        _ => {
            return Err(shape(
                "theta",
                format!("shape (..., {n}) (any batch shape, then {n} links)"),
                format!("shape {}", fmt_shape(theta.shape())),
            ))
        }
    };
    // `what` is only formatted for the error message.
    let check = |argument: &str, arr: &Bound<'py, PyArrayDyn<f64>>, tail: &[usize], what: &dyn Fn() -> String| {
        let got = arr.shape();
        if got.len() == batch.len() + tail.len() && got[..batch.len()] == batch[..] && got[batch.len()..] == *tail {
            Ok(())
        } else {
            let want: Vec<usize> = batch.iter().chain(tail).copied().collect();
            Err(shape(
                argument,
                format!("shape {} (theta's batch shape {}, then {})", fmt_shape(&want), fmt_shape(&batch), what()),
                format!("shape {}", fmt_shape(got)),
            ))
        }
    };
    let links = || format!("{n} links");
    let theta_dot = as_f64_array(py, a.theta_dot, "theta_dot")?;
    check("theta_dot", &theta_dot, &[n], &links)?;
    let theta_ddot = as_f64_array(py, a.theta_ddot, "theta_ddot")?;
    check("theta_ddot", &theta_ddot, &[n], &links)?;
    let optional = |argument: &str, obj: Option<&Bound<'py, PyAny>>, tail: &[usize], what: &dyn Fn() -> String| {
        obj.filter(|o| !o.is_none())
            .map(|o| {
                let arr = as_f64_array(py, o, argument)?;
                check(argument, &arr, tail, what)?;
                Ok::<_, PyErr>(arr)
            })
            .transpose()
    };
    let contacts2 = || format!("{c} contacts x 2");
    let contacts1 = || format!("{c} contacts");
    let muscle_forces = optional("muscle_forces", a.muscle_forces, &[m], &|| format!("{m} muscles"))?;
    let contact_forces = optional("contact_forces", a.contact_forces, &[c, 2], &contacts2)?;
    let contact_points = optional("contact_points", a.contact_points, &[c, 2], &contacts2)?;
    let contact_moments = optional("contact_moments", a.contact_moments, &[c], &contacts1)?;
    let base_acceleration = optional("base_acceleration", a.base_acceleration, &[2], &|| "2 components".to_owned())?;

    let g_theta = guard(&theta)?;
    let g_theta_dot = guard(&theta_dot)?;
    let g_theta_ddot = guard(&theta_ddot)?;
    let g_muscle = muscle_forces.as_ref().map(guard).transpose()?;
    let g_forces = contact_forces.as_ref().map(guard).transpose()?;
    let g_points = contact_points.as_ref().map(guard).transpose()?;
    let g_moments = contact_moments.as_ref().map(guard).transpose()?;
    let g_base = base_acceleration.as_ref().map(guard).transpose()?;
    let inputs = Inputs {
        theta: slice(&g_theta)?,
        theta_dot: slice(&g_theta_dot)?,
        theta_ddot: slice(&g_theta_ddot)?,
        muscle_forces: g_muscle.as_ref().map(slice).transpose()?,
        contact_forces: g_forces.as_ref().map(slice).transpose()?,
        contact_points: g_points.as_ref().map(slice).transpose()?,
        contact_point_frame: frame,
        contact_moments: g_moments.as_ref().map(slice).transpose()?,
        base_acceleration: g_base.as_ref().map(slice).transpose()?,
    };
    let options = Options { formulation, parallelism };
    let n_sources = if joints.is_some() { sources(chain).len() } else { 0 };

    // The outputs asked for, as zeroed numpy arrays the core writes into (no copy afterwards).
    let with = |tail: &[usize]| batch.iter().chain(tail).copied().collect::<Vec<usize>>();
    let no_hint = || "; compute fewer outputs (outputs=) or split the batch".to_owned();
    let mut totals: [Option<Bound<'py, PyArrayDyn<f64>>>; 8] = Default::default();
    // The caller's out= arrays, borrowed for writing until the core is done with them.
    let mut written: Vec<PyReadwriteArrayDyn<'py, f64>> = Vec::new();
    let input_spans: Vec<(&str, std::ops::Range<usize>)> = [
        ("theta", Some(inputs.theta)),
        ("theta_dot", Some(inputs.theta_dot)),
        ("theta_ddot", Some(inputs.theta_ddot)),
        ("muscle_forces", inputs.muscle_forces),
        ("contact_forces", inputs.contact_forces),
        ("contact_points", inputs.contact_points),
        ("contact_moments", inputs.contact_moments),
        ("base_acceleration", inputs.base_acceleration),
    ]
    .into_iter()
    .filter_map(|(name, s)| s.map(|s| (name, span(s))))
    .collect();
    let mut out_spans: Vec<(&str, std::ops::Range<usize>)> = Vec::new();
    for (i, slot) in totals.iter_mut().enumerate() {
        if !selected[i] {
            continue;
        }
        let tail = output_tail(i, n);
        let Some(array) = given[i].clone() else {
            *slot = Some(zeros(py, &with(&tail), OUTPUT_NAMES[i], &no_hint)?);
            continue;
        };
        let argument = OUT_ARGUMENTS[i];
        let what = || format!("{} for {}", fmt_shape(&tail), OUTPUT_NAMES[i]);
        check(argument, &array, &tail, &what)?;
        // The core reads the inputs while it writes the outputs: no two may share memory.
        let start = array.data() as usize;
        let here = start..start + array.len() * std::mem::size_of::<f64>();
        if !here.is_empty() {
            let clash = input_spans
                .iter()
                .chain(&out_spans)
                .find(|(_, r)| !r.is_empty() && r.start < here.end && here.start < r.end);
            if let Some((other, _)) = clash {
                return Err(InputError::new_err(format!(
                    "{argument}: expected an array that shares no memory with the inputs or the other outputs, found one that overlaps {other}"
                )));
            }
        }
        // Converting the inputs may have run Python code (`__array__`): check the kind again.
        if !usable(&array) || !writeable(&array) {
            return Err(InputError::new_err(format!(
                "{argument}: expected a writeable, C-contiguous, aligned array, found one that changed during the call"
            )));
        }
        // Also registers the write with the numpy crate's borrow tracking (other extensions).
        let guard = array.try_readwrite().map_err(|e| {
            InputError::new_err(format!(
                "{argument}: expected an array nothing else is reading or writing (no input or other out= array \
                 shares its memory), found it borrowed ({e})"
            ))
        })?;
        out_spans.push((argument, here));
        written.push(guard);
        *slot = Some(array);
    }
    let owned: [bool; 8] = std::array::from_fn(|i| given[i].is_none());
    let contributions = match &joints {
        None => None,
        Some(js) => {
            let nj = js.len();
            let hint = || {
                format!(
                    "; contributions take samples x joints x sources values: select fewer joints (joints=, now {nj}) or split the batch"
                )
            };
            Some([
                zeros(py, &with(&[nj, n_sources]), "joint_torque_contributions", &hint)?,
                zeros(py, &with(&[nj, n_sources, 2]), "joint_force_contributions", &hint)?,
                zeros(py, &with(&[nj, m]), "muscle_torque_contributions", &hint)?,
            ])
        }
    };
    let mut raw_totals: [Option<Raw>; 8] = Default::default();
    for (r, a) in raw_totals.iter_mut().zip(&totals) {
        *r = a.as_ref().map(Raw::of);
    }
    let mut raw_contributions = contributions.as_ref().map(|c| [Raw::of(&c[0]), Raw::of(&c[1]), Raw::of(&c[2])]);

    // The link frames of joint_force_in_link_frame and of the contributions; neither can be
    // asked for without joint_force or the contributions, so theta is not kept then. When the
    // only link-frame data is the caller's own out= joint_force, the result refers to the
    // theta the call read, as it refers to that array; otherwise it keeps a copy. The copy is
    // a numpy array like the outputs (large ones get huge pages: fewer page faults than a Vec).
    let needs_theta = selected[1] || joints.is_some();
    let by_reference = needs_theta && given[1].is_some() && joints.is_none();
    let snapshot = if needs_theta && !by_reference {
        Some(zeros(py, theta.shape(), "theta (the result's copy)", &no_hint)?)
    } else {
        None
    };
    let mut raw_snapshot = snapshot.as_ref().map(Raw::of);
    let result = py.detach(|| {
        let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            // SAFETY: each Raw is the data of a distinct array, created above or the caller's
            // out= array borrowed for writing (see `Raw`), held alive by `totals` /
            // `contributions`, and sharing no memory with the inputs.
            let [t0, t1, t2, t3, t4, t5, t6, t7] =
                raw_totals.each_mut().map(|r| r.as_mut().map(|r| unsafe { r.slice() }));
            let out = OutputsMut {
                joint_torque: t0,
                joint_force: t1,
                spanning_muscle_force: t2,
                intersegmental_force: t3,
                muscle_torque: t4,
                residual_torque: t5,
                force_residual: t6,
                com_acceleration: t7,
            };
            inverse_dynamics_into(chain, &inputs, &options, out)?;
            if let (Some(js), Some(c)) = (&joints, raw_contributions.as_mut()) {
                // SAFETY: as above.
                let [tq, fc, mt] = c.each_mut().map(|r| unsafe { r.slice() });
                let out = ContributionsMut { joint_torque: Some(tq), joint_force: Some(fc), muscle_torque: Some(mt) };
                contributions_into(chain, &inputs, &options, Some(js), out)?;
            }
            Ok::<_, jointload::Error>(())
        }));
        if let Some(r) = raw_snapshot.as_mut() {
            // SAFETY: as above (created above, of theta's size).
            unsafe { r.slice() }.copy_from_slice(inputs.theta);
        }
        run
    });
    match result {
        Ok(Ok(())) => {}
        Ok(Err(e)) => return Err(to_py(e)),
        Err(_) => return Err(internal_error()),
    }
    drop(written);
    // The arrays made here become read-only; the caller's out= arrays stay as they were.
    let totals = std::array::from_fn(|i| totals[i].clone().map(|a| if owned[i] { freeze(a) } else { a.unbind() }));
    let angles = if by_reference { Some(theta.unbind()) } else { snapshot.map(freeze) };
    PyInverseDynamics::new(py, totals, contributions.zip(joints), batch, angles, Arc::clone(chain), formulation)
}

pub(crate) fn internal_error() -> PyErr {
    PyRuntimeError::new_err("jointload: internal error (the core panicked); please report this with the inputs")
}

/// A core buffer as a numpy array of the given shape, without a copy.
fn to_array<'py>(py: Python<'py>, data: Vec<f64>, shape: &[usize]) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let array = ArrayD::from_shape_vec(IxDyn(shape), data).map_err(|_| internal_error())?;
    Ok(PyArrayDyn::from_owned_array(py, array))
}

/// `on=`: the body the joint force is resolved on.
fn parse_side(on: &str) -> PyResult<Side> {
    match on {
        "distal" => Ok(Side::Distal),
        "proximal" => Ok(Side::Proximal),
        other => Err(invalid_option("on", "\"distal\" or \"proximal\"", format!("{other:?}"))),
    }
}

/// `frame_angle=`: None, a scalar (every joint) or one angle per joint of `joints`.
fn parse_frame_angle(
    py: Python<'_>,
    frame_angle: Option<&Bound<'_, PyAny>>,
    nj: usize,
    per: &str,
) -> PyResult<Option<Vec<f64>>> {
    let Some(f) = frame_angle.filter(|f| !f.is_none()) else { return Ok(None) };
    let arr = as_f64_array(py, f, "frame_angle")?;
    let g = guard(&arr)?;
    let values = slice(&g)?;
    match arr.shape() {
        [] => Ok(Some(vec![values[0]; nj])),
        [k] if *k == nj => Ok(Some(values.to_vec())),
        sh => {
            Err(shape("frame_angle", format!("a scalar or shape ({nj},) ({per})"), format!("shape {}", fmt_shape(sh))))
        }
    }
}

/// The per-sample parts of one output that the table and the plot show.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Component {
    Torque,
    ForceX,
    ForceY,
    Compression,
    Shear,
    MuscleTorque,
}

const COMPONENTS: &str = "\"torque\", \"force_x\", \"force_y\", \"compression\", \"shear\" or \"muscle_torque\"";

impl Component {
    fn parse(s: &str) -> PyResult<Component> {
        Ok(match s {
            "torque" => Component::Torque,
            "force_x" => Component::ForceX,
            "force_y" => Component::ForceY,
            "compression" => Component::Compression,
            "shear" => Component::Shear,
            "muscle_torque" => Component::MuscleTorque,
            other => return Err(invalid_option("component", COMPONENTS, format!("{other:?}"))),
        })
    }
    fn in_link_frame(self) -> bool {
        matches!(self, Component::Compression | Component::Shear)
    }
}

/// The outputs of `Chain.inverse_dynamics` for a batch (SPEC §3), as float64 arrays with
/// theta's batch shape `...` in front: read-only, except those the caller gave with out=,
/// which are the caller's own arrays. Joint k is stored at index k-1.
///
/// joint_torque (..., n): tau_k required by the dynamics, the counter-clockwise moment about
/// J_k that the actuators spanning joint k exert on links k..n (Eq. 23 distal / 24 proximal).
/// joint_force (..., n, 2): Phi_(k-1,k), the force on body k-1 exerted by link k at J_k,
/// world frame, including the spanning muscles' share (bone-on-bone plus capsule/ligament
/// force; Eqs. 9/10); the force on link k is its negative. spanning_muscle_force (..., n, 2):
/// F^M_(k-1,k), Eq. 12. intersegmental_force (..., n, 2): joint_force - spanning_muscle_force.
/// muscle_torque (..., n): tau_k produced by the given tensions, Eq. 22. residual_torque
/// (..., n): joint_torque - muscle_torque. force_residual (..., 2): E, the residual of the
/// whole-system force balance (Eq. 4). com_acceleration (..., n, 2): a_Ci relative to the
/// (possibly translating) base frame, Eq. 5. An output left out by `outputs=` is None.
///
/// With contributions=True, the exact part of each source in the loads of the joints `joints`
/// (J of them, all n by default; row j is joint joints[j]), sources in the order of `sources`
/// (S = 3n + C + M + 2 of them): joint_torque_contributions (..., J, S),
/// joint_force_contributions (..., J, S, 2) (world frame, as joint_force) and
/// muscle_torque_contributions (..., J, M). They sum over the last source axis to the totals.
/// Without contributions=True these, `sources` and `joints` are None.
#[pyclass(frozen, module = "jointload._jointload", name = "InverseDynamics")]
pub struct PyInverseDynamics {
    #[pyo3(get)]
    joint_torque: Option<Py<PyArrayDyn<f64>>>,
    #[pyo3(get)]
    joint_force: Option<Py<PyArrayDyn<f64>>>,
    #[pyo3(get)]
    spanning_muscle_force: Option<Py<PyArrayDyn<f64>>>,
    #[pyo3(get)]
    intersegmental_force: Option<Py<PyArrayDyn<f64>>>,
    #[pyo3(get)]
    muscle_torque: Option<Py<PyArrayDyn<f64>>>,
    #[pyo3(get)]
    residual_torque: Option<Py<PyArrayDyn<f64>>>,
    #[pyo3(get)]
    force_residual: Option<Py<PyArrayDyn<f64>>>,
    #[pyo3(get)]
    com_acceleration: Option<Py<PyArrayDyn<f64>>>,
    /// (..., J, S): each source's part of joint_torque at the joints of `joints`.
    #[pyo3(get)]
    joint_torque_contributions: Option<Py<PyArrayDyn<f64>>>,
    /// (..., J, S, 2): each source's part of joint_force (world frame).
    #[pyo3(get)]
    joint_force_contributions: Option<Py<PyArrayDyn<f64>>>,
    /// (..., J, M): each muscle's part of muscle_torque.
    #[pyo3(get)]
    muscle_torque_contributions: Option<Py<PyArrayDyn<f64>>>,
    /// The source labels, in the order of the contributions' source axis.
    #[pyo3(get)]
    sources: Option<Py<PyTuple>>,
    /// The 1-based joint numbers of the contribution rows.
    #[pyo3(get)]
    joints: Option<Py<PyTuple>>,
    batch: Vec<usize>,
    n_links: usize,
    /// theta: the link frames of the joint forces. A read-only copy made by the call, or, when
    /// joint_force was the caller's out= array (and no contributions were computed), the theta
    /// the call read (the caller's array, or the float64 copy made of it); None when no
    /// link-frame method can be called.
    theta: Option<Py<PyArrayDyn<f64>>>,
    /// The chain the batch ran on (its link count, names; shared, not copied).
    chain: Arc<Chain>,
    formulation: Formulation,
    /// The joints of the contribution rows and the number of sources, when computed.
    rows: Option<(Vec<usize>, usize)>,
}

impl PyInverseDynamics {
    fn new(
        py: Python<'_>,
        totals: [Option<Py<PyArrayDyn<f64>>>; 8],
        contributions: Option<(ContributionArrays<'_>, Vec<usize>)>,
        batch: Vec<usize>,
        theta: Option<Py<PyArrayDyn<f64>>>,
        chain: Arc<Chain>,
        formulation: Formulation,
    ) -> PyResult<Self> {
        let n = chain.n_links();
        let [joint_torque, joint_force, spanning_muscle_force, intersegmental_force, muscle_torque, residual_torque, force_residual, com_acceleration] =
            totals;
        let (mut tq, mut fc, mut mt, mut labels, mut joint_tuple, mut rows) = (None, None, None, None, None, None);
        if let Some(([t, f, mtq], js)) = contributions {
            let names = source_labels(&chain);
            tq = Some(freeze(t));
            fc = Some(freeze(f));
            mt = Some(freeze(mtq));
            labels = Some(PyTuple::new(py, &names)?.unbind());
            joint_tuple = Some(PyTuple::new(py, &js)?.unbind());
            rows = Some((js, names.len()));
        }
        Ok(PyInverseDynamics {
            joint_torque,
            joint_force,
            spanning_muscle_force,
            intersegmental_force,
            muscle_torque,
            residual_torque,
            force_residual,
            com_acceleration,
            joint_torque_contributions: tq,
            joint_force_contributions: fc,
            muscle_torque_contributions: mt,
            sources: labels,
            joints: joint_tuple,
            batch,
            n_links: n,
            theta,
            chain,
            formulation,
            rows,
        })
    }

    fn n_samples(&self) -> usize {
        self.batch.iter().product()
    }

    /// An output that `outputs=` may have left out, or an InputError saying so.
    fn computed<'a>(
        &self,
        output: &'a Option<Py<PyArrayDyn<f64>>>,
        name: &str,
        needed_by: &str,
    ) -> PyResult<&'a Py<PyArrayDyn<f64>>> {
        output.as_ref().ok_or_else(|| {
            invalid_option(
                "outputs",
                &format!("outputs including {name:?} ({needed_by} needs it; outputs=None computes every output)"),
                format!("a result computed without {name:?}"),
            )
        })
    }

    /// The contribution rows, or an InputError when contributions were not computed.
    fn rows(&self, needed_by: &str) -> PyResult<(&[usize], usize)> {
        self.rows.as_ref().map(|(js, ns)| (js.as_slice(), *ns)).ok_or_else(|| {
            invalid_option(
                "contributions",
                &format!("True in Chain.inverse_dynamics ({needed_by} needs the per-source contributions)"),
                "False",
            )
        })
    }

    /// The joint force contributions (`len` values: N x J x S x 2), computed by the call.
    fn force_contributions<'py>(&self, py: Python<'py>, len: usize) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
        view(py, self.joint_force_contributions.as_ref().ok_or_else(internal_error)?, len, "joint_force_contributions")
    }

    /// Resolve `forces` (N x J x per_joint x 2, world frame, Phi_(k-1,k)) as (compression,
    /// shear) on one side of the joints `joints`, detached: the core's `resolve_joint_forces`.
    fn resolve(
        &self,
        py: Python<'_>,
        forces: &[f64],
        joints: &[usize],
        per_joint: usize,
        side: Side,
        angles: Option<&[f64]>,
    ) -> PyResult<Vec<f64>> {
        let len = self.n_samples() * self.n_links;
        let guard = self.theta.as_ref().map(|a| view(py, a, len, "theta")).transpose()?;
        let theta: &[f64] = match &guard {
            Some(g) => g.as_slice()?,
            None => &[],
        };
        let chain = &self.chain;
        let out = py.detach(|| {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                let mut out = vec![0.0; forces.len()];
                resolve_joint_forces(chain, theta, joints, per_joint, forces, side, angles, &mut out).map(|()| out)
            }))
        });
        out.map_err(|_| internal_error())?.map_err(to_py)
    }
}

/// A read-only view of an array the result holds, `len` values long. The caller's out= arrays
/// (and theta) stay the caller's: one resized in place since the call is a ShapeError.
fn view<'py>(
    py: Python<'py>,
    a: &Py<PyArrayDyn<f64>>,
    len: usize,
    name: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    let g = a.bind(py).try_readonly().map_err(PyErr::from)?;
    let found = g.len();
    if found != len || g.as_slice().is_err() {
        return Err(shape(
            name,
            format!("the {len} contiguous values this result was computed with"),
            format!("{found} values: the array was resized since the call"),
        ));
    }
    Ok(g)
}

#[pymethods]
impl PyInverseDynamics {
    /// The batch shape (theta's leading shape).
    #[getter]
    fn batch_shape<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, &self.batch)
    }

    /// Number of links n.
    #[getter]
    fn n_links(&self) -> usize {
        self.n_links
    }

    /// "distal" or "proximal": the data set the joint loads were computed from.
    #[getter]
    fn formulation(&self) -> &'static str {
        match self.formulation {
            Formulation::Distal => "distal",
            Formulation::Proximal => "proximal",
        }
    }

    /// The names of the outputs this result holds (every one unless `outputs=` chose some).
    #[getter]
    fn outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let held = [
            &self.joint_torque,
            &self.joint_force,
            &self.spanning_muscle_force,
            &self.intersegmental_force,
            &self.muscle_torque,
            &self.residual_torque,
            &self.force_residual,
            &self.com_acceleration,
        ];
        let names: Vec<&str> =
            OUTPUT_NAMES.iter().zip(held).filter(|(_, a)| a.is_some()).map(|(name, _)| *name).collect();
        PyTuple::new(py, names)
    }

    /// The joint forces resolved as (compression, shear) in a link frame: (..., n, 2).
    ///
    /// For joint k (index k-1), with delta_k the frame angle (0 by default) rotating the link's
    /// axis counter-clockwise (e.g. a tibial plateau slope), u = (cos a, sin a) and
    /// w = (-sin a, cos a):
    ///
    /// on="distal" (default): the force on the distal link k, F = -joint_force[..., k-1, :],
    /// in link k's frame, a = theta_k + delta_k. Link k lies along +u from J_k, so
    /// compression = F . u, shear = F . w.
    ///
    /// on="proximal": the force on the proximal body k-1, F = joint_force[..., k-1, :], in
    /// body k-1's frame, a = theta_(k-1) + delta_k. J_k is the distal end of body k-1, which lies
    /// along -u from J_k, so compression = -F . u, shear = F . w. For k = 1 the body is the
    /// base, whose frame is the world frame (theta_0 = 0): u = X (rotated by delta_1), i.e. the
    /// base is taken to lie on the -X side of J_1; use frame_angle to give its axis another
    /// direction.
    ///
    /// Compression is positive when the joint pushes the link toward its own body (negative:
    /// distraction); shear is the component along the link's w axis (k x u). frame_angle:
    /// None, a scalar (every joint) or n values (one per joint), rad. The resolution is the
    /// core's `jointload::frames::resolve_joint_forces`. Needs joint_force (InputError when
    /// `outputs=` left it out).
    #[pyo3(signature = (on = "distal", frame_angle = None))]
    fn joint_force_in_link_frame<'py>(
        &self,
        py: Python<'py>,
        on: &str,
        frame_angle: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let side = parse_side(on)?;
        let n = self.n_links;
        let angles = parse_frame_angle(py, frame_angle, n, "one angle per joint")?;
        let force = self.computed(&self.joint_force, "joint_force", "joint_force_in_link_frame")?;
        let force_guard = view(py, force, self.n_samples() * n * 2, "joint_force")?;
        let joints: Vec<usize> = (1..=n).collect();
        let out = self.resolve(py, force_guard.as_slice()?, &joints, 1, side, angles.as_deref())?;
        let full: Vec<usize> = self.batch.iter().copied().chain([n, 2]).collect();
        to_array(py, out, &full)
    }

    /// Each source's part of the joint force resolved as (compression, shear) in a link frame:
    /// (..., J, S, 2), rows as `joints`, sources as `sources`.
    ///
    /// The same resolution as joint_force_in_link_frame (see there for on= and the signs),
    /// applied to joint_force_contributions: the map is linear, so the parts sum over the source
    /// axis to joint_force_in_link_frame at the same joints. frame_angle: None, a scalar (every
    /// joint) or one angle per contribution row (J values, in the order of `joints`), rad.
    /// Needs contributions=True.
    #[pyo3(signature = (on = "distal", frame_angle = None))]
    fn joint_force_contributions_in_link_frame<'py>(
        &self,
        py: Python<'py>,
        on: &str,
        frame_angle: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let side = parse_side(on)?;
        let (joints, ns) = self.rows("joint_force_contributions_in_link_frame")?;
        let angles = parse_frame_angle(py, frame_angle, joints.len(), "one angle per joint of `joints`")?;
        let force_guard = self.force_contributions(py, self.n_samples() * joints.len() * ns * 2)?;
        let out = self.resolve(py, force_guard.as_slice()?, joints, ns, side, angles.as_deref())?;
        let full: Vec<usize> = self.batch.iter().copied().chain([joints.len(), ns, 2]).collect();
        to_array(py, out, &full)
    }

    /// One joint output split by source, one row per sample: a pandas DataFrame when pandas
    /// can be imported, else a numpy structured array with the same named fields.
    ///
    /// joint: a 1-based joint number, or a link's name meaning the joint at its proximal end
    /// (link k: joint k; e.g. "shank" is the knee when the shank is link 2); it must be one of
    /// `joints`. component: "torque" (joint_torque), "force_x" / "force_y" (joint_force, world
    /// frame, the force on body k-1), "compression" / "shear" (the joint force in a link frame,
    /// as joint_force_in_link_frame, with on= and a scalar frame_angle= in rad; only for these
    /// two), or "muscle_torque" (muscle_torque).
    ///
    /// Rows are the samples, the batch flattened in C order (numpy.unravel_index gives the
    /// position); columns are the source labels of `sources` (for "muscle_torque": the muscle
    /// labels, "muscle:<name>") and "total": the output itself (when `outputs=` left it out,
    /// the sum of the parts). N for forces, N m for torques. Needs contributions=True.
    #[pyo3(signature = (joint, component, *, on = None, frame_angle = None))]
    fn contributions_table<'py>(
        &self,
        py: Python<'py>,
        joint: &Bound<'py, PyAny>,
        component: &str,
        on: Option<&str>,
        frame_angle: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let component = Component::parse(component)?;
        if !component.in_link_frame() {
            if let Some(on) = on {
                return Err(invalid_option(
                    "on",
                    "None unless component is \"compression\" or \"shear\"",
                    format!("{on:?}"),
                ));
            }
            if let Some(f) = frame_angle.filter(|f| !f.is_none()) {
                return Err(invalid_option(
                    "frame_angle",
                    "None unless component is \"compression\" or \"shear\"",
                    f.repr().map(|r| r.to_string()).unwrap_or_else(|_| type_name(f)),
                ));
            }
        }
        let (joints, ns) = self.rows("contributions_table")?;
        let k = joint_number(&self.chain, joint, "joint")?;
        let jj = joints.iter().position(|&j| j == k).ok_or_else(|| {
            invalid_option(
                "joint",
                &format!("one of the joints the contributions were computed for, {} (joints=)", fmt_shape(joints)),
                k,
            )
        })?;
        let (big_n, nj, n) = (self.n_samples(), joints.len(), self.n_links);
        let labels = source_labels(&self.chain);
        // Columns: (indices into the contributions' last axis, labels), then the total.
        let (per, mut columns): (usize, Vec<String>) = match component {
            Component::MuscleTorque => {
                let muscles = sources(&self.chain)
                    .iter()
                    .zip(&labels)
                    .filter(|(s, _)| matches!(s, Source::Muscle(_)))
                    .map(|(_, l)| l.clone())
                    .collect();
                (self.chain.n_muscles(), muscles)
            }
            _ => (ns, labels),
        };
        columns.push("total".to_owned());
        let width = per + 1;
        let mut values = vec![0.0; big_n * width];
        // parts(s, v) and total(s) fill the table.
        let mut fill = |parts: &dyn Fn(usize, usize) -> f64, total: Option<&dyn Fn(usize) -> f64>| {
            for s in 0..big_n {
                let row = &mut values[s * width..(s + 1) * width];
                let mut sum = 0.0;
                for (v, cell) in row[..per].iter_mut().enumerate() {
                    *cell = parts(s, v);
                    sum += *cell;
                }
                row[per] = total.map_or(sum, |t| t(s));
            }
        };
        match component {
            Component::Torque | Component::MuscleTorque => {
                let (c, total, names) = if component == Component::Torque {
                    (
                        self.joint_torque_contributions.as_ref(),
                        self.joint_torque.as_ref(),
                        ["joint_torque_contributions", "joint_torque"],
                    )
                } else {
                    (
                        self.muscle_torque_contributions.as_ref(),
                        self.muscle_torque.as_ref(),
                        ["muscle_torque_contributions", "muscle_torque"],
                    )
                };
                let c = view(py, c.ok_or_else(internal_error)?, big_n * nj * per, names[0])?;
                let c = c.as_slice()?;
                let t = total.map(|t| view(py, t, big_n * n, names[1])).transpose()?;
                let t = t.as_ref().map(|t| t.as_slice()).transpose()?;
                let total = t.map(|t| move |s: usize| t[s * n + k - 1]);
                fill(&|s, v| c[(s * nj + jj) * per + v], total.as_ref().map(|f| f as &dyn Fn(usize) -> f64));
            }
            Component::ForceX | Component::ForceY => {
                let xy = usize::from(component == Component::ForceY);
                let c = self.force_contributions(py, big_n * nj * ns * 2)?;
                let c = c.as_slice()?;
                let t = self.joint_force.as_ref().map(|t| view(py, t, big_n * n * 2, "joint_force")).transpose()?;
                let t = t.as_ref().map(|t| t.as_slice()).transpose()?;
                let total = t.map(|t| move |s: usize| t[2 * (s * n + k - 1) + xy]);
                fill(&|s, v| c[2 * ((s * nj + jj) * per + v) + xy], total.as_ref().map(|f| f as &dyn Fn(usize) -> f64));
            }
            Component::Compression | Component::Shear => {
                let side = parse_side(on.unwrap_or("distal"))?;
                let angles = parse_frame_angle(py, frame_angle, 1, "the joint's frame angle")?;
                let ci = usize::from(component == Component::Shear);
                // This joint's rows of the contributions (N x 1 x S x 2) and of the total (N x 1 x 2).
                let c = self.force_contributions(py, big_n * nj * ns * 2)?;
                let c = c.as_slice()?;
                let mut rows = Vec::with_capacity(big_n * ns * 2);
                for s in 0..big_n {
                    rows.extend_from_slice(&c[2 * (s * nj + jj) * ns..2 * (s * nj + jj + 1) * ns]);
                }
                let parts = self.resolve(py, &rows, &[k], ns, side, angles.as_deref())?;
                let total = match &self.joint_force {
                    Some(f) => {
                        let f = view(py, f, big_n * n * 2, "joint_force")?;
                        let f = f.as_slice()?;
                        let own: Vec<f64> =
                            (0..big_n).flat_map(|s| [f[2 * (s * n + k - 1)], f[2 * (s * n + k - 1) + 1]]).collect();
                        Some(self.resolve(py, &own, &[k], 1, side, angles.as_deref())?)
                    }
                    None => None,
                };
                let total = total.as_ref().map(|t| move |s: usize| t[2 * s + ci]);
                fill(&|s, v| parts[2 * (s * ns + v) + ci], total.as_ref().map(|f| f as &dyn Fn(usize) -> f64));
            }
        }
        let values = to_array(py, values, &[big_n, width])?;
        let tabulate = py.import("jointload._table")?.getattr("tabulate")?;
        tabulate.call1((values, PyTuple::new(py, &columns)?))
    }

    fn __repr__(&self) -> String {
        let contributions = match &self.rows {
            Some((js, ns)) => format!(", contributions: {ns} sources at joints {}", fmt_shape(js)),
            None => String::new(),
        };
        format!(
            "InverseDynamics(formulation={:?}, batch_shape={}, n_links={}{contributions})",
            self.formulation(),
            fmt_shape(&self.batch),
            self.n_links
        )
    }
}
