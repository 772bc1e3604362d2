//! Bindings of [`jointload::optimisation`]: `Chain.static_optimization` and its result.
//!
//! As for inverse dynamics: the inputs are converted and checked while attached, the outputs
//! are numpy arrays of their final shape (or the caller's `out=` arrays) that the core writes
//! while the interpreter is released; those made here are then made read-only. The arrays are not zeroed first (the core writes every value
//! of every sample), and the status names and integer iteration counts are made from the
//! core's codes when first read: the calling thread does no per-sample work that the threads
//! could have done or that a caller may not need.

use std::sync::Arc;

use jointload::error::{fmt_shape, Extent};
use jointload::optimisation::{static_optimization_into, MaxForces, Settings, Settled, STATUS};
use jointload::outputs::{Dims, STATIC_OPTIMIZATION};
use jointload::{Buffers, Chain, Output};
use numpy::prelude::*;
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

use crate::arrays::{as_f64_array, freeze, guard, internal_error, slice, uninitialised, Raw};
use crate::error::{invalid_option, shape, to_py};
use crate::inputs::{convert, Given};
use crate::options::{parse_joints, parse_point_frame, parse_threads};
use crate::results::{state_array, state_other};

/// The Python arguments of `Chain.static_optimization`, as received.
pub struct Arguments<'a, 'py> {
    pub theta: &'a Bound<'py, PyAny>,
    pub theta_dot: &'a Bound<'py, PyAny>,
    pub theta_ddot: &'a Bound<'py, PyAny>,
    pub contact_forces: Option<&'a Bound<'py, PyAny>>,
    pub contact_points: Option<&'a Bound<'py, PyAny>>,
    pub contact_point_frame: &'a str,
    pub contact_moments: Option<&'a Bound<'py, PyAny>>,
    pub base_acceleration: Option<&'a Bound<'py, PyAny>>,
    pub max_forces: Option<&'a Bound<'py, PyAny>>,
    pub exponent: f64,
    pub weights: Option<&'a Bound<'py, PyAny>>,
    pub reserves: Option<&'a Bound<'py, PyAny>>,
    pub moment_arms: Option<&'a Bound<'py, PyAny>>,
    pub joints: Option<&'a Bound<'py, PyAny>>,
    pub threads: Option<&'a Bound<'py, PyAny>>,
    pub out: Option<&'a Bound<'py, PyAny>>,
}

/// The outputs a caller may give in `out=` (the float64 ones; iterations and status are
/// integers and names, made from the core's codes).
const OUT: [Output; 5] =
    [Output::MuscleForces, Output::Activation, Output::ReserveTorque, Output::JointTorque, Output::Objective];

/// An optional float64 array argument, converted, with its shape.
fn optional<'py>(
    py: Python<'py>,
    obj: Option<&Bound<'py, PyAny>>,
    argument: &str,
) -> PyResult<Option<Bound<'py, PyArrayDyn<f64>>>> {
    obj.filter(|o| !o.is_none()).map(|o| as_f64_array(py, o, argument)).transpose()
}

