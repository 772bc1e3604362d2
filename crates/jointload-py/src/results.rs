//! What the results of the per-source algorithms (`InverseDynamics`, `Induced`) share: joint
//! forces resolved in link frames, and the contribution tables' options and wrapping.

use std::sync::Arc;

use jointload::frames::{resolve_joint_forces, Side};
use jointload::table::{Component, Table};
use jointload::Chain;
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::arrays::{internal_error, to_array, view};
use crate::error::{invalid_option, to_py};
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
