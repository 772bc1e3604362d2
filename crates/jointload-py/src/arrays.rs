//! Conversions between numpy arrays and the core's row-major slices, and all the unsafe
//! buffer code of the bindings.
//!
//! Inputs are converted to C-contiguous, aligned float64 arrays (without a copy when they
//! already are one) and read through numpy-crate guards; outputs are numpy arrays created
//! zeroed (`calloc`: large ones are not written twice) that the core writes while the
//! interpreter is released, then made read-only and returned: no copy of any output.

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::prelude::*;
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::exceptions::{PyMemoryError, PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyModule, PyTuple};

use jointload::error::{fmt_shape, Extent};

use crate::error::{passes_through, shape, InputError};
use crate::model::type_name;

pub(crate) fn numpy(py: Python<'_>) -> PyResult<&Bound<'_, PyModule>> {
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
    // What the input is, before any conversion: only real numbers are angles, torques and
    // forces. numpy would turn dates, strings of digits, complex numbers (dropping their
    // imaginary part), booleans and None (as NaN) into float64 without a word.
    // A failed conversion is bad input, but running out of memory or an interrupt is not:
    // those pass through as they are.
    let bad = |e: PyErr| {
        if passes_through(&e) {
            return e;
        }
        let err = InputError::new_err(format!(
            "{argument}: expected an array-like of real numbers, found {} ({})",
            type_name(obj),
            e.value(py)
        ));
        err.set_cause(py, Some(e));
        err
    };
    let raw = np.call_method1("asarray", (obj,)).map_err(bad)?;
    let dtype = raw.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    // Booleans among numbers in a list ([True, 2.0]) come out of numpy as floats; only the
    // list itself still shows them.
    if matches!(kind.as_str(), "f" | "i" | "u") && holds_bool(obj, &np.getattr("bool_")?, 0)? {
        return Err(InputError::new_err(format!(
            "{argument}: expected real numbers (an array-like of floats or integers), found booleans among \
             the numbers of a {} (True and False would be taken as 1 and 0)",
            type_name(obj)
        )));
    }
    if !matches!(kind.as_str(), "f" | "i" | "u") {
        let what = match kind.as_str() {
            "b" => "booleans",
            "c" => "complex numbers",
            "M" | "m" => "dates or durations",
            "U" | "S" => "strings",
            "O" => "Python objects (None, or values numpy cannot make one array of)",
            _ => "values of another kind",
        };
        return Err(InputError::new_err(format!(
            "{argument}: expected real numbers (an array-like of floats or integers), found {what} (dtype {})",
            dtype.str()?
        )));
    }
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", numpy::dtype::<f64>(py))?;
    kwargs.set_item("order", "C")?;
    let converted = np.call_method("asarray", (&raw,), Some(&kwargs)).map_err(bad)?;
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

/// Whether a (nested) list or tuple holds a bool (Python's or numpy's) anywhere: the element
/// walk is only done for sequences, whose conversion by numpy walks them anyway.
fn holds_bool(obj: &Bound<'_, PyAny>, numpy_bool: &Bound<'_, PyAny>, depth: usize) -> PyResult<bool> {
    // The common elements first, by their exact type: no isinstance call.
    if obj.is_exact_instance_of::<PyFloat>() || obj.is_exact_instance_of::<PyInt>() {
        return Ok(false);
    }
    if obj.is_instance_of::<PyBool>() || obj.is_instance(numpy_bool)? {
        return Ok(true);
    }
    // A numpy array inside the list: its dtype says (a bool array among float ones).
    if let Ok(array) = obj.cast::<numpy::PyUntypedArray>() {
        return Ok(array.dtype().is_equiv_to(&numpy::dtype::<bool>(obj.py())));
    }
    // numpy refuses more than 64 dimensions; deeper nesting is no array of numbers.
    if depth > 64 {
        return Ok(false);
    }
    if let Ok(list) = obj.cast::<PyList>() {
        for item in list.iter() {
            if holds_bool(&item, numpy_bool, depth + 1)? {
                return Ok(true);
            }
        }
    } else if let Ok(tuple) = obj.cast::<PyTuple>() {
        for item in tuple.iter() {
            if holds_bool(&item, numpy_bool, depth + 1)? {
                return Ok(true);
            }
        }
    }
    Ok(false)
}

/// C-contiguous and aligned: viewable as a slice.
pub(crate) fn usable(a: &Bound<'_, PyArrayDyn<f64>>) -> bool {
    a.is_c_contiguous() && a.is_aligned()
}

/// The byte range of a slice's data.
pub(crate) fn span(s: &[f64]) -> std::ops::Range<usize> {
    let start = s.as_ptr() as usize;
    start..start + std::mem::size_of_val(s)
}

/// Read-only guard of the input `argument`, so that its slice can cross `detach`. An array
/// another call is writing into (its `out=`, on another thread) is an InputError naming it.
pub(crate) fn guard<'py>(a: &Bound<'py, PyArrayDyn<f64>>, argument: &str) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    a.try_readonly().map_err(|_| {
        crate::error::InputError::new_err(format!(
            "{argument}: expected an array that no call is writing into, found one that is another call's out= \
             array (on another thread) while that call runs"
        ))
    })
}

pub(crate) fn slice<'a>(g: &'a PyReadonlyArrayDyn<'_, f64>) -> PyResult<&'a [f64]> {
    g.as_slice().map_err(PyErr::from)
}

/// A zeroed, C-ordered float64 numpy array of this shape (`numpy.zeros`), for the core to
/// write an output into. A request too large for memory (e.g. the contributions of 10^6
/// samples of a long chain) raises MemoryError, with a hint.
pub(crate) fn zeros<'py>(
    py: Python<'py>,
    shape: &[usize],
    what: &str,
    hint: &dyn Fn() -> String,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    new_array(py, shape, what, hint, true)
}