/// `Chain.static_optimization`.
pub fn static_optimization<'py>(
    py: Python<'py>,
    chain: &Arc<Chain>,
    a: &Arguments<'_, 'py>,
) -> PyResult<PyStaticOptimization> {
    let frame = parse_point_frame(a.contact_point_frame)?;
    let parallelism = parse_threads(a.threads)?;
    let given = crate::out::parse(a.out, &OUT, &[true; OUT.len()])?;
    let joints = parse_joints(chain, a.joints, true)?.ok_or_else(internal_error)?;
    let converted = convert(
        py,
        chain,
        &Given {
            theta: Some(a.theta),
            theta_dot: Some(a.theta_dot),
            theta_ddot: Some(a.theta_ddot),
            contact_forces: a.contact_forces,
            contact_points: a.contact_points,
            contact_moments: a.contact_moments,
            base_acceleration: a.base_acceleration,
            ..Default::default()
        },
    )?;
    let batch = converted.batch.clone();
    let (n, m) = (chain.n_links(), chain.n_muscles());
    let with_batch = |tail: &[usize]| batch.iter().chain(tail).copied().collect::<Vec<usize>>();
    // max_forces: (M,) for every sample, or (..., M) per sample.
    let max_forces = optional(py, a.max_forces, "max_forces")?;
    let per_sample = match &max_forces {
        Some(f) if f.shape() == [m] => Some(false),
        Some(f) if f.shape() == with_batch(&[m]).as_slice() => Some(true),
        Some(f) => {
            return Err(shape(
                "max_forces",
                Extent::Shape(vec![m]),
                Extent::Shape(f.shape().to_vec()),
                format!("{m} muscles, or theta's batch shape {} then {m} muscles", fmt_shape(&batch)),
            ))
        }
        None => None,
    };
    let weights = optional(py, a.weights, "weights")?;
    if let Some(w) = &weights {
        if w.shape() != [m] {
            return Err(shape(
                "weights",
                Extent::Shape(vec![m]),
                Extent::Shape(w.shape().to_vec()),
                format!("{m} muscles"),
            ));
        }
    }
    // reserves: a scalar (every joint) or (n,).
    let reserves = optional(py, a.reserves, "reserves")?;
    let reserves: Option<Vec<f64>> = match &reserves {
        None => None,
        Some(r) => {
            let g = guard(r, "reserves")?;
            let v = slice(&g)?;
            match r.shape() {
                [] => Some(vec![v[0]; n]),
                [k] if *k == n => Some(v.to_vec()),
                sh => {
                    return Err(shape(
                        "reserves",
                        Extent::ScalarOrShape(vec![n]),
                        Extent::Shape(sh.to_vec()),
                        "one optimal torque per joint, N m",
                    ))
                }
            }
        }
    };
    let arms = optional(py, a.moment_arms, "moment_arms")?;
    if let Some(r) = &arms {
        let want = with_batch(&[n, m]);
        if r.shape() != want.as_slice() {
            return Err(shape(
                "moment_arms",
                Extent::Shape(want),
                Extent::Shape(r.shape().to_vec()),
                format!("theta's batch shape {}, then {n} joints x {m} muscles", fmt_shape(&batch)),
            ));
        }
    }
    let guards = converted.guards()?;
    let inputs = guards.inputs(frame)?;
    let max_guard = max_forces.as_ref().map(|a| guard(a, "max_forces")).transpose()?;
    let weight_guard = weights.as_ref().map(|a| guard(a, "weights")).transpose()?;
    let arm_guard = arms.as_ref().map(|a| guard(a, "moment_arms")).transpose()?;
    let max_slice = max_guard.as_ref().map(slice).transpose()?;
    let settings = Settings {
        exponent: a.exponent,
        weights: weight_guard.as_ref().map(slice).transpose()?,
        max_forces: match (max_slice, per_sample) {
            (Some(f), Some(true)) => MaxForces::PerSample(f),
            (Some(f), _) => MaxForces::PerMuscle(f),
            (None, _) => MaxForces::Model,
        },
        reserves: reserves.as_deref(),
        moment_arms: arm_guard.as_ref().map(slice).transpose()?,
        joints: Some(&joints),
        parallelism,
    };
    let dims = Dims::of(chain);
    let hint = || "; split the batch".to_owned();
    let samples: usize = batch.iter().product();
    // The core reads the inputs while it writes the outputs: no out= array may share their
    // memory (or another's).
    let mut claims = crate::out::Claims::new(
        &inputs,
        &[("max_forces", max_slice), ("weights", settings.weights), ("moment_arms", settings.moment_arms)],
    );
    let mut written = Vec::new();
    let mut owned = Vec::new();
    let mut arrays = Vec::with_capacity(STATIC_OPTIMIZATION.len());
    for &o in &STATIC_OPTIMIZATION {
        match OUT.iter().position(|&x| x == o).and_then(|i| given[i].clone()) {
            Some(array) => {
                written.push(claims.claim(&array, o, &batch, &dims)?);
                owned.push(false);
                arrays.push(array);
            }
            None if CODES.contains(&o) => {
                owned.push(true);
                arrays.push(code_buffer(py, samples, o.name(), &hint)?);
            }
            None => {
                owned.push(true);
                arrays.push(uninitialised(py, &o.shape(&batch, &dims), o.name(), &hint)?);
            }
        }
    }
    // A code buffer may be longer than the batch: the core gets its first `samples` values.
    let mut raw: Vec<Raw> = arrays
        .iter()
        .zip(&STATIC_OPTIMIZATION)
        .map(|(a, o)| {
            let r = Raw::of(a);
            if CODES.contains(o) {
                r.first(samples)
            } else {
                r
            }
        })
        .collect();
    let result = py.detach(|| {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let mut out = Buffers::new();
            for (&o, r) in STATIC_OPTIMIZATION.iter().zip(raw.iter_mut()) {
                // SAFETY: each Raw is the data of a distinct array, created above or the caller's
                // out= array borrowed for writing (see `Raw`), held alive by `arrays`, and
                // sharing no memory with the inputs.
                out.set(o, Some(unsafe { r.slice() }));
            }
            static_optimization_into(chain, &inputs, &settings, out)
        }))
    });
    let settled = match result {
        Ok(Ok(settled)) => settled,
        Ok(Err(e)) => return Err(to_py(e)),
        Err(_) => return Err(internal_error()),
    };
    drop(written);
    let code = |o: Output| arrays[STATIC_OPTIMIZATION.iter().position(|&x| x == o).unwrap_or(0)].clone().unbind();
    // The arrays made here become read-only; the caller's out= arrays stay as they were.
    let get = |o: Output| {
        let i = STATIC_OPTIMIZATION.iter().position(|&x| x == o).unwrap_or(0);
        if owned[i] {
            freeze(arrays[i].clone())
        } else {
            arrays[i].clone().unbind()
        }
    };
    Ok(PyStaticOptimization {
        muscle_forces: get(Output::MuscleForces),
        activation: get(Output::Activation),
        reserve_torque: get(Output::ReserveTorque),
        joint_torque: get(Output::JointTorque),
        objective: get(Output::Objective),
        iterations: Lazy::from_core(code(Output::Iterations), samples, &batch),
        status: Lazy::from_core(code(Output::Status), samples, &batch),
        joints: PyTuple::new(py, &joints)?.unbind(),
        settled: settled.counts().map(|(_, c)| c),
        batch,
    })
}

