//! Bindings of [`jointload::batch`]: `Chain.inverse_dynamics` and its result.
//!
//! While attached to the interpreter: every argument is converted to a C-contiguous, aligned
//! float64 array (without a copy when it already is one), its shape is checked against
//! theta's batch shape, and the options are parsed. Then the interpreter is released
//! (`Python::detach`) for the whole batch, which the core evaluates from zero-copy views of
//! those arrays. The outputs are the core's buffers, handed to numpy without a copy and
//! reshaped to theta's batch shape.

use std::sync::Arc;

use jointload::frames::{resolve_joint_forces, Side};
use jointload::{Chain, Formulation, Inputs, Options, Outputs, Parallelism, PointFrame};
use numpy::prelude::*;
use numpy::{PyArray1, PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::exceptions::{PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyModule};

use crate::error::{invalid_option, shape, to_py, InputError};
use crate::model::type_name;

/// Largest thread count accepted by `threads` (each count has its own pool of that size).
pub const MAX_THREADS: usize = 1024;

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
    pub threads: Option<&'a Bound<'py, PyAny>>,
}

fn numpy(py: Python<'_>) -> PyResult<&Bound<'_, PyModule>> {
    static NUMPY: PyOnceLock<Py<PyModule>> = PyOnceLock::new();
    NUMPY.get_or_try_init(py, || Ok::<_, PyErr>(py.import("numpy")?.unbind())).map(|m| m.bind(py))
}

/// `obj` as a C-contiguous, aligned float64 array: `numpy.asarray(obj, dtype=float64,
/// order="C")`, plus a copy for the rare contiguous but misaligned buffer.
pub(crate) fn as_f64_array<'py>(
    py: Python<'py>,
    obj: &Bound<'py, PyAny>,
    argument: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let np = numpy(py)?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", numpy::dtype::<f64>(py))?;
    kwargs.set_item("order", "C")?;
    let converted = np.call_method("asarray", (obj,), Some(&kwargs)).map_err(|e| {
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

/// C-contiguous and viewable as a slice (aligned).
fn usable(a: &Bound<'_, PyArrayDyn<f64>>) -> bool {
    a.is_c_contiguous() && a.try_readonly().map(|r| r.as_slice().is_ok()).unwrap_or(false)
}

pub(crate) fn fmt_shape(s: &[usize]) -> String {
    match s {
        [x] => format!("({x},)"),
        _ => format!("({})", s.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

fn parse_threads(threads: Option<&Bound<'_, PyAny>>) -> PyResult<Parallelism> {
    let expected = format!("None or an integer in 1..={MAX_THREADS}");
    let Some(t) = threads else { return Ok(Parallelism::AllCores) };
    if t.is_none() {
        return Ok(Parallelism::AllCores);
    }
    let k = match t.extract::<i64>() {
        Ok(k) => k,
        Err(_) => match t.extract::<f64>() {
            // An integer too large for i64, or not an integer at all.
            Ok(_) if t.is_instance_of::<pyo3::types::PyInt>() => return Err(invalid_option("threads", &expected, t)),
            _ => return Err(PyTypeError::new_err(format!("threads: expected None or an int, found {}", type_name(t)))),
        },
    };
    match usize::try_from(k) {
        Ok(1) => Ok(Parallelism::Sequential),
        Ok(k) if (2..=MAX_THREADS).contains(&k) => Ok(Parallelism::Threads(k)),
        _ => Err(invalid_option("threads", &expected, k)),
    }
}

/// Read-only guard of an input, so that its slice can cross `detach`.
fn guard<'py>(a: &Bound<'py, PyArrayDyn<f64>>) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    a.try_readonly().map_err(PyErr::from)
}

fn slice<'a>(g: &'a PyReadonlyArrayDyn<'_, f64>) -> PyResult<&'a [f64]> {
    g.as_slice().map_err(PyErr::from)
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
    if a.contributions {
        return Err(invalid_option(
            "contributions",
            "False (per-source contributions are not available in this version of jointload)",
            "True",
        ));
    }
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
    let check = |argument: &str, arr: &Bound<'py, PyArrayDyn<f64>>, tail: &[usize], what: &str| -> PyResult<()> {
        let want: Vec<usize> = batch.iter().chain(tail).copied().collect();
        if arr.shape() == want.as_slice() {
            Ok(())
        } else {
            Err(shape(
                argument,
                format!("shape {} (theta's batch shape {}, then {what})", fmt_shape(&want), fmt_shape(&batch)),
                format!("shape {}", fmt_shape(arr.shape())),
            ))
        }
    };
    let links = format!("{n} links");
    let theta_dot = as_f64_array(py, a.theta_dot, "theta_dot")?;
    check("theta_dot", &theta_dot, &[n], &links)?;
    let theta_ddot = as_f64_array(py, a.theta_ddot, "theta_ddot")?;
    check("theta_ddot", &theta_ddot, &[n], &links)?;
    let optional = |argument: &str, obj: Option<&Bound<'py, PyAny>>, tail: &[usize], what: &str| {
        obj.filter(|o| !o.is_none())
            .map(|o| {
                let arr = as_f64_array(py, o, argument)?;
                check(argument, &arr, tail, what)?;
                Ok::<_, PyErr>(arr)
            })
            .transpose()
    };
    let contacts2 = format!("{c} contacts x 2");
    let contacts1 = format!("{c} contacts");
    let muscle_forces = optional("muscle_forces", a.muscle_forces, &[m], &format!("{m} muscles"))?;
    let contact_forces = optional("contact_forces", a.contact_forces, &[c, 2], &contacts2)?;
    let contact_points = optional("contact_points", a.contact_points, &[c, 2], &contacts2)?;
    let contact_moments = optional("contact_moments", a.contact_moments, &[c], &contacts1)?;
    let base_acceleration = optional("base_acceleration", a.base_acceleration, &[2], "2 components")?;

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

    let (result, theta_copy) = py.detach(|| {
        let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| chain.inverse_dynamics(&inputs, &options)));
        (run, inputs.theta.to_vec())
    });
    let outputs: Outputs = match result {
        Ok(r) => r.map_err(to_py)?,
        Err(_) => return Err(internal_error()),
    };
    PyInverseDynamics::new(py, outputs, batch, theta_copy, Arc::clone(chain), formulation)
}

