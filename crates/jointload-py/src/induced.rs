//! Bindings of [`jointload::induced`]: `Chain.induced` and its result.
//!
//! As for inverse dynamics: the inputs are converted and checked while attached, the outputs
//! are zeroed numpy arrays of their final shape that the core writes while the interpreter is
//! released, then made read-only. The result keeps a copy of theta for its link-frame methods.

use std::sync::Arc;

use jointload::error::fmt_shape;
use jointload::frames::Side;
use jointload::induced::{self, constraints_by_name, induced_into};
use jointload::outputs::{Dims, INDUCED};
use jointload::table::{contribution_row, Arrays, Component, Totals};
use jointload::{Buffers, Chain, Output, Source};
use numpy::prelude::*;
use numpy::PyArrayDyn;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyString, PyTuple, PyType};

use crate::arrays::{freeze, internal_error, to_array, view, zeros, Raw};
use crate::error::{invalid_option, passes_through, to_py};
use crate::inputs::{convert, Given};
use crate::model::{type_name, PyChain};
use crate::options::{
    joint_number, parse_frame_angle, parse_joints, parse_point_frame, parse_side, parse_threads, text, text_option,
};
use crate::results::{batch_of, resolve, state_array, table_frame, tabulate};

/// The Python arguments of `Chain.induced`, as received.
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
    pub constraints: Option<&'a Bound<'py, PyAny>>,
    pub joints: Option<&'a Bound<'py, PyAny>>,
    pub threads: Option<&'a Bound<'py, PyAny>>,
}

/// `constraints=`: None (none), one contact name, or an iterable of contact names; the
/// contacts' indices, in the order given (the core checks them).
fn parse_constraints(chain: &Chain, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<usize>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(Vec::new()) };
    let not_names = |o: &Bound<'_, PyAny>| {
        PyTypeError::new_err(format!("constraints: expected None or contact names (str), found {}", type_name(o)))
    };
    let mut names: Vec<String> = Vec::new();
    if let Ok(s) = obj.cast::<PyString>() {
        names.push(s.to_cow()?.into_owned());
    } else {
        let items = match obj.try_iter() {
            Ok(items) => items,
            Err(e) if passes_through(&e) => return Err(e),
            Err(_) => return Err(not_names(obj)),
        };
        for item in items {
            let item = item?;
            let s = item.cast::<PyString>().map_err(|_| not_names(&item))?;
            names.push(s.to_cow()?.into_owned());
        }
    }
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    constraints_by_name(chain, &names).map_err(to_py)
}

/// `Chain.induced`.
pub fn induced<'py>(py: Python<'py>, chain: &Arc<Chain>, a: &Arguments<'_, 'py>) -> PyResult<PyInduced> {
    let frame = parse_point_frame(a.contact_point_frame)?;
    let parallelism = parse_threads(a.threads)?;
    let constraints = parse_constraints(chain, a.constraints)?;
    let joints = parse_joints(chain, a.joints, true)?.ok_or_else(internal_error)?;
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
    let batch = converted.batch.clone();
    let guards = converted.guards()?;
    let inputs = guards.inputs(frame)?;
    // The constraint set is checked before any output is allocated.
    induced::check_constraints(chain, &constraints).map_err(to_py)?;
    let dims = induced::dims(chain, joints.len(), &constraints);
    let hint = || {
        format!(
            "; the contributions take samples x sources x (links, or joints x 2) values: select fewer joints (joints=, now {}) or split the batch",
            joints.len()
        )
    };
    let arrays =
        INDUCED.iter().map(|&o| zeros(py, &o.shape(&batch, &dims), o.name(), &hint)).collect::<PyResult<Vec<_>>>()?;
    let theta_copy =
        zeros(py, converted.theta().ok_or_else(internal_error)?.shape(), "theta (the result's copy)", &|| {
            "; split the batch".to_owned()
        })?;
    let mut raw: Vec<Raw> = arrays.iter().map(Raw::of).collect();
    let mut raw_theta = Raw::of(&theta_copy);
    let result = py.detach(|| {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            // SAFETY: each Raw is the data of a distinct array created above and not yet shown
            // to Python, held alive by `arrays` and `theta_copy`.
            let mut out = Buffers::new();
            for (&o, r) in INDUCED.iter().zip(raw.iter_mut()) {
                out.set(o, Some(unsafe { r.slice() }));
            }
            unsafe { raw_theta.slice() }.copy_from_slice(inputs.theta);
            induced_into(chain, &inputs, &constraints, Some(&joints), parallelism, out)
        }))
    });
    match result {
        Ok(Ok(())) => {}
        Ok(Err(e)) => return Err(to_py(e)),
        Err(_) => return Err(internal_error()),
    }
    let arrays: Vec<Py<PyArrayDyn<f64>>> = arrays.into_iter().map(freeze).collect();
    let sources = induced::sources(chain, &constraints);
    let labels = induced::source_labels(chain, &constraints);
    let names = chain.contact_names();
    let constraint_names: Vec<&str> = constraints.iter().map(|&c| names[c]).collect();
    Ok(PyInduced {
        arrays,
        sources: PyTuple::new(py, &labels)?.unbind(),
        joints: PyTuple::new(py, &joints)?.unbind(),
        constraints: PyTuple::new(py, &constraint_names)?.unbind(),
        source_list: sources,
        joint_list: joints,
        batch,
        theta: freeze(theta_copy),
        chain: Arc::clone(chain),
        dims,
    })
}

