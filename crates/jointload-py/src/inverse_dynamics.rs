//! Bindings of [`jointload::inverse_dynamics`], [`jointload::contributions`] and
//! [`jointload::frames`]: `Chain.inverse_dynamics` and its result.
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

use jointload::error::fmt_shape;
use jointload::frames::Side;
use jointload::outputs::{Dims, CONTRIBUTIONS, COUNT, INVERSE_DYNAMICS};
use jointload::table::{contribution_row, contributions_table, Arrays, Component, Totals};
use jointload::{
    contributions_into, inverse_dynamics_into, source_labels, sources, Buffers, Chain, Formulation, Options, Output,
};
use numpy::prelude::*;
use numpy::{PyArrayDyn, PyReadonlyArrayDyn, PyReadwriteArrayDyn};
use pyo3::exceptions::{PyAttributeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple, PyType};

use crate::arrays::{freeze, internal_error, to_array, view, zeros, Raw};
use crate::error::{invalid_option, to_py};
use crate::inputs::{convert, Given};
use crate::model::{type_name, PyChain};
use crate::options::{
    joint_number, parse_formulation, parse_frame_angle, parse_joints, parse_point_frame, parse_side, parse_threads,
    text, text_option,
};
use crate::results::{resolve, state_array, table_frame, tabulate};

/// The names of the inverse-dynamics outputs, from the core's registry.
pub fn output_names() -> Vec<&'static str> {
    INVERSE_DYNAMICS.iter().map(|o| o.name()).collect()
}

/// How many outputs inverse dynamics has.
const ID: usize = INVERSE_DYNAMICS.len();