pub(crate) fn internal_error() -> PyErr {
    PyRuntimeError::new_err("jointload: internal error (the core panicked); please report this with the inputs")
}

/// A core buffer as a read-only numpy array of the given shape, without a copy.
fn wrap<'py>(py: Python<'py>, data: Vec<f64>, shape: &[usize]) -> PyResult<Py<PyArrayDyn<f64>>> {
    let array = PyArray1::from_vec(py, data).reshape(shape)?;
    array.getattr("flags")?.setattr("writeable", false)?;
    Ok(array.unbind())
}

/// The outputs of `Chain.inverse_dynamics` for a batch (SPEC §3), as read-only float64 arrays
/// with theta's batch shape `...` in front. Joint k is stored at index k-1.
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
/// (possibly translating) base frame, Eq. 5.
#[pyclass(frozen, module = "jointload._jointload", name = "InverseDynamics")]
pub struct PyInverseDynamics {
    #[pyo3(get)]
    joint_torque: Py<PyArrayDyn<f64>>,
    #[pyo3(get)]
    joint_force: Py<PyArrayDyn<f64>>,
    #[pyo3(get)]
    spanning_muscle_force: Py<PyArrayDyn<f64>>,
    #[pyo3(get)]
    intersegmental_force: Py<PyArrayDyn<f64>>,
    #[pyo3(get)]
    muscle_torque: Py<PyArrayDyn<f64>>,
    #[pyo3(get)]
    residual_torque: Py<PyArrayDyn<f64>>,
    #[pyo3(get)]
    force_residual: Py<PyArrayDyn<f64>>,
    #[pyo3(get)]
    com_acceleration: Py<PyArrayDyn<f64>>,
    batch: Vec<usize>,
    n_links: usize,
    /// theta, flat row-major, copied from the input: the link frames of the joint forces.
    theta: Vec<f64>,
    /// The chain the batch ran on (its link count; shared, not copied).
    chain: Arc<Chain>,
    formulation: Formulation,
}

