//! The options of the batched calls, parsed and checked: thread counts, joints, formulations,
//! frames. Each becomes the core's type; what a name means (a joint's name, a link's) is the
//! core's rule.

use jointload::frames::Side;
use jointload::{Chain, Formulation, Parallelism, PointFrame};
use numpy::prelude::*;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyString;

use jointload::error::Extent;

use crate::arrays::{as_f64_array, guard, slice};
use crate::error::{invalid_option, or_replace, passes_through, shape, to_py};
use crate::model::type_name;

/// Largest thread count accepted by `threads` (each count has its own pool of that size).
pub const MAX_THREADS: usize = 1024;

pub(crate) fn parse_threads(threads: Option<&Bound<'_, PyAny>>) -> PyResult<Parallelism> {
    let Some(t) = threads else { return Ok(Parallelism::AllCores) };
    if t.is_none() {
        return Ok(Parallelism::AllCores);
    }
    let expected = || format!("None or an integer in 1..={MAX_THREADS}");
    // bool is an int subclass in Python; threads=True is almost surely a mistake.
    if t.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyTypeError::new_err(format!("threads: expected None or an int, found {}", type_name(t))));
    }
    let k = match t.extract::<i64>() {
        Ok(k) => k,
        Err(e) if passes_through(&e) => return Err(e),
        Err(_) => match t.extract::<f64>() {
            // An integer too large for i64, or not an integer at all.
            Ok(_) if t.is_instance_of::<pyo3::types::PyInt>() => return Err(invalid_option("threads", &expected(), t)),
            Err(e) if passes_through(&e) => return Err(e),
            _ => return Err(PyTypeError::new_err(format!("threads: expected None or an int, found {}", type_name(t)))),
        },
    };
    match usize::try_from(k) {
        Ok(1) => Ok(Parallelism::Sequential),
        Ok(k) if (2..=MAX_THREADS).contains(&k) => Ok(Parallelism::Threads(k)),
        _ => Err(invalid_option("threads", &expected(), k)),
    }
}

/// A joint given as its 1-based number, or as a link's name: which joint a name means, and
/// which numbers are joints, is the core's rule ([`Chain::joint_index`], [`Chain::joint_number`]).
pub(crate) fn joint_number(chain: &Chain, obj: &Bound<'_, PyAny>, argument: &str) -> PyResult<usize> {
    if let Ok(s) = obj.cast::<PyString>() {
        return chain.joint_index(argument, &s.to_cow()?).map_err(to_py);
    }
    let not_a_joint = || {
        PyTypeError::new_err(format!(
            "{argument}: expected a joint number (int) or a link name (str), found {}",
            type_name(obj)
        ))
    };
    // bool is an int subclass in Python; joint=True is almost surely a mistake.
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(not_a_joint());
    }
    match obj.extract::<i64>() {
        Ok(k) => chain.joint_number(argument, k).map_err(to_py),
        Err(e) => Err(or_replace(e, not_a_joint)),
    }
}

/// `joints=`: which joints the contribution rows are computed for (Some iff contributions).
pub(crate) fn parse_joints(
    chain: &Chain,
    joints: Option<&Bound<'_, PyAny>>,
    contributions: bool,
) -> PyResult<Option<Vec<usize>>> {
    let given = joints.filter(|j| !j.is_none());
    if !contributions {
        return match given {
            None => Ok(None),
            Some(j) => Err(invalid_option(
                "joints",
                "None unless contributions=True (joints selects the rows of the contribution arrays)",
                j.repr().map(|r| r.to_string()).unwrap_or_else(|_| type_name(j)),
            )),
        };
    }
    let Some(obj) = given else { return Ok(Some((1..=chain.n_links()).collect())) };
    let iterable = match obj.try_iter() {
        Ok(_) => true,
        Err(e) if passes_through(&e) => return Err(e),
        Err(_) => false,
    };
    if obj.is_instance_of::<PyString>() || !iterable {
        return Ok(Some(vec![joint_number(chain, obj, "joints")?]));
    }
    let mut out = Vec::new();
    for item in obj.try_iter()? {
        out.push(joint_number(chain, &item?, "joints")?);
    }
    Ok(Some(out))
}