/// The result of `Chain.induced` for a batch: how each source loads each joint through the
/// accelerations it produces. Arrays are float64 with theta's batch shape `...` in front,
/// read-only; joint rows follow `joints` (J of them), sources follow `sources` (S), the
/// constrained contacts follow `constraints` (K).
///
/// theta_ddot (..., n): the angular accelerations, rad/s^2. joint_force (..., J, 2): the joint
/// force Phi_(k-1,k) at those accelerations (world frame, the force on body k-1 exerted by link
/// k, including the spanning muscles, as inverse dynamics' joint_force), N. constraint_force
/// (..., K, 2): the force of the world on each constrained contact's body at its point, N.
/// theta_ddot_contributions (..., n, S), joint_force_contributions (..., J, S, 2),
/// constraint_force_contributions (..., K, S, 2): each source's part; they sum over the source
/// axis to the totals.
///
/// `chain` is the chain the batch ran on. A result pickles: its arrays, its chain and its
/// constraints, rebuilt read-only and equal, its methods working.
#[pyclass(frozen, module = "jointload._jointload", name = "Induced")]
pub struct PyInduced {
    /// The outputs, in the order of [`INDUCED`].
    arrays: Vec<Py<PyArrayDyn<f64>>>,
    /// The source labels, in the order of the source axis.
    #[pyo3(get)]
    sources: Py<PyTuple>,
    /// The 1-based joint numbers of the joint rows.
    #[pyo3(get)]
    joints: Py<PyTuple>,
    /// The names of the constrained contacts, in the order of the constraint axis.
    #[pyo3(get)]
    constraints: Py<PyTuple>,
    source_list: Vec<Source>,
    joint_list: Vec<usize>,
    batch: Vec<usize>,
    /// A read-only copy of theta: the link frames of the joint forces.
    theta: Py<PyArrayDyn<f64>>,
    chain: Arc<Chain>,
    dims: Dims,
}

impl PyInduced {
    fn get(&self, o: Output) -> &Py<PyArrayDyn<f64>> {
        // Every output of INDUCED is held.
        &self.arrays[INDUCED.iter().position(|&x| x == o).unwrap_or(0)]
    }

    fn n_samples(&self) -> usize {
        self.batch.iter().product()
    }

    /// `forces` (the values of output `o`, N x J x per_joint x 2) resolved in link frames.
    fn in_link_frame<'py>(
        &self,
        py: Python<'py>,
        o: Output,
        per_joint: usize,
        on: &str,
        frame_angle: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let side: Side = parse_side(on)?;
        let joints = &self.joint_list;
        let angles = parse_frame_angle(py, frame_angle, joints.len(), "one angle per joint of `joints`")?;
        let len = self.n_samples() * o.per_sample(&self.dims);
        let forces = view(py, self.get(o), len, o.name())?;
        let out = resolve(
            py,
            &self.chain,
            Some(&self.theta),
            self.n_samples(),
            forces.as_slice()?,
            joints,
            per_joint,
            side,
            angles.as_deref(),
        )?;
        to_array(py, out, &o.shape(&self.batch, &self.dims))
    }
}

#[pymethods]
impl PyInduced {
    /// (..., n): the angular accelerations the loads, the muscle tensions and the applied joint
    /// torques produce with the constrained points held, rad/s^2.
    #[getter]
    fn theta_ddot(&self, py: Python<'_>) -> Py<PyArrayDyn<f64>> {
        self.get(Output::ThetaDdot).clone_ref(py)
    }

