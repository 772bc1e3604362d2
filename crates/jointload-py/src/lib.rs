//! `jointload._jointload`: the Python extension module of jointload.
//!
//! It holds no physics. Each file binds one core module: [`model`] (the chain and its parts),
//! [`batch`] (batched inverse dynamics and its result), [`error`] (exceptions and the one
//! exhaustive mapping from [`jointload::Error`]). Arguments are extracted and validated while
//! attached to the interpreter; the batch runs detached (`Python::detach`) on zero-copy views.
//! The public Python package `jointload` re-exports these names; `_jointload.pyi` is their
//! hand-kept stub, checked by `python -m mypy.stubtest jointload._jointload`.

use pyo3::prelude::*;

mod batch;
mod error;
mod model;

/// Native core of jointload: closed-form joint torques and joint reaction forces of planar
/// n-link musculoskeletal chains (Biscarini 2021). Use the `jointload` package.
#[pymodule]
fn _jointload(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("JointloadError", py.get_type::<error::JointloadError>())?;
    m.add("ModelError", py.get_type::<error::ModelError>())?;
    m.add("ShapeError", py.get_type::<error::ShapeError>())?;
    m.add("InputError", py.get_type::<error::InputError>())?;
    m.add("MAX_THREADS", batch::MAX_THREADS)?;
    m.add("OUTPUTS", pyo3::types::PyTuple::new(py, batch::OUTPUT_NAMES)?)?;
    model::register(m)?;
    m.add_class::<batch::PyInverseDynamics>()?;
    Ok(())
}
