//! What the results share: joint forces resolved in link frames and the contribution tables'
//! options and wrapping (`InverseDynamics`, `Induced`), and the checks of the arrays a pickled
//! result is rebuilt from (every result class).
//!
//! Pickling: each result's `__reduce__` hands its class's `_from_state` the arrays it holds
//! and what they were computed with (the chain, which pickles itself, the joints, the batch
//! shape); `_from_state` checks every array against that (float64 of the shape the result
//! would have computed; a ShapeError or InputError naming the array otherwise) and makes it
//! read-only again, so a rebuilt result is as safe to use as the one pickled.

use std::sync::Arc;

use jointload::frames::{resolve_joint_forces, Side};
use jointload::table::{Component, Table};
use jointload::Chain;
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use jointload::error::{fmt_shape, Extent};
use numpy::prelude::*;
use numpy::PyUntypedArray;

use crate::arrays::{freeze, internal_error, to_array, usable, view};
use crate::error::{invalid_option, shape, to_py, InputError};
use crate::model::type_name;
use crate::options::{parse_frame_angle, parse_side};

/// Resolve `forces` (N x J x per_joint x 2, world frame, Phi_(k-1,k)) as (compression, shear)
/// on one side of the joints `joints`, detached: the core's `resolve_joint_forces`. `theta`
/// is the result's copy of the angles (N x n values).
#[allow(clippy::too_many_arguments)] // the result's angles and the forces' layout
pub(crate) fn resolve(
    py: Python<'_>,
    chain: &Arc<Chain>,
    theta: Option<&Py<PyArrayDyn<f64>>>,
    n_samples: usize,
    forces: &[f64],
    joints: &[usize],
    per_joint: usize,
    side: Side,
    angles: Option<&[f64]>,
) -> PyResult<Vec<f64>> {
    let len = n_samples * chain.n_links();
    let guard = theta.map(|a| view(py, a, len, "theta")).transpose()?;
    let theta: &[f64] = match &guard {
        Some(g) => g.as_slice()?,
        None => &[],
    };
    let out = py.detach(|| {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let mut out = vec![0.0; forces.len()];
            resolve_joint_forces(chain, theta, joints, per_joint, forces, side, angles, &mut out).map(|()| out)
        }))
    });
    out.map_err(|_| internal_error())?.map_err(to_py)
}

/// The side and frame angle of a contribution table: `on=` and `frame_angle=` are for the
/// link-frame components only (an InputError for another component).
pub(crate) fn table_frame(
    py: Python<'_>,
    component: Component,
    on: Option<&str>,
    frame_angle: Option<&Bound<'_, PyAny>>,
) -> PyResult<(Side, Option<f64>)> {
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
        return Ok((Side::Distal, None));
    }
    let side = parse_side(on.unwrap_or("distal"))?;
    let angles = parse_frame_angle(py, frame_angle, 1, "the joint's frame angle")?;
    Ok((side, angles.map(|a| a[0])))
}

/// Build a table with `make` (detached when it resolves in a link frame) and wrap it as
/// `jointload._table.tabulate` does: a DataFrame when pandas is there, else a structured array.
pub(crate) fn tabulate<'py>(
    py: Python<'py>,
    component: Component,
    n_samples: usize,
    make: impl FnOnce() -> jointload::Result<Table> + Send,
) -> PyResult<Bound<'py, PyAny>> {
    let run = || std::panic::catch_unwind(std::panic::AssertUnwindSafe(make));
    // Resolving in a link frame runs detached; reading the world-frame parts, attached.
    let table = if component.in_link_frame() { py.detach(run) } else { run() };
    let Table { columns, values } = table.map_err(|_| internal_error())?.map_err(to_py)?;
    let width = columns.len();
    let values = to_array(py, values, &[n_samples, width])?;
    let tabulate = py.import("jointload._table")?.getattr("tabulate")?;
    tabulate.call1((values, PyTuple::new(py, &columns)?))
}

/// One float64 array of a pickled result's state, checked to have `expected` shape and made
/// read-only (the array unpickling made, not a copy). `argument` names it in errors.
pub(crate) fn state_array(obj: &Bound<'_, PyAny>, argument: &str, expected: &[usize]) -> PyResult<Py<PyArrayDyn<f64>>> {
    let array = obj.cast::<PyArrayDyn<f64>>().map_err(|_| {
        InputError::new_err(format!(
            "{argument}: expected a numpy.ndarray of dtype float64, found {}",
            describe_array(obj)
        ))
    })?;
    if !usable(array) {
        return Err(InputError::new_err(format!(
            "{argument}: expected a C-contiguous, aligned array, found one that is not"
        )));
    }
    state_shape(argument, expected, array.shape())?;
    // copy.copy hands over the result's own arrays, which may be a caller's out= arrays: those
    // stay writeable, and the rebuilt result holds a read-only view of them.
    if crate::arrays::writeable(array) {
        let view = array.call_method0("view")?.cast_into::<PyArrayDyn<f64>>().map_err(PyErr::from)?;
        return Ok(freeze(view));
    }
    Ok(array.clone().unbind())
}

/// An array of another dtype (the integer iterations, the status names) of a pickled result's
/// state: a numpy array of dtype kind `kind` ("i" integers, "U" strings) and shape `expected`,
/// made read-only.
pub(crate) fn state_other(
    obj: &Bound<'_, PyAny>,
    argument: &str,
    kind: char,
    expected: &[usize],
) -> PyResult<Py<PyAny>> {
    let found_kind = obj.cast::<PyUntypedArray>().ok().map(|a| a.dtype().kind() as char);
    if found_kind != Some(kind) {
        let wanted = if kind == 'U' { "strings (dtype kind 'U')" } else { "integers (dtype kind 'i')" };
        return Err(InputError::new_err(format!(
            "{argument}: expected a numpy.ndarray of {wanted}, found {}",
            describe_array(obj)
        )));
    }
    let array = obj.cast::<PyUntypedArray>()?;
    state_shape(argument, expected, array.shape())?;
    obj.getattr("flags")?.setattr("writeable", false)?;
    Ok(obj.clone().unbind())
}

/// A pickled result's array has the shape the result was computed with.
fn state_shape(argument: &str, expected: &[usize], found: &[usize]) -> PyResult<()> {
    if found == expected {
        return Ok(());
    }
    Err(shape(
        argument,
        Extent::Shape(expected.to_vec()),
        Extent::Shape(found.to_vec()),
        "the shape the pickled result was computed with",
    ))
}

/// What an object of a pickled state is, for error messages: its type, and its dtype when it
/// is an array.
fn describe_array(obj: &Bound<'_, PyAny>) -> String {
    match obj.cast::<PyUntypedArray>() {
        Ok(a) => format!("an array of dtype {} and shape {}", a.dtype(), fmt_shape(a.shape())),
        Err(_) => type_name(obj),
    }
}

/// A batch shape of a pickled state: theta's leading shape `shape[..-1]` with the last axis of
/// size `n` (the chain's link count), or a ShapeError naming `argument`.
pub(crate) fn batch_of(shape_found: &[usize], n: usize, argument: &str) -> PyResult<Vec<usize>> {
    match shape_found.split_last() {
        Some((&last, batch)) if last == n => Ok(batch.to_vec()),
        _ => Err(shape(
            argument,
            Extent::Trailing(vec![n]),
            Extent::Shape(shape_found.to_vec()),
            "the batch shape, then one value per link",
        )),
    }
}