    /// (..., J, 2): the joint force at the induced accelerations, world frame, N.
    #[getter]
    fn joint_force(&self, py: Python<'_>) -> Py<PyArrayDyn<f64>> {
        self.get(Output::InducedJointForce).clone_ref(py)
    }

    /// (..., K, 2): the constraint forces, world frame, N.
    #[getter]
    fn constraint_force(&self, py: Python<'_>) -> Py<PyArrayDyn<f64>> {
        self.get(Output::ConstraintForce).clone_ref(py)
    }

    /// (..., n, S): each source's part of theta_ddot.
    #[getter]
    fn theta_ddot_contributions(&self, py: Python<'_>) -> Py<PyArrayDyn<f64>> {
        self.get(Output::ThetaDdotContributions).clone_ref(py)
    }

    /// (..., J, S, 2): each source's part of joint_force.
    #[getter]
    fn joint_force_contributions(&self, py: Python<'_>) -> Py<PyArrayDyn<f64>> {
        self.get(Output::JointForceContributions).clone_ref(py)
    }

    /// (..., K, S, 2): each source's part of constraint_force.
    #[getter]
    fn constraint_force_contributions(&self, py: Python<'_>) -> Py<PyArrayDyn<f64>> {
        self.get(Output::ConstraintForceContributions).clone_ref(py)
    }

