//! Bindings of [`jointload::dynamics`]: `Chain.mass_matrix`, `Chain.moment_arms`,
//! `Chain.forward_dynamics` and its result.
//!
//! As for inverse dynamics: the inputs are converted and their shapes checked while attached,
//! the output is a zeroed numpy array of its final shape that the core writes while the
//! interpreter is released, then made read-only.

use std::sync::Arc;

use jointload::dynamics::{forward_dynamics_into, mass_matrix_into, moment_arms_into, Coordinates};
use jointload::error::fmt_shape;
use jointload::outputs::Dims;
use jointload::{Chain, Output};
use numpy::{PyArrayDyn, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyTuple, PyType};

use crate::arrays::{freeze, internal_error, zeros, Raw};
use crate::error::{invalid_option, to_py, InputError};
use crate::inputs::{convert, Given};
use crate::model::type_name;
use crate::options::{parse_point_frame, parse_threads};
use crate::results::state_array;

/// Compute one output of shape `batch + tail` with `run` (detached) and return it read-only.
fn compute<'py>(
    py: Python<'py>,
    chain: &Chain,
    output: Output,
    batch: &[usize],
    run: impl FnOnce(&mut [f64]) -> jointload::Result<()> + Send,
) -> PyResult<Py<PyArrayDyn<f64>>> {
    let shape = output.shape(batch, &Dims::of(chain));
    let array = zeros(py, &shape, output.name(), &|| "; split the batch".to_owned())?;
    let mut raw = Raw::of(&array);
    let result = py.detach(|| {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            // SAFETY: the data of the array just created, not yet shown to Python.
            run(unsafe { raw.slice() })
        }))
    });
    match result {
        Ok(Ok(())) => Ok(freeze(array)),
        Ok(Err(e)) => Err(to_py(e)),
        Err(_) => Err(internal_error()),
    }
}

/// `coordinates=`.
fn parse_coordinates(s: &str) -> PyResult<Coordinates> {
    match s {
        "absolute" => Ok(Coordinates::Absolute),
        "relative" => Ok(Coordinates::Relative),
        other => Err(invalid_option("coordinates", "\"absolute\" or \"relative\"", format!("{other:?}"))),
    }
}

/// `Chain.mass_matrix`.
pub fn mass_matrix<'py>(
    py: Python<'py>,
    chain: &Arc<Chain>,
    theta: &Bound<'py, PyAny>,
    coordinates: &str,
    threads: Option<&Bound<'py, PyAny>>,
) -> PyResult<Py<PyArrayDyn<f64>>> {
    let coordinates = parse_coordinates(coordinates)?;
    let parallelism = parse_threads(threads)?;
    let converted = convert(py, chain, &Given { theta: Some(theta), ..Default::default() })?;
    let guards = converted.guards()?;
    let inputs = guards.inputs(jointload::PointFrame::Link)?;
    compute(py, chain, Output::MassMatrix, &converted.batch, |out| {
        mass_matrix_into(chain, inputs.theta, coordinates, parallelism, out)
    })
}

/// `Chain.moment_arms`.
pub fn moment_arms<'py>(
    py: Python<'py>,
    chain: &Arc<Chain>,
    theta: &Bound<'py, PyAny>,
    threads: Option<&Bound<'py, PyAny>>,
) -> PyResult<Py<PyArrayDyn<f64>>> {
    let parallelism = parse_threads(threads)?;
    let converted = convert(py, chain, &Given { theta: Some(theta), ..Default::default() })?;
    let guards = converted.guards()?;
    let inputs = guards.inputs(jointload::PointFrame::Link)?;
    compute(py, chain, Output::MomentArms, &converted.batch, |out| {
        moment_arms_into(chain, inputs.theta, parallelism, out)
    })
}

/// The Python arguments of `Chain.forward_dynamics`, as received.
pub struct Arguments<'a, 'py> {
    pub theta: &'a Bound<'py, PyAny>,
    pub theta_dot: &'a Bound<'py, PyAny>,
    pub joint_torque: Option<&'a Bound<'py, PyAny>>,
    pub muscle_forces: Option<&'a Bound<'py, PyAny>>,
    pub contact_forces: Option<&'a Bound<'py, PyAny>>,
    pub contact_points: Option<&'a Bound<'py, PyAny>>,
    pub contact_point_frame: &'a str,
    pub contact_moments: Option<&'a Bound<'py, PyAny>>,
    pub base_acceleration: Option<&'a Bound<'py, PyAny>>,
    pub threads: Option<&'a Bound<'py, PyAny>>,
}

/// `Chain.forward_dynamics`.
pub fn forward_dynamics<'py>(
    py: Python<'py>,
    chain: &Arc<Chain>,
    a: &Arguments<'_, 'py>,
) -> PyResult<PyForwardDynamics> {
    let frame = parse_point_frame(a.contact_point_frame)?;
    let parallelism = parse_threads(a.threads)?;
    let converted = convert(
        py,
        chain,
        &Given {
            theta: Some(a.theta),
            theta_dot: Some(a.theta_dot),
            joint_torque: a.joint_torque,
            muscle_forces: a.muscle_forces,
            contact_forces: a.contact_forces,
            contact_points: a.contact_points,
            contact_moments: a.contact_moments,
            base_acceleration: a.base_acceleration,
            ..Default::default()
        },
    )?;
    let guards = converted.guards()?;
    let inputs = guards.inputs(frame)?;
    let theta_ddot = compute(py, chain, Output::ThetaDdot, &converted.batch, |out| {
        forward_dynamics_into(chain, &inputs, parallelism, out)
    })?;
    Ok(PyForwardDynamics { theta_ddot, batch: converted.batch.clone(), n_links: chain.n_links() })
}

/// The result of `Chain.forward_dynamics` for a batch: theta_ddot (..., n), the absolute
/// angular accelerations (rad/s^2) that the loads, the muscle tensions and the applied joint
/// torques produce, with theta's batch shape `...` in front (read-only). It pickles.
#[pyclass(frozen, module = "jointload._jointload", name = "ForwardDynamics")]
pub struct PyForwardDynamics {
    /// (..., n): the angular accelerations, rad/s^2.
    #[pyo3(get)]
    theta_ddot: Py<PyArrayDyn<f64>>,
    batch: Vec<usize>,
    n_links: usize,
}

#[pymethods]
impl PyForwardDynamics {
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

    /// Pickling: the accelerations, rebuilt by `_from_state`.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let state = (slf.get().theta_ddot.clone_ref(slf.py()),).into_pyobject(slf.py())?;
        Ok((slf.get_type().getattr("_from_state")?, state))
    }

    /// The inverse of `__reduce__`: a result holding theta_ddot (..., n), float64.
    #[classmethod]
    fn _from_state(_cls: &Bound<'_, PyType>, theta_ddot: &Bound<'_, PyAny>) -> PyResult<Self> {
        let shape = match theta_ddot.cast::<PyUntypedArray>() {
            Ok(a) => a.shape().to_vec(),
            Err(_) => Vec::new(),
        };
        let (&n_links, batch) = shape.split_last().ok_or_else(|| {
            InputError::new_err(format!(
                "theta_ddot: expected a float64 array of shape (..., n), found {}",
                type_name(theta_ddot)
            ))
        })?;
        let theta_ddot = state_array(theta_ddot, "theta_ddot", &shape)?;
        Ok(PyForwardDynamics { theta_ddot, batch: batch.to_vec(), n_links })
    }

    fn __repr__(&self) -> String {
        format!("ForwardDynamics(batch_shape={}, n_links={})", fmt_shape(&self.batch), self.n_links)
    }
}
