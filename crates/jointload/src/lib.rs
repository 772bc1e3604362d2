//! # jointload
//!
//! Closed-form joint torques and joint reaction forces of a planar chain of `n` rigid links
//! (any shape), driven by single-joint and multi-joint muscles and loaded by contact forces,
//! evaluated over batches of trajectory samples. The method is Biscarini, A. (2021),
//! *Non-Slender n-Link Chain Driven by Single-Joint and Multi-Joint Muscle Actuators:
//! Closed-Form Dynamic Equations and Joint Reaction Forces*, Appl. Sci. 11, 6860,
//! <https://doi.org/10.3390/app11156860>.
//!
//! ## Conventions
//!
//! * World frame: X horizontal, Y up, `k̂ = X̂ × Ŷ` out of the plane; angles and moments are
//!   counter-clockwise positive. Its origin is joint 1, `J_1`; with a base acceleration the
//!   frame translates with `J_1`, axes fixed.
//! * Bodies: 0 is the base ("link 0"), `1..=n` the links from the base outward. Joint `k`
//!   joins body `k − 1` and link `k` at `J_k`; **joint `k` is stored at index `k − 1`**.
//! * `θ_i` is the *absolute* angle of link `i` from the world X axis (not the relative joint
//!   angle). Link `i`'s frame has origin `J_i`, x axis `û_i = (cos θ_i, sin θ_i)` toward
//!   `J_{i+1}`, y axis `ŵ_i = k̂ × û_i`. Points on a link are given in its frame; points on the
//!   base in the world frame.
//! * Units: SI throughout (m, kg, kg·m², rad, N, N·m).
//! * Muscles are straight lines between two attachments on different bodies; the force on
//!   each attached body has the tension's magnitude and points toward the other attachment.
//! * Contacts carry a world-frame force, optionally a per-sample point and a free moment.
//! * A base acceleration `a_{J_1}` (beyond the paper, for moving hips in gait) is the same as
//!   replacing gravity `g` by `g − a_{J_1}` everywhere.
//!
//! ## Outputs and the equations they come from
//!
//! | output | shape | meaning | paper |
//! |---|---|---|---|
//! | `joint_torque` | N × n | τ_k required by the dynamics: the counter-clockwise moment about `J_k` that the actuators spanning joint k exert on links k..n | Eq. (23) distal, Eq. (24) proximal; Eq. (13) for τ_n |
//! | `joint_force` | N × n × 2 | Φ_{k−1,k}, force on body k−1 exerted by link k at `J_k`, world frame; includes the spanning muscles (bone-on-bone plus capsule/ligament force) | Eqs. (8)–(11): (9) distal, (10) proximal |
//! | `spanning_muscle_force` | N × n × 2 | F^M_{k−1,k}, resultant of the muscles spanning joint k on their distal ends | Eq. (12) |
//! | `intersegmental_force` | N × n × 2 | `joint_force − spanning_muscle_force`, the classical inverse-dynamics joint force | — |
//! | `muscle_torque` | N × n | τ_k produced by the given muscle tensions | Eq. (22) |
//! | `residual_torque` | N × n | `joint_torque − muscle_torque`: what ideal torque actuators (or missing muscles) must add | — |
//! | `force_residual` | N × 2 | E, residual of the whole-system force balance; zero when the base load is consistent | Eq. (4) |
//! | `com_acceleration` | N × n × 2 | a_{C_i}, relative to the (possibly translating) base frame | Eq. (5) |
//!
//! Signs: the joint force returned is the force **on the proximal body** k − 1; the force on
//! link k is its negative (Newton's third law). τ_k > 0 means the actuators turn the distal
//! links counter-clockwise.
//!
//! ## Formulations (the paper's two data sets)
//!
//! * [`Formulation::Distal`] (default), Eqs. (9) and (23): uses the loads on the links distal
//!   to each joint; the base load is never used.
//! * [`Formulation::Proximal`], Eqs. (10) and (24): the joint force uses only the base (its
//!   weight and contact force, e.g. a force plate) and the links proximal to the joint.
//!   Eq. (24) still uses every link's loads.
//!
//! The two agree exactly when the base load is the one the whole system's force balance
//! requires. For any base load, Eq. (10) − Eq. (9) = −E and Eq. (24) − Eq. (23) =
//! ((J_n − J_k) × E) · k̂, with E the `force_residual`.
//!
//! ## Layers
//!
//! Every algorithm is a composition of the same steps of the paper, written once in
//! [`stages`] (kinematics, body loads, muscle geometry, joint loads, the mass matrix), generic
//! over the number type of a [`lanes::Lane`]: `f64` for one sample, a SIMD vector for a block of
//! samples, the instruction set chosen at run time. [`mod@inverse_dynamics`] composes all of
//! them at the given θ̈; [`mod@contributions`] splits the loads by source; [`dynamics`] builds
//! the mass matrix, moment arms and forward dynamics on them; [`mod@induced`] splits the
//! accelerations, joint forces and constraint forces among the sources through the mass
//! matrix, so that a muscle loads the joints it does not span. Every output of every
//! algorithm is declared once in the [`outputs`] registry, and every batched algorithm runs on
//! one driver, [`par`] (chunks, threads, per-worker scratch, the first error). The [`paper`]
//! module holds literal, per-sample transcriptions of the numbered equations with the paper's
//! index ranges; it is slow (Θ(n³)) and serves as the reference the tests hold the stages to.
//! [`frames`] resolves joint forces into compression and shear.
//!
//! ## Example
//!
//! ```
//! use jointload::{Chain, ChainSpec, Contact, Formulation, Inputs, Link, Muscle, Options};
//!
//! // A two-link arm on a fixed shoulder with a biceps-like two-joint muscle and a hand load.
//! let chain = Chain::new(ChainSpec {
//!     links: vec![
//!         Link::new("upper_arm", 0.30, 2.0, [0.13, 0.0], 0.015),
//!         Link::new("forearm", 0.27, 1.5, [0.12, 0.005], 0.010),
//!     ],
//!     muscles: vec![Muscle::new("biceps", ("base", [0.0, 0.02]), ("forearm", [0.04, 0.01]))],
//!     contacts: vec![Contact::new("hand_load", "forearm", [0.27, 0.0])],
//!     ..Default::default()
//! })
//! .unwrap();
//!
//! // Two samples: angles, angular velocities and accelerations (N × n, row-major).
//! let theta = [0.1, 0.9, -0.2, 0.5];
//! let theta_dot = [0.5, 1.0, -0.3, 0.2];
//! let theta_ddot = [1.0, -2.0, 0.0, 3.0];
//! let muscle = [150.0, 120.0]; // N × M tensions
//! let load = [0.0, -20.0, 5.0, -20.0]; // N × C × 2 world-frame forces
//! let inputs = Inputs::new(&theta, &theta_dot, &theta_ddot).muscle_forces(&muscle).contact_forces(&load);
//!
//! let distal = chain.inverse_dynamics(&inputs, &Options::default()).unwrap();
//! let proximal = chain
//!     .inverse_dynamics(&inputs, &Options::with_formulation(Formulation::Proximal))
//!     .unwrap();
//! assert_eq!(distal.joint_torque.len(), 4);
//!
//! // The base load was left at zero, so the system is not in force balance: the two
//! // formulations differ by exactly the force residual E (Eq. 10 − Eq. 9 = −E).
//! for s in 0..2 {
//!     for k in 0..2 {
//!         for c in 0..2 {
//!             let diff = proximal.joint_force[(s * 2 + k) * 2 + c] - distal.joint_force[(s * 2 + k) * 2 + c];
//!             assert!((diff + distal.force_residual[s * 2 + c]).abs() < 1e-9);
//!         }
//!     }
//! }
//! // The muscle spans both joints, so it is in both joints' spanning force (Eq. 12).
//! assert!(distal.spanning_muscle_force[0] != 0.0 && distal.spanning_muscle_force[2] != 0.0);
//! ```

