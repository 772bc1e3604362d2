//! `jointload._jointload`: the Python extension module of jointload.
//!
//! It holds no physics. Each file binds one core module: [`model`] (the chain and its parts),
//! [`inputs`] (the per-sample inputs), [`options`] (thread counts, joints, formulations),
//! [`inverse_dynamics`] (batched inverse dynamics, its contributions and its result),
//! [`dynamics`] (mass matrix, moment arms, forward dynamics), [`induced`] (the induced
//! analysis and its result), [`results`] (what the per-source results share: link frames,
//! tables), [`error`] (exceptions and the
//! one exhaustive mapping from [`jointload::Error`]); [`arrays`] holds the conversions and all
//! the unsafe buffer code. Arguments are extracted and validated while
//! attached to the interpreter; the batch runs detached (`Python::detach`) on zero-copy views.
//! The public Python package `jointload` re-exports these names; `_jointload.pyi` is their
//! hand-kept stub, checked by `python -m mypy.stubtest jointload._jointload`.

use pyo3::prelude::*;

mod arrays;
mod dynamics;
mod error;
mod induced;
mod inputs;
mod inverse_dynamics;
mod model;
mod optimisation;
mod options;
mod out;
mod results;

/// Native core of jointload: closed-form joint torques and joint reaction forces of planar
/// n-link musculoskeletal chains (Biscarini 2021). Use the `jointload` package.
#[pymodule]
fn _jointload(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    // Long batches check for Ctrl-C between their parts.
    jointload::par::set_interrupt_check(error::interrupted);
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("JointloadError", py.get_type::<error::JointloadError>())?;
    m.add("ModelError", py.get_type::<error::ModelError>())?;
    m.add("ShapeError", py.get_type::<error::ShapeError>())?;
    m.add("InputError", py.get_type::<error::InputError>())?;
    m.add("MAX_THREADS", options::MAX_THREADS)?;
    m.add("OUTPUTS", pyo3::types::PyTuple::new(py, inverse_dynamics::output_names())?)?;
    m.add(
        "CONTRIBUTION_OUTPUTS",
        pyo3::types::PyTuple::new(py, jointload::outputs::CONTRIBUTIONS.iter().map(|o| o.name()))?,
    )?;
    // The core's output registry: name -> (per-sample axes, unit, description).
    let specs = pyo3::types::PyDict::new(py);
    for spec in jointload::outputs::REGISTRY {
        let axes: Vec<&str> = spec.axes.iter().map(|a| a.name()).collect();
        specs.set_item(spec.name, (pyo3::types::PyTuple::new(py, axes)?, spec.unit, spec.doc))?;
    }
    m.add("OUTPUT_SPECS", specs)?;
    model::register(m)?;
    m.add_class::<inverse_dynamics::PyInverseDynamics>()?;
    m.add_class::<dynamics::PyForwardDynamics>()?;
    m.add_class::<induced::PyInduced>()?;
    m.add_class::<optimisation::PyStaticOptimization>()?;
    m.add("STATUS", pyo3::types::PyTuple::new(py, jointload::optimisation::STATUS)?)?;
    Ok(())
}