/// The outputs whose float64 codes the result keeps, to make its integer iterations and
/// status names from when first read.
const CODES: [Output; 2] = [Output::Iterations, Output::Status];

/// The code buffers of results that have gone, kept for the next call's codes. Memory fresh
/// from the system costs more to first write than the solver's work on it (0.1–1.6 ms per MB
/// on the benchmark machine: the writing threads' page faults), and the codes are otherwise
/// the only fresh memory a call with out= touches; a loop over trials reuses them. Taken and
/// given back only while attached to the interpreter, so a fork never finds the lock held.
static SPARE: std::sync::Mutex<Vec<Py<PyArrayDyn<f64>>>> = std::sync::Mutex::new(Vec::new());

/// The most bytes of code buffers kept, and the most buffers.
const SPARE_BYTES: usize = 256 << 20;
const SPARE_COUNT: usize = 8;

/// A 1-D float64 buffer of at least `len` values, whatever they are (the core writes the
/// first `len`): the shortest one kept that is long enough, or a new one.
fn code_buffer<'py>(
    py: Python<'py>,
    len: usize,
    what: &str,
    hint: &dyn Fn() -> String,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let taken = {
        let mut spare = SPARE.lock().unwrap_or_else(|e| e.into_inner());
        let fits = spare
            .iter()
            .enumerate()
            .filter(|(_, a)| a.bind(py).len() >= len)
            .min_by_key(|(_, a)| a.bind(py).len())
            .map(|(i, _)| i);
        fits.map(|i| spare.swap_remove(i))
    };
    match taken {
        Some(a) => Ok(a.into_bound(py)),
        None => uninitialised(py, &[len], what, hint),
    }
}

/// An array of the result made from the core's float64 codes (the first `len` values of a
/// code buffer, in the batch's shape) when first read, and kept; or given whole (a result
/// rebuilt from its pickle). The code buffer goes back to [`SPARE`] with the result.
struct Lazy {
    codes: Option<(Py<PyArrayDyn<f64>>, usize, Vec<usize>)>,
    made: PyOnceLock<Py<PyAny>>,
}

impl Lazy {
    fn from_core(codes: Py<PyArrayDyn<f64>>, len: usize, batch: &[usize]) -> Lazy {
        Lazy { codes: Some((codes, len, batch.to_vec())), made: PyOnceLock::new() }
    }

    fn given(py: Python<'_>, array: Py<PyAny>) -> Lazy {
        let made = PyOnceLock::new();
        let _ = made.set(py, array);
        Lazy { codes: None, made }
    }