/// A str argument, else a TypeError naming it. A str that is not valid Unicode (an unpaired
/// surrogate) is a ModelError for a model's names (`model`), else an InputError.
pub(crate) fn text(obj: &Bound<'_, PyAny>, argument: &str, model: bool) -> PyResult<String> {
    let Ok(s) = obj.cast::<PyString>() else {
        return Err(PyTypeError::new_err(format!("{argument}: expected a str, found {}", type_name(obj))));
    };
    s.to_cow().map(|c| c.into_owned()).map_err(|e| {
        or_replace(e, || {
            let message = format!("{argument}: expected text (valid Unicode), found a str with an unpaired surrogate");
            if model {
                crate::error::ModelError::new_err(message)
            } else {
                crate::error::InputError::new_err(message)
            }
        })
    })
}

/// A str option: absent or None gives `default`.
pub(crate) fn text_option(obj: Option<&Bound<'_, PyAny>>, argument: &str, default: &str) -> PyResult<String> {
    match obj.filter(|o| !o.is_none()) {
        None => Ok(default.to_owned()),
        Some(o) => text(o, argument, false),
    }
}

/// A bool option: absent or None gives `default`; only True and False are booleans.
pub(crate) fn flag(obj: Option<&Bound<'_, PyAny>>, argument: &str, default: bool) -> PyResult<bool> {
    match obj.filter(|o| !o.is_none()) {
        None => Ok(default),
        // Python's bools and numpy's (numpy.bool_); not integers.
        Some(o) => o.extract::<bool>().map_err(|e| {
            or_replace(e, || {
                PyTypeError::new_err(format!("{argument}: expected True or False, found {}", type_name(o)))
            })
        }),
    }
}

/// A real-number option: absent or None gives `default`; a bool is not a number.
pub(crate) fn number_option(obj: Option<&Bound<'_, PyAny>>, argument: &str, default: f64) -> PyResult<f64> {
    match obj.filter(|o| !o.is_none()) {
        None => Ok(default),
        Some(o) => crate::model::extract_number(o, argument),
    }
}

/// `on=`: the body the joint force is resolved on.
pub(crate) fn parse_side(on: &str) -> PyResult<Side> {
    match on {
        "distal" => Ok(Side::Distal),
        "proximal" => Ok(Side::Proximal),
        other => Err(invalid_option("on", "\"distal\" or \"proximal\"", format!("{other:?}"))),
    }
}

/// `frame_angle=`: None, a scalar (every joint) or one angle per joint of `joints`.
pub(crate) fn parse_frame_angle(
    py: Python<'_>,
    frame_angle: Option<&Bound<'_, PyAny>>,
    nj: usize,
    per: &str,
) -> PyResult<Option<Vec<f64>>> {
    let Some(f) = frame_angle.filter(|f| !f.is_none()) else { return Ok(None) };
    let arr = as_f64_array(py, f, "frame_angle")?;
    let g = guard(&arr, "frame_angle")?;
    let values = slice(&g)?;
    match arr.shape() {
        [] => Ok(Some(vec![values[0]; nj])),
        [k] if *k == nj => Ok(Some(values.to_vec())),
        sh => Err(shape("frame_angle", Extent::ScalarOrShape(vec![nj]), Extent::Shape(sh.to_vec()), per)),
    }
}

/// `formulation=`.
pub(crate) fn parse_formulation(s: &str) -> PyResult<Formulation> {
    match s {
        "distal" => Ok(Formulation::Distal),
        "proximal" => Ok(Formulation::Proximal),
        other => Err(invalid_option("formulation", "\"distal\" or \"proximal\"", format!("{other:?}"))),
    }
}

/// `contact_point_frame=`.
pub(crate) fn parse_point_frame(s: &str) -> PyResult<PointFrame> {
    match s {
        "link" => Ok(PointFrame::Link),
        "world" => Ok(PointFrame::World),
        other => Err(invalid_option("contact_point_frame", "\"link\" or \"world\"", format!("{other:?}"))),
    }
}
