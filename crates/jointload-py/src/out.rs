//! The caller's `out=` arrays (inverse dynamics, static optimisation): the mapping parsed, each
//! array checked against the batch and against the memory of the inputs and of the other
//! `out=` arrays, and borrowed for writing until the core is done.

use std::ops::Range;

use jointload::error::{fmt_shape, Extent};
use jointload::outputs::Dims;
use jointload::Output;
use numpy::prelude::*;
use numpy::{PyArrayDyn, PyReadwriteArrayDyn};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyString;

use crate::arrays::{usable, writeable};
use crate::error::{invalid_option, shape, InputError};
use crate::model::type_name;

/// The argument named in errors about an out= array.
pub(crate) fn argument(o: Output) -> String {
    format!("out[{:?}]", o.name())
}

/// `out=`: None, or a mapping from names of `outputs` (those `selected`, the outputs the call
/// computes) to the caller's arrays to write them into; in the order of `outputs`. Only the
/// names and the arrays' kind are checked here; their shapes are checked by [`Claims::claim`].
pub(crate) fn parse<'py>(
    out: Option<&Bound<'py, PyAny>>,
    outputs: &[Output],
    selected: &[bool],
) -> PyResult<Vec<Option<Bound<'py, PyArrayDyn<f64>>>>> {
    let mut arrays = vec![None; outputs.len()];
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
        let Some(i) = outputs.iter().position(|o| o.name() == name) else {
            let known = outputs.iter().map(|o| format!("{:?}", o.name())).collect::<Vec<_>>().join(", ");
            return Err(invalid_option("out", &format!("keys among {known}"), format!("{name:?}")));
        };
        if !selected[i] {
            return Err(invalid_option(
                "out",
                "keys among the outputs computed (outputs=)",
                format!("{name:?}, which outputs= leaves out"),
            ));
        }
        let argument = &argument(outputs[i]);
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

/// The memory the core reads (the inputs) and writes (the out= arrays claimed so far) in a call.
pub(crate) struct Claims {
    inputs: Vec<(String, Range<usize>)>,
    outs: Vec<(String, Range<usize>)>,
}

impl Claims {
    /// The claims of a call that reads `inputs` and the further arrays `more` (by argument
    /// name; None when not given).
    pub(crate) fn new(inputs: &jointload::Inputs<'_>, more: &[(&str, Option<&[f64]>)]) -> Claims {
        let read = [
            ("theta", Some(inputs.theta)),
            ("theta_dot", Some(inputs.theta_dot)),
            ("theta_ddot", inputs.theta_ddot),
            ("muscle_forces", inputs.muscle_forces),
            ("contact_forces", inputs.contact_forces),
            ("contact_points", inputs.contact_points),
            ("contact_moments", inputs.contact_moments),
            ("base_acceleration", inputs.base_acceleration),
        ];
        let inputs = read
            .iter()
            .chain(more)
            .filter_map(|&(name, s)| s.map(|s| (name.to_owned(), crate::arrays::span(s))))
            .collect();
        Claims { inputs, outs: Vec::new() }
    }

    /// Check the caller's array for `output` (theta's batch shape `batch`, then the output's
    /// own axes) and that it shares no memory with the inputs or the out= arrays claimed
    /// before it, and borrow it for writing.
    pub(crate) fn claim<'py>(
        &mut self,
        array: &Bound<'py, PyArrayDyn<f64>>,
        output: Output,
        batch: &[usize],
        dims: &Dims,
    ) -> PyResult<PyReadwriteArrayDyn<'py, f64>> {
        let argument = argument(output);
        let want = output.shape(batch, dims);
        if array.shape() != want {
            return Err(shape(
                &argument,
                Extent::Shape(want),
                Extent::Shape(array.shape().to_vec()),
                format!(
                    "theta's batch shape {}, then {} for {}",
                    fmt_shape(batch),
                    fmt_shape(&output.tail(dims)),
                    output.name()
                ),
            ));
        }
        // The core reads the inputs while it writes the outputs: no two may share memory.
        let start = array.data() as usize;
        let here = start..start + array.len() * std::mem::size_of::<f64>();
        if !here.is_empty() {
            let clash = self
                .inputs
                .iter()
                .chain(self.outs.iter())
                .find(|(_, r)| !r.is_empty() && r.start < here.end && here.start < r.end);
            if let Some((other, _)) = clash {
                return Err(InputError::new_err(format!(
                    "{argument}: expected an array that shares no memory with the inputs or the other outputs, found one that overlaps {other}"
                )));
            }
        }
        // Converting the inputs may have run Python code (`__array__`): check the kind again.
        if !usable(array) || !writeable(array) {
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
        self.outs.push((argument, here));
        Ok(guard)
    }
}