    /// The batch shape (theta's leading shape).
    #[getter]
    fn batch_shape<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, &self.batch)
    }

    /// Number of links n.
    #[getter]
    fn n_links(&self) -> usize {
        self.chain.n_links()
    }

    /// The names of the bodies, the base first, then the links (joint k joins bodies k-1 and k).
    #[getter]
    fn body_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, self.chain.body_names())
    }

    /// The chain's joint names (joint k at index k - 1), as Chain.joint_names.
    #[getter]
    fn joint_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, self.chain.joint_names())
    }

    /// The joint forces resolved as (compression, shear) in a link frame: (..., J, 2), rows as
    /// `joints`. on= and frame_angle= as InverseDynamics.joint_force_in_link_frame, with
    /// frame_angle None, a scalar or one angle per joint of `joints` (rad).
    #[pyo3(signature = (on = None, frame_angle = None), text_signature = "($self, on='distal', frame_angle=None)")]
    fn joint_force_in_link_frame<'py>(
        &self,
        py: Python<'py>,
        on: Option<&Bound<'py, PyAny>>,
        frame_angle: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let on = &text_option(on, "on", "distal")?;
        self.in_link_frame(py, Output::InducedJointForce, 1, on, frame_angle)
    }

    /// Each source's part of the joint force resolved as (compression, shear) in a link frame:
    /// (..., J, S, 2); the parts sum over the source axis to joint_force_in_link_frame.
    #[pyo3(signature = (on = None, frame_angle = None), text_signature = "($self, on='distal', frame_angle=None)")]
    fn joint_force_contributions_in_link_frame<'py>(
        &self,
        py: Python<'py>,
        on: Option<&Bound<'py, PyAny>>,
        frame_angle: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let on = &text_option(on, "on", "distal")?;
        self.in_link_frame(py, Output::JointForceContributions, self.source_list.len(), on, frame_angle)
    }

    /// One joint's force split by source, one row per sample: a pandas DataFrame when pandas
    /// can be imported, else a numpy structured array with the same named fields.
    ///
    /// joint: a 1-based joint number or a link's name (the joint at its proximal end), one of
    /// `joints`. component: "force_x" / "force_y" (joint_force, world frame, the force on body
    /// k-1) or "compression" / "shear" (in a link frame, with on= and a scalar frame_angle=,
    /// as joint_force_in_link_frame). Columns: the labels of `sources`, then "total" (the
    /// joint force itself). N.
    #[pyo3(signature = (joint, component, *, on = None, frame_angle = None))]
    fn contributions_table<'py>(
        &self,
        py: Python<'py>,
        joint: &Bound<'py, PyAny>,
        component: &Bound<'py, PyAny>,
        on: Option<&Bound<'py, PyAny>>,
        frame_angle: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let component = Component::parse(&text(component, "component", false)?).map_err(to_py)?;
        let on = on.filter(|o| !o.is_none()).map(|o| text(o, "on", false)).transpose()?;
        let (side, angle) = table_frame(py, component, on.as_deref(), frame_angle)?;
        let k = joint_number(&self.chain, joint, "joint")?;
        let row = contribution_row(&self.joint_list, k).map_err(to_py)?;
        let big_n = self.n_samples();
        let read = |o: Output| view(py, self.get(o), big_n * o.per_sample(&self.dims), o.name());
        let theta = view(py, &self.theta, big_n * self.chain.n_links(), "theta")?;
        let parts = read(Output::JointForceContributions)?;
        let total = read(Output::InducedJointForce)?;
        let arrays = Arrays {
            theta: theta.as_slice()?,
            joints: &self.joint_list,
            sources: &self.source_list,
            contributions: parts.as_slice()?,
            total: Some(total.as_slice()?),
            totals: Totals::SelectedJoints,
        };
        let chain = &self.chain;
        tabulate(py, component, big_n, || induced::contributions_table(chain, component, &arrays, row, side, angle))
    }

    /// The chain the batch ran on.
    #[getter]
    fn chain(&self) -> PyChain {
        PyChain { inner: Arc::clone(&self.chain) }
    }

    /// Pickling: the arrays held and what they were computed with, rebuilt by `_from_state`.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let s = slf.get();
        let arrays: Vec<Py<PyArrayDyn<f64>>> = s.arrays.iter().map(|a| a.clone_ref(py)).collect();
        let state = (s.chain(), s.joint_list.clone(), s.constraints.clone_ref(py), s.theta.clone_ref(py), arrays)
            .into_pyobject(py)?;
        Ok((slf.get_type().getattr("_from_state")?, state))
    }

    /// The inverse of `__reduce__`: a result from its chain, the joints of its joint rows, the
    /// names of the constrained contacts, its copy of theta (..., n) and its arrays in the order
    /// theta_ddot, joint_force, constraint_force, theta_ddot_contributions,
    /// joint_force_contributions, constraint_force_contributions. Each array is checked
    /// against the shape the call would have given it.
    #[classmethod]
    fn _from_state(
        _cls: &Bound<'_, PyType>,
        chain: PyRef<'_, PyChain>,
        joints: &Bound<'_, PyAny>,
        constraints: &Bound<'_, PyAny>,
        theta: &Bound<'_, PyAny>,
        arrays: Vec<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let py = theta.py();
        let chain = Arc::clone(&chain.inner);
        let constraint_list = parse_constraints(&chain, Some(constraints))?;
        induced::check_constraints(&chain, &constraint_list).map_err(to_py)?;
        let joint_list = parse_joints(&chain, Some(joints), true)?.ok_or_else(internal_error)?;
        let theta_shape = match theta.cast::<numpy::PyUntypedArray>() {
            Ok(a) => a.shape().to_vec(),
            Err(_) => Vec::new(),
        };
        let batch = batch_of(&theta_shape, chain.n_links(), "theta")?;
        let theta = state_array(theta, "theta", &theta_shape)?;
        if arrays.len() != INDUCED.len() {
            return Err(invalid_option(
                "arrays",
                &format!("the {} arrays of an induced analysis", INDUCED.len()),
                format!("{} arrays", arrays.len()),
            ));
        }
        let dims = induced::dims(&chain, joint_list.len(), &constraint_list);
        let arrays = INDUCED
            .iter()
            .zip(&arrays)
            .map(|(o, a)| state_array(a, o.name(), &o.shape(&batch, &dims)))
            .collect::<PyResult<Vec<_>>>()?;
        let sources = induced::sources(&chain, &constraint_list);
        let labels = induced::source_labels(&chain, &constraint_list);
        let names = chain.contact_names();
        let constraint_names: Vec<&str> = constraint_list.iter().map(|&c| names[c]).collect();
        Ok(PyInduced {
            arrays,
            sources: PyTuple::new(py, &labels)?.unbind(),
            joints: PyTuple::new(py, &joint_list)?.unbind(),
            constraints: PyTuple::new(py, &constraint_names)?.unbind(),
            source_list: sources,
            joint_list,
            batch,
            theta,
            chain,
            dims,
        })
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let constraints: Vec<String> =
            self.constraints.bind(py).iter().map(|c| c.str().map(|s| s.to_string()).unwrap_or_default()).collect();
        format!(
            "Induced(batch_shape={}, n_links={}, {} sources at joints {}, constraints={:?})",
            fmt_shape(&self.batch),
            self.chain.n_links(),
            self.source_list.len(),
            fmt_shape(&self.joint_list),
            constraints
        )
    }
}