    /// The array, made by `make` from the codes (a new float64 array of the batch's shape) on
    /// the first call.
    fn get<'py>(
        &self,
        py: Python<'py>,
        make: impl FnOnce(&Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let made = self.made.get_or_try_init(py, || {
            let (buffer, len, batch) = self.codes.as_ref().ok_or_else(internal_error)?;
            let codes = buffer
                .bind(py)
                .get_item(pyo3::types::PySlice::new(py, 0, *len as isize, 1))?
                .call_method1("reshape", (PyTuple::new(py, batch)?,))?;
            let array = make(&codes)?;
            array.getattr("flags")?.setattr("writeable", false)?;
            Ok::<_, PyErr>(array.unbind())
        })?;
        Ok(made.bind(py).clone())
    }
}

impl Drop for Lazy {
    fn drop(&mut self) {
        let Some((buffer, _, _)) = self.codes.take() else { return };
        // A result is dropped while attached (its deallocation, or a failed call).
        Python::attach(|py| {
            let bytes = |a: &Py<PyArrayDyn<f64>>| a.bind(py).len() * std::mem::size_of::<f64>();
            let mut spare = SPARE.lock().unwrap_or_else(|e| e.into_inner());
            let kept: usize = spare.iter().map(bytes).sum();
            if spare.len() < SPARE_COUNT && kept + bytes(&buffer) <= SPARE_BYTES {
                spare.push(buffer);
            }
        });
    }
}

/// The result of `Chain.static_optimization` for a batch, arrays with theta's batch shape
/// `...` in front (read-only, except those the caller gave with out=, which are the caller's
/// own arrays).
///
/// muscle_forces (..., M): the estimated tensions, N; activation (..., M): muscle_forces /
/// F_max; reserve_torque (..., n): the reserve actuators' torques, N m (0 where there is none
/// or the joint is not in `joints`); joint_torque (..., n): the torques the muscles meet
/// (inverse dynamics, distal form), N m; objective (...): the cost at the estimate;
/// iterations (...): solver iterations (int64); status (...): "optimal", "infeasible",
/// "max_iterations" or "non_finite_input" (jointload.STATUS). A sample that is not "optimal"
/// has NaN forces, activations, reserves and objective. settled: how many optimal samples
/// each of the solver's paths settled (a dict). A result pickles.
#[pyclass(frozen, module = "jointload._jointload", name = "StaticOptimization")]
pub struct PyStaticOptimization {
    /// (..., M): the estimated muscle tensions, N.
    #[pyo3(get)]
    muscle_forces: Py<PyArrayDyn<f64>>,
    /// (..., M): muscle_forces / F_max.
    #[pyo3(get)]
    activation: Py<PyArrayDyn<f64>>,
    /// (..., n): the reserve actuators' torques, N m.
    #[pyo3(get)]
    reserve_torque: Py<PyArrayDyn<f64>>,
    /// (..., n): the joint torques of inverse dynamics the muscles meet, N m.
    #[pyo3(get)]
    joint_torque: Py<PyArrayDyn<f64>>,
    /// (...): the cost at the estimate.
    #[pyo3(get)]
    objective: Py<PyArrayDyn<f64>>,
    iterations: Lazy,
    status: Lazy,
    /// The joints whose torques the muscles meet.
    #[pyo3(get)]
    joints: Py<PyTuple>,
    /// The counts of `Settled::counts`, in its order.
    settled: [usize; 6],
    batch: Vec<usize>,
}