#![warn(missing_docs)]

pub mod contributions;
pub mod dynamics;
pub mod error;
pub mod frames;
pub mod induced;
pub mod inputs;
pub mod inverse_dynamics;
pub mod kernel;
pub mod lanes;
pub mod model;
pub mod optimisation;
pub mod outputs;
pub mod paper;
pub mod par;
pub mod stages;
pub mod table;

/// The README's Rust example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
struct ReadmeDoctests;

pub use contributions::{contributions, contributions_into, source_labels, sources, Contributions, Source};
pub use dynamics::{
    forward_dynamics, forward_dynamics_into, mass_matrix, mass_matrix_into, moment_arms, moment_arms_into, Coordinates,
};
pub use error::{Error, ErrorKind, Extent, Result};
pub use induced::{induced, induced_into, Induced};
pub use inputs::{Formulation, Inputs, Options, Parallelism, PointFrame, Uses};
pub use inverse_dynamics::{inverse_dynamics, inverse_dynamics_into, inverse_dynamics_scalar_into};
pub use model::{polar, Attachment, Base, BodyRef, Chain, ChainSpec, Contact, Link, Muscle, DEFAULT_GRAVITY};
pub use outputs::{Buffers, Output, Outputs, OutputsMut};
pub use table::{contributions_table, Component, Table};