/// The position of an inverse-dynamics output in [`INVERSE_DYNAMICS`] (and in the flags of
/// `outputs=` and the arrays of `out=`).
fn id_position(o: Output) -> usize {
    INVERSE_DYNAMICS.iter().position(|&x| x == o).unwrap_or(ID)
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

/// `outputs=`: None (all of them), one name, or an iterable of names of [`output_names`]
/// (flags in the order of [`INVERSE_DYNAMICS`]).
fn parse_outputs(outputs: Option<&Bound<'_, PyAny>>) -> PyResult<[bool; ID]> {
    let Some(obj) = outputs.filter(|o| !o.is_none()) else { return Ok([true; ID]) };
    let mut selected = [false; ID];
    let names = output_names();
    let mut add = |item: &Bound<'_, PyAny>| -> PyResult<()> {
        let name = item.cast::<PyString>().map_err(|_| {
            PyTypeError::new_err(format!("outputs: expected output names (str), found {}", type_name(item)))
        })?;
        let name = name.to_cow()?;
        match names.iter().position(|&o| o == name) {
            Some(i) => selected[i] = true,
            None => {
                let known = names.iter().map(|o| format!("{o:?}")).collect::<Vec<_>>().join(", ");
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

/// Evaluate a batch: validate while attached, compute detached, wrap the outputs.
pub fn inverse_dynamics<'py>(
    py: Python<'py>,
    chain: &Arc<Chain>,
    a: &Arguments<'_, 'py>,
) -> PyResult<PyInverseDynamics> {
    let formulation = parse_formulation(a.formulation)?;
    let frame = parse_point_frame(a.contact_point_frame)?;
    let joints = parse_joints(chain, a.joints, a.contributions)?;
    let selected = parse_outputs(a.outputs)?;
    let given = crate::out::parse(a.out, &INVERSE_DYNAMICS, &selected)?;
    let parallelism = parse_threads(a.threads)?;

    let converted = convert(
        py,
        chain,
        &Given {
            theta: Some(a.theta),
            theta_dot: Some(a.theta_dot),
            theta_ddot: Some(a.theta_ddot),
            muscle_forces: a.muscle_forces,
            contact_forces: a.contact_forces,
            contact_points: a.contact_points,
            contact_moments: a.contact_moments,
            base_acceleration: a.base_acceleration,
            ..Default::default()
        },
    )?;
    let batch = converted.batch.clone();
    let theta = converted.theta().ok_or_else(internal_error)?.clone();
    let guards = converted.guards()?;
    let inputs = guards.inputs(frame)?;
    let options = Options { formulation, parallelism };
    let dims = match &joints {
        Some(js) => jointload::contributions::dims(chain, js.len()),
        None => Dims::of(chain),
    };

    // The outputs asked for, as zeroed numpy arrays the core writes into (no copy afterwards),
    // or the caller's out= arrays; indexed by the registry's outputs.
    let with = |o: Output| o.shape(&batch, &dims);
    let no_hint = || "; compute fewer outputs (outputs=) or split the batch".to_owned();
    let mut arrays: [Option<Bound<'py, PyArrayDyn<f64>>>; COUNT] = Default::default();
    let mut owned = [true; COUNT];
    // The caller's out= arrays, borrowed for writing until the core is done with them.
    let mut written: Vec<PyReadwriteArrayDyn<'py, f64>> = Vec::new();
    let mut claims = crate::out::Claims::new(&inputs, &[]);
    for (i, &output) in INVERSE_DYNAMICS.iter().enumerate() {
        if !selected[i] {
            continue;
        }
        let Some(array) = given[i].clone() else {
            arrays[output as usize] = Some(zeros(py, &with(output), output.name(), &no_hint)?);
            continue;
        };
        owned[output as usize] = false;
        written.push(claims.claim(&array, output, &batch, &dims)?);
        arrays[output as usize] = Some(array);
    }
    if let Some(js) = &joints {
        let nj = js.len();
        let hint = || {
            format!(
                "; contributions take samples x joints x sources values: select fewer joints (joints=, now {nj}) or split the batch"
            )
        };
        for o in CONTRIBUTIONS {
            arrays[o as usize] = Some(zeros(py, &with(o), o.name(), &hint)?);
        }
    }
    let mut raw: [Option<Raw>; COUNT] = Default::default();
    for (r, a) in raw.iter_mut().zip(&arrays) {
        *r = a.as_ref().map(Raw::of);
    }

    // The link frames of joint_force_in_link_frame and of the contributions; neither can be
    // asked for without joint_force or the contributions, so theta is not kept then. When the
    // only link-frame data is the caller's own out= joint_force, the result refers to the
    // theta the call read, as it refers to that array; otherwise it keeps a copy. The copy is
    // a numpy array like the outputs (large ones get huge pages: fewer page faults than a Vec).
    let jf = id_position(Output::JointForce);
    let needs_theta = selected[jf] || joints.is_some();
    let by_reference = needs_theta && given[jf].is_some() && joints.is_none();
    let snapshot = if needs_theta && !by_reference {
        Some(zeros(py, theta.shape(), "theta (the result's copy)", &no_hint)?)
    } else {
        None
    };
    let mut raw_snapshot = snapshot.as_ref().map(Raw::of);
    let result = py.detach(|| {
        let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            // SAFETY: each Raw is the data of a distinct array, created above or the caller's
            // out= array borrowed for writing (see `Raw`), held alive by `arrays`, and sharing
            // no memory with the inputs.
            let mut slices = raw.each_mut().map(|r| r.as_mut().map(|r| unsafe { r.slice() }));
            let mut totals = Buffers::new();
            for o in INVERSE_DYNAMICS {
                totals.set(o, slices[o as usize].take());
            }
            inverse_dynamics_into(chain, &inputs, &options, totals)?;
            if let Some(js) = &joints {
                let mut parts = Buffers::new();
                for o in CONTRIBUTIONS {
                    parts.set(o, slices[o as usize].take());
                }
                contributions_into(chain, &inputs, &options, Some(js), parts)?;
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
    let arrays = std::array::from_fn(|i| arrays[i].clone().map(|a| if owned[i] { freeze(a) } else { a.unbind() }));
    let angles = if by_reference { Some(theta.unbind()) } else { snapshot.map(freeze) };
    PyInverseDynamics::new(py, arrays, joints, batch, angles, Arc::clone(chain), formulation)
}

/// The outputs of `Chain.inverse_dynamics` for a batch, as float64 arrays with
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
///
/// `chain` is the chain the batch ran on. A result pickles (to a file, to and from dask
/// workers): its arrays and its chain, rebuilt read-only and equal, its methods working.
#[pyclass(frozen, module = "jointload._jointload", name = "InverseDynamics")]
pub struct PyInverseDynamics {
    /// The outputs held, indexed by the registry's [`Output`]: the totals asked for and, with
    /// contributions=True, the contributions; every other entry is None. Served as attributes
    /// by `__getattr__`, under their registry names.
    arrays: [Option<Py<PyArrayDyn<f64>>>; COUNT],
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
        arrays: [Option<Py<PyArrayDyn<f64>>>; COUNT],
        joints: Option<Vec<usize>>,
        batch: Vec<usize>,
        theta: Option<Py<PyArrayDyn<f64>>>,
        chain: Arc<Chain>,
        formulation: Formulation,
    ) -> PyResult<Self> {
        let n = chain.n_links();
        let (mut labels, mut joint_tuple, mut rows) = (None, None, None);
        if let Some(js) = joints {
            let names = source_labels(&chain);
            labels = Some(PyTuple::new(py, &names)?.unbind());
            joint_tuple = Some(PyTuple::new(py, &js)?.unbind());
            rows = Some((js, names.len()));
        }
        Ok(PyInverseDynamics {
            arrays,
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

    /// The array of an output, if held.
    fn get(&self, o: Output) -> Option<&Py<PyArrayDyn<f64>>> {
        self.arrays[o as usize].as_ref()
    }

    fn n_samples(&self) -> usize {
        self.batch.iter().product()
    }

    /// An output that `outputs=` may have left out, or an InputError saying so.
    fn computed<'a>(
        &self,
        output: Option<&'a Py<PyArrayDyn<f64>>>,
        name: &str,
        needed_by: &str,
    ) -> PyResult<&'a Py<PyArrayDyn<f64>>> {
        output.ok_or_else(|| {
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
        view(
            py,
            self.get(Output::JointForceContributions).ok_or_else(internal_error)?,
            len,
            "joint_force_contributions",
        )
    }

    /// Resolve `forces` (N x J x per_joint x 2) in link frames ([`crate::results::resolve`]).
    fn resolve(
        &self,
        py: Python<'_>,
        forces: &[f64],
        joints: &[usize],
        per_joint: usize,
        side: Side,
        angles: Option<&[f64]>,
    ) -> PyResult<Vec<f64>> {
        resolve(py, &self.chain, self.theta.as_ref(), self.n_samples(), forces, joints, per_joint, side, angles)
    }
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
        let names: Vec<&str> = INVERSE_DYNAMICS.iter().filter(|&&o| self.get(o).is_some()).map(|o| o.name()).collect();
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
    #[pyo3(signature = (on = None, frame_angle = None), text_signature = "($self, on='distal', frame_angle=None)")]
    fn joint_force_in_link_frame<'py>(
        &self,
        py: Python<'py>,
        on: Option<&Bound<'py, PyAny>>,
        frame_angle: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let on = &text_option(on, "on", "distal")?;
        let side = parse_side(on)?;
        let n = self.n_links;
        let angles = parse_frame_angle(py, frame_angle, n, "one angle per joint")?;
        let force = self.computed(self.get(Output::JointForce), "joint_force", "joint_force_in_link_frame")?;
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
    #[pyo3(signature = (on = None, frame_angle = None), text_signature = "($self, on='distal', frame_angle=None)")]
    fn joint_force_contributions_in_link_frame<'py>(
        &self,
        py: Python<'py>,
        on: Option<&Bound<'py, PyAny>>,
        frame_angle: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let on = &text_option(on, "on", "distal")?;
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
        component: &Bound<'py, PyAny>,
        on: Option<&Bound<'py, PyAny>>,
        frame_angle: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let component = Component::parse(&text(component, "component", false)?).map_err(to_py)?;
        let on = on.filter(|o| !o.is_none()).map(|o| text(o, "on", false)).transpose()?;
        let (side, angle) = table_frame(py, component, on.as_deref(), frame_angle)?;
        let (joints, _) = self.rows("contributions_table")?;
        let k = joint_number(&self.chain, joint, "joint")?;
        let row = contribution_row(joints, k).map_err(to_py)?;
        // The arrays the core reads the component from, as read-only views of their computed size.
        let big_n = self.n_samples();
        let dims = jointload::contributions::dims(&self.chain, joints.len());
        let read = |o: Output, a: &Py<PyArrayDyn<f64>>| view(py, a, big_n * o.per_sample(&dims), o.name());
        let theta = view(py, self.theta.as_ref().ok_or_else(internal_error)?, big_n * self.n_links, "theta")?;
        let (parts, total) = (component.contributions(), component.total());
        let parts = read(parts, self.get(parts).ok_or_else(internal_error)?)?;
        let total = self.get(total).map(|a| read(total, a)).transpose()?;
        let sources = sources(&self.chain);
        let arrays = Arrays {
            theta: theta.as_slice()?,
            joints,
            sources: &sources,
            contributions: parts.as_slice()?,
            total: total.as_ref().map(|t| t.as_slice()).transpose()?,
            totals: Totals::AllJoints,
        };
        let chain = &self.chain;
        tabulate(py, component, big_n, || contributions_table(chain, component, &arrays, row, side, angle))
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

    /// An output by its name in `jointload.OUTPUTS` or the contributions' names: the array,
    /// or None when the call did not compute it (what the documented properties return).
    fn _output<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
        self.__getattr__(py, name)
    }

    /// The outputs, by their names in `jointload.OUTPUTS` and the contributions' names: the
    /// array, or None when the call did not compute it.
    fn __getattr__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
        match Output::from_name(name) {
            Some(o) if INVERSE_DYNAMICS.contains(&o) || CONTRIBUTIONS.contains(&o) => {
                Ok(self.get(o).map(|a| a.clone_ref(py)))
            }
            _ => Err(PyAttributeError::new_err(format!("'InverseDynamics' object has no attribute {name:?}"))),
        }
    }

    fn __dir__(slf: &Bound<'_, Self>) -> PyResult<Vec<String>> {
        let mut names: Vec<String> = slf.get_type().dir()?.iter().map(|n| n.to_string()).collect();
        names.extend(INVERSE_DYNAMICS.iter().chain(&CONTRIBUTIONS).map(|o| o.name().to_owned()));
        names.sort();
        names.dedup();
        Ok(names)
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
        let arrays = PyDict::new(py);
        for o in INVERSE_DYNAMICS.iter().chain(&CONTRIBUTIONS) {
            if let Some(a) = s.get(*o) {
                arrays.set_item(o.name(), a.clone_ref(py))?;
            }
        }
        let joints = s.rows.as_ref().map(|(js, _)| js.clone());
        let theta = s.theta.as_ref().map(|t| t.clone_ref(py));
        let state = (s.chain(), s.formulation(), s.batch.clone(), joints, theta, arrays).into_pyobject(py)?;
        Ok((slf.get_type().getattr("_from_state")?, state))
    }

    /// The inverse of `__reduce__`: a result from its chain, formulation, batch shape, the
    /// joints of its contribution rows (None without contributions), its copy of theta (None
    /// when it keeps none) and its arrays by output name. Each array is checked against the
    /// shape the call would have given it.
    #[classmethod]
    fn _from_state(
        _cls: &Bound<'_, PyType>,
        chain: PyRef<'_, PyChain>,
        formulation: &str,
        batch: Vec<usize>,
        joints: Option<&Bound<'_, PyAny>>,
        theta: Option<&Bound<'_, PyAny>>,
        arrays: &Bound<'_, PyDict>,
    ) -> PyResult<Self> {
        let py = arrays.py();
        let chain = Arc::clone(&chain.inner);
        let formulation = parse_formulation(formulation)?;
        let joints = match joints.filter(|j| !j.is_none()) {
            Some(j) => parse_joints(&chain, Some(j), true)?,
            None => None,
        };
        let dims = match &joints {
            Some(js) => jointload::contributions::dims(&chain, js.len()),
            None => Dims::of(&chain),
        };
        let mut held: [Option<Py<PyArrayDyn<f64>>>; COUNT] = Default::default();
        for (key, value) in arrays.iter() {
            let name = key.cast::<PyString>().map_err(|_| {
                PyTypeError::new_err(format!("arrays: expected output names (str) as keys, found {}", type_name(&key)))
            })?;
            let name = name.to_cow()?;
            let output = Output::from_name(&name)
                .filter(|o| INVERSE_DYNAMICS.contains(o) || (joints.is_some() && CONTRIBUTIONS.contains(o)))
                .ok_or_else(|| {
                    invalid_option(
                        "arrays",
                        "keys among the outputs of inverse dynamics (the contributions only with joints)",
                        format!("{name:?}"),
                    )
                })?;
            let argument = format!("arrays[{:?}]", output.name());
            held[output as usize] = Some(state_array(&value, &argument, &output.shape(&batch, &dims))?);
        }
        if joints.is_some() {
            if let Some(o) = CONTRIBUTIONS.iter().find(|o| held[**o as usize].is_none()) {
                return Err(invalid_option(
                    "arrays",
                    "every contribution when joints is given",
                    format!("no {:?}", o.name()),
                ));
            }
        }
        let needs_theta = held[Output::JointForce as usize].is_some() || joints.is_some();
        let theta = match theta.filter(|t| !t.is_none()) {
            Some(t) => {
                let shape: Vec<usize> = batch.iter().copied().chain([chain.n_links()]).collect();
                Some(state_array(t, "theta", &shape)?)
            }
            None if needs_theta => {
                return Err(invalid_option(
                    "theta",
                    "the angles of the batch (joint_force and the contributions are resolved in link frames)",
                    "None",
                ))
            }
            None => None,
        };
        PyInverseDynamics::new(py, held, joints, batch, theta, chain, formulation)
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