#[pymethods]
impl PyStaticOptimization {
    /// (...): the solver's iterations for each sample (int64).
    #[getter]
    fn iterations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.iterations.get(py, |codes| codes.call_method1("astype", ("int64",)))
    }

    /// (...): the status of each sample, by name: "optimal", "infeasible", "max_iterations"
    /// or "non_finite_input" (see jointload.STATUS). Made from the solver's codes when first
    /// read.
    #[getter]
    fn status<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.status.get(py, |codes| {
            let names = crate::arrays::numpy(py)?.call_method1("array", (PyTuple::new(py, STATUS)?,))?;
            names.get_item(codes.call_method1("astype", ("int64",))?)
        })
    }

    /// How many of the optimal samples each of the solver's paths settled, a dict in this
    /// order: "four_sample_prediction" and "prediction" (p = 2: by the previous sample's set
    /// of muscles at their bounds, tried on four samples at once or on one), "newton"
    /// (Newton's method on the dual), "exact_active_set" (Newton's method ended by the exact
    /// solution of an ill-conditioned or degenerate active set), "linear_active_set" and
    /// "duality_gap" (p = 1: by the exact solution of a proximal step's active set, or by
    /// the closing of the duality gap). Every path ends at the same optimum to rounding; they
    /// differ in cost. The batch is worked in items of 256 samples, each started cold (its
    /// first sample by Newton's method), and the counts do not depend on the thread count.
    #[getter]
    fn settled<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, count) in Settled::default().counts().iter().map(|(n, _)| n).zip(self.settled) {
            d.set_item(name, count)?;
        }
        Ok(d)
    }

    /// The batch shape (theta's leading shape).
    #[getter]
    fn batch_shape<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, &self.batch)
    }

    /// Pickling: the arrays held, rebuilt by `_from_state`.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let s = slf.get();
        let state = (
            s.batch.clone(),
            s.joints.clone_ref(py),
            s.muscle_forces.clone_ref(py),
            s.activation.clone_ref(py),
            s.reserve_torque.clone_ref(py),
            s.joint_torque.clone_ref(py),
            s.objective.clone_ref(py),
            Self::iterations(s, py)?,
            Self::status(s, py)?,
            Self::settled(s, py)?,
        )
            .into_pyobject(py)?;
        Ok((slf.get_type().getattr("_from_state")?, state))
    }

    /// The inverse of `__reduce__`: a result from its batch shape, its joints and its arrays
    /// (muscle_forces and activation (..., M), reserve_torque and joint_torque (..., n),
    /// objective, iterations (int) and status (str) (...)), checked against one another, and
    /// the `settled` counts.
    #[classmethod]
    #[allow(clippy::too_many_arguments)] // one per array of the result
    fn _from_state(
        _cls: &Bound<'_, PyType>,
        batch: Vec<usize>,
        joints: Vec<usize>,
        muscle_forces: &Bound<'_, PyAny>,
        activation: &Bound<'_, PyAny>,
        reserve_torque: &Bound<'_, PyAny>,
        joint_torque: &Bound<'_, PyAny>,
        objective: &Bound<'_, PyAny>,
        iterations: &Bound<'_, PyAny>,
        status: &Bound<'_, PyAny>,
        settled: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let py = status.py();
        // The muscle and link counts are those of the arrays (the result keeps no chain).
        let trailing = |a: &Bound<'_, PyAny>| {
            a.cast::<numpy::PyUntypedArray>().ok().and_then(|a| a.shape().last().copied()).unwrap_or(0)
        };
        let with = |k: usize| batch.iter().copied().chain([k]).collect::<Vec<usize>>();
        let (m, n) = (with(trailing(muscle_forces)), with(trailing(joint_torque)));
        if joints.iter().any(|&k| k == 0 || k > trailing(joint_torque)) {
            return Err(invalid_option("joints", "joint numbers among those of joint_torque", format!("{joints:?}")));
        }
        Ok(PyStaticOptimization {
            muscle_forces: state_array(muscle_forces, "muscle_forces", &m)?,
            activation: state_array(activation, "activation", &m)?,
            reserve_torque: state_array(reserve_torque, "reserve_torque", &n)?,
            joint_torque: state_array(joint_torque, "joint_torque", &n)?,
            objective: state_array(objective, "objective", &batch)?,
            iterations: Lazy::given(py, state_other(iterations, "iterations", 'i', &batch)?),
            status: Lazy::given(py, state_other(status, "status", 'U', &batch)?),
            joints: PyTuple::new(py, &joints)?.unbind(),
            settled: settled_state(settled)?,
            batch,
        })
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let joints: Vec<usize> = self.joints.bind(py).extract().unwrap_or_default();
        format!("StaticOptimization(batch_shape={}, joints={})", fmt_shape(&self.batch), fmt_shape(&joints))
    }
}

/// The `settled` counts of a pickled result: a dict with exactly the names of
/// `Settled::counts`, each a non-negative int.
fn settled_state(obj: &Bound<'_, PyAny>) -> PyResult<[usize; 6]> {
    let names = Settled::default().counts().map(|(n, _)| n);
    let expected = || format!("a dict of non-negative ints with the keys {}", names.join(", "));
    let found = || obj.repr().map(|r| r.to_string()).unwrap_or_else(|_| "an object".into());
    let d = obj.cast::<PyDict>().map_err(|_| invalid_option("settled", &expected(), found()))?;
    if d.len() != names.len() {
        return Err(invalid_option("settled", &expected(), found()));
    }
    let mut counts = [0; 6];
    for (c, name) in counts.iter_mut().zip(names) {
        *c = d
            .get_item(name)?
            .and_then(|v| v.extract::<usize>().ok())
            .ok_or_else(|| invalid_option("settled", &expected(), found()))?;
    }
    Ok(counts)
}