impl PyInverseDynamics {
    fn new(
        py: Python<'_>,
        o: Outputs,
        batch: Vec<usize>,
        theta: Vec<f64>,
        chain: Arc<Chain>,
        formulation: Formulation,
    ) -> PyResult<Self> {
        let n = o.n_links;
        let with = |tail: &[usize]| batch.iter().chain(tail).copied().collect::<Vec<usize>>();
        let (s1, s2, sr) = (with(&[n]), with(&[n, 2]), with(&[2]));
        Ok(PyInverseDynamics {
            joint_torque: wrap(py, o.joint_torque, &s1)?,
            joint_force: wrap(py, o.joint_force, &s2)?,
            spanning_muscle_force: wrap(py, o.spanning_muscle_force, &s2)?,
            intersegmental_force: wrap(py, o.intersegmental_force, &s2)?,
            muscle_torque: wrap(py, o.muscle_torque, &s1)?,
            residual_torque: wrap(py, o.residual_torque, &s1)?,
            force_residual: wrap(py, o.force_residual, &sr)?,
            com_acceleration: wrap(py, o.com_acceleration, &s2)?,
            batch,
            n_links: n,
            theta,
            chain,
            formulation,
        })
    }
}

#[pymethods]
impl PyInverseDynamics {
    /// The batch shape (theta's leading shape).
    #[getter]
    fn batch_shape<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        pyo3::types::PyTuple::new(py, &self.batch)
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
    /// core's `jointload::frames::resolve_joint_forces`.
    #[pyo3(signature = (on = "distal", frame_angle = None))]
    fn joint_force_in_link_frame<'py>(
        &self,
        py: Python<'py>,
        on: &str,
        frame_angle: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let side = match on {
            "distal" => Side::Distal,
            "proximal" => Side::Proximal,
            other => return Err(invalid_option("on", "\"distal\" or \"proximal\"", format!("{other:?}"))),
        };
        let n = self.n_links;
        let angles: Option<Vec<f64>> = match frame_angle.filter(|f| !f.is_none()) {
            None => None,
            Some(f) => {
                let arr = as_f64_array(py, f, "frame_angle")?;
                let g = guard(&arr)?;
                let values = slice(&g)?;
                match arr.shape() {
                    [] => Some(vec![values[0]; n]),
                    [k] if *k == n => Some(values.to_vec()),
                    sh => {
                        return Err(shape(
                            "frame_angle",
                            format!("a scalar or shape ({n},) (one angle per joint)"),
                            format!("shape {}", fmt_shape(sh)),
                        ))
                    }
                }
            }
        };
        let force = self.joint_force.bind(py);
        let force_guard = force.try_readonly()?;
        let phi = force_guard.as_slice()?;
        let joints: Vec<usize> = (1..=n).collect();
        let (theta, chain) = (&self.theta, &self.chain);
        let out = py.detach(|| {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                let mut out = vec![0.0; phi.len()];
                resolve_joint_forces(chain, theta, &joints, 1, phi, side, angles.as_deref(), &mut out).map(|()| out)
            }))
        });
        let out = out.map_err(|_| internal_error())?.map_err(to_py)?;
        let full: Vec<usize> = self.batch.iter().copied().chain([n, 2]).collect();
        PyArray1::from_vec(py, out).reshape(full)
    }

    fn __repr__(&self) -> String {
        format!(
            "InverseDynamics(formulation={:?}, batch_shape={}, n_links={})",
            self.formulation(),
            fmt_shape(&self.batch),
            self.n_links
        )
    }
}