/// As [`zeros`], but the values are whatever the memory held (`numpy.empty`): for an output
/// the core writes wholly, value by value, in every sample (static optimisation; a Rust test
/// fills the buffers with a marker and checks none is left). It saves zeroing the memory on
/// the calling thread before the threads write it.
pub(crate) fn uninitialised<'py>(
    py: Python<'py>,
    shape: &[usize],
    what: &str,
    hint: &dyn Fn() -> String,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    new_array(py, shape, what, hint, false)
}

fn new_array<'py>(
    py: Python<'py>,
    shape: &[usize],
    what: &str,
    hint: &dyn Fn() -> String,
    zeroed: bool,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let mut dims = shape.iter().map(|&d| numpy::npyffi::npy_intp::try_from(d).unwrap_or(-1)).collect::<Vec<_>>();
    // SAFETY: PyArray_Zeros and PyArray_Empty take the dimensions and steal the dtype
    // reference, as in the numpy crate's own `PyArray::zeros`; a null result carries a Python
    // error (too large, no memory).
    let array = unsafe {
        let (nd, d, dtype) =
            (dims.len() as std::os::raw::c_int, dims.as_mut_ptr(), numpy::dtype::<f64>(py).into_dtype_ptr());
        let ptr = if zeroed {
            numpy::PY_ARRAY_API.PyArray_Zeros(py, nd, d, dtype, 0)
        } else {
            numpy::PY_ARRAY_API.PyArray_Empty(py, nd, d, dtype, 0)
        };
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
        // SAFETY: PyArray_Zeros/PyArray_Empty with the float64 dtype return a float64 ndarray.
        .map(|a| unsafe { a.cast_into_unchecked::<PyArrayDyn<f64>>() })
}

/// An output array's data, to be written by the core while detached.
pub(crate) struct Raw {
    ptr: *mut f64,
    len: usize,
}

// SAFETY: a `Raw` is either the only handle on the data of an array created by `zeros` or
// `uninitialised` (whose memory holds some bytes, and any bit pattern is a valid f64) and not
// yet shown to Python, or the data of a caller's `out=` array borrowed exclusively for writing
// (its numpy-crate guard is held until the core is done, and it was checked to share no memory
// with the inputs or the other outputs);
// it is written on one thread at a time (inside `detach`, through the slice of `Raw::slice`),
// and the array outlives that (it is held by the caller). As for the inputs, Python code on
// another thread that writes the same arrays during the call races with the core, as it would
// with a numpy ufunc's `out=`.
unsafe impl Send for Raw {}

impl Raw {
    pub(crate) fn of(a: &Bound<'_, PyArrayDyn<f64>>) -> Raw {
        Raw { ptr: a.data(), len: a.len() }
    }

    /// Its first `len` values only (at most all of them).
    pub(crate) fn first(self, len: usize) -> Raw {
        Raw { ptr: self.ptr, len: len.min(self.len) }
    }

    /// SAFETY: the array must be alive, C-contiguous, and not read or written elsewhere while
    /// the slice lives.
    pub(crate) unsafe fn slice<'a>(&mut self) -> &'a mut [f64] {
        if self.len == 0 {
            return &mut [];
        }
        // SAFETY: by the caller's contract; numpy's data pointer is aligned for f64.
        unsafe { std::slice::from_raw_parts_mut(self.ptr, self.len) }
    }
}

/// numpy's PyArray_ISWRITEABLE.
pub(crate) fn writeable(a: &Bound<'_, PyArrayDyn<f64>>) -> bool {
    // SAFETY: reads the flags of a live array object.
    unsafe {
        (*numpy::npyffi::objects::_PyArray_GET_ITEM_DATA(a.as_array_ptr())).flags & numpy::npyffi::NPY_ARRAY_WRITEABLE
            != 0
    }
}

/// Make an array read-only (numpy's PyArray_CLEARFLAGS(a, NPY_ARRAY_WRITEABLE)).
pub(crate) fn freeze(a: Bound<'_, PyArrayDyn<f64>>) -> Py<PyArrayDyn<f64>> {
    // SAFETY: the array was created here and has not been handed out: no borrow of it exists.
    // (The numpy crate's safe route, `readwrite().make_nonwriteable()`, costs a round trip
    // through its borrow table per array.)
    unsafe {
        (*numpy::npyffi::objects::_PyArray_GET_ITEM_DATA(a.as_array_ptr())).flags &=
            !numpy::npyffi::NPY_ARRAY_WRITEABLE;
    }
    a.unbind()
}

pub(crate) fn internal_error() -> PyErr {
    PyRuntimeError::new_err("jointload: internal error (the core panicked); please report this with the inputs")
}

/// A core buffer as a numpy array of the given shape, without a copy.
pub(crate) fn to_array<'py>(py: Python<'py>, data: Vec<f64>, shape: &[usize]) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let array = ArrayD::from_shape_vec(IxDyn(shape), data).map_err(|_| internal_error())?;
    Ok(PyArrayDyn::from_owned_array(py, array))
}

/// A read-only view of an array the result holds, `len` values long. The caller's out= arrays
/// (and theta) stay the caller's: one resized in place since the call is a ShapeError.
pub(crate) fn view<'py>(
    py: Python<'py>,
    a: &Py<PyArrayDyn<f64>>,
    len: usize,
    name: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    let g = guard(a.bind(py), name)?;
    let found = g.len();
    if found != len || g.as_slice().is_err() {
        return Err(shape(name, Extent::AsComputed(len), Extent::Values(found), ""));
    }
    Ok(g)
}
