//! The per-sample inputs of the batched calls (bindings of [`jointload::inputs`]): each
//! converted to a float64 array, its shape checked against theta's batch shape, then read
//! through guards as the core's [`Inputs`].

use jointload::error::{fmt_shape, Extent};
use jointload::{Chain, Inputs, PointFrame};
use numpy::prelude::*;
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;

use crate::arrays::{as_f64_array, guard, slice};
use crate::error::shape;

/// The per-sample inputs as given by Python (None: not given).
#[derive(Default)]
pub(crate) struct Given<'a, 'py> {
    pub theta: Option<&'a Bound<'py, PyAny>>,
    pub theta_dot: Option<&'a Bound<'py, PyAny>>,
    pub theta_ddot: Option<&'a Bound<'py, PyAny>>,
    pub joint_torque: Option<&'a Bound<'py, PyAny>>,
    pub muscle_forces: Option<&'a Bound<'py, PyAny>>,
    pub contact_forces: Option<&'a Bound<'py, PyAny>>,
    pub contact_points: Option<&'a Bound<'py, PyAny>>,
    pub contact_moments: Option<&'a Bound<'py, PyAny>>,
    pub base_acceleration: Option<&'a Bound<'py, PyAny>>,
}

/// The inputs' names, in the order of [`Given`]'s fields.
const NAMES: [&str; 9] = [
    "theta",
    "theta_dot",
    "theta_ddot",
    "joint_torque",
    "muscle_forces",
    "contact_forces",
    "contact_points",
    "contact_moments",
    "base_acceleration",
];

/// The inputs in the order of [`Given`]'s fields: (name, per-sample shape, what that is).
fn specs(chain: &Chain) -> [(&'static str, Vec<usize>, String); 9] {
    let (n, m, c) = (chain.n_links(), chain.n_muscles(), chain.n_contacts());
    [
        (NAMES[0], vec![n], format!("{n} links")),
        (NAMES[1], vec![n], format!("{n} links")),
        (NAMES[2], vec![n], format!("{n} links")),
        (NAMES[3], vec![n], format!("{n} joints")),
        (NAMES[4], vec![m], format!("{m} muscles")),
        (NAMES[5], vec![c, 2], format!("{c} contacts x 2")),
        (NAMES[6], vec![c, 2], format!("{c} contacts x 2")),
        (NAMES[7], vec![c], format!("{c} contacts")),
        (NAMES[8], vec![2], "2 components".to_owned()),
    ]
}

/// The converted inputs: float64 arrays of checked shapes, and theta's batch shape.
pub(crate) struct Converted<'py> {
    pub batch: Vec<usize>,
    pub arrays: [Option<Bound<'py, PyArrayDyn<f64>>>; 9],
}

/// Convert every given input (theta first) and check its shape: theta `(..., n)`, every
/// other one theta's batch shape followed by its own per-sample shape.
pub(crate) fn convert<'py>(py: Python<'py>, chain: &Chain, given: &Given<'_, 'py>) -> PyResult<Converted<'py>> {
    let objects = [
        given.theta,
        given.theta_dot,
        given.theta_ddot,
        given.joint_torque,
        given.muscle_forces,
        given.contact_forces,
        given.contact_points,
        given.contact_moments,
        given.base_acceleration,
    ];
    let specs = specs(chain);
    let n = chain.n_links();
    let mut arrays: [Option<Bound<'py, PyArrayDyn<f64>>>; 9] = Default::default();
    let mut batch: Vec<usize> = Vec::new();
    for (i, (obj, (argument, tail, what))) in objects.iter().zip(&specs).enumerate() {
        // The kinematics an algorithm takes are converted even when None (and then rejected
        // by their shape); the optional inputs default to zero when None.
        let Some(obj) = obj.filter(|o| i < 3 || !o.is_none()) else { continue };
        let arr = as_f64_array(py, obj, argument)?;
        let got = arr.shape();
        if i == 0 {
            match got.split_last() {
                Some((&last, lead)) if last == n => batch = lead.to_vec(),
                _ => {
                    return Err(shape(
                        "theta",
                        Extent::Trailing(vec![n]),
                        Extent::Shape(got.to_vec()),
                        format!("any batch shape, then {n} links"),
                    ))
                }
            }
        } else if !(got.len() == batch.len() + tail.len()
            && got[..batch.len()] == batch[..]
            && got[batch.len()..] == tail[..])
        {
            let want: Vec<usize> = batch.iter().chain(tail).copied().collect();
            return Err(shape(
                argument,
                Extent::Shape(want),
                Extent::Shape(got.to_vec()),
                format!("theta's batch shape {}, then {what}", fmt_shape(&batch)),
            ));
        }
        arrays[i] = Some(arr);
    }
    Ok(Converted { batch, arrays })
}

/// Read guards of the converted inputs, so that their slices can cross `detach`.
pub(crate) struct Guards<'py>([Option<PyReadonlyArrayDyn<'py, f64>>; 9]);

impl<'py> Converted<'py> {
    /// Borrow every array for reading.
    pub fn guards(&self) -> PyResult<Guards<'py>> {
        let mut g: [Option<PyReadonlyArrayDyn<'py, f64>>; 9] = Default::default();
        for ((slot, a), name) in g.iter_mut().zip(&self.arrays).zip(NAMES) {
            *slot = a.as_ref().map(|a| guard(a, name)).transpose()?;
        }
        Ok(Guards(g))
    }
    /// Theta, if it was given.
    pub fn theta(&self) -> Option<&Bound<'py, PyArrayDyn<f64>>> {
        self.arrays[0].as_ref()
    }
}

impl Guards<'_> {
    /// The core's view of the inputs.
    pub fn inputs(&self, frame: PointFrame) -> PyResult<Inputs<'_>> {
        let s = |i: usize| self.0[i].as_ref().map(slice).transpose();
        Ok(Inputs {
            theta: s(0)?.unwrap_or_default(),
            theta_dot: s(1)?.unwrap_or_default(),
            theta_ddot: s(2)?,
            joint_torque: s(3)?,
            muscle_forces: s(4)?,
            contact_forces: s(5)?,
            contact_points: s(6)?,
            contact_point_frame: frame,
            contact_moments: s(7)?,
            base_acceleration: s(8)?,
        })
    }
}
