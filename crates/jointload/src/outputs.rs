//! The output registry: every per-sample output of every algorithm, declared once.
//!
//! An output is a name, a list of per-sample axes (links, joints, muscles, sources, the two
//! components of a vector, …), a unit and a description. Everything else follows from the
//! declaration: its size per sample ([`Output::per_sample`]), its shape for any batch
//! ([`Output::shape`]), the buffer checks and the splitting of buffers into chunks of samples
//! in the parallel driver ([`Buffers`]), and, in the Python bindings, the result attributes,
//! `outputs=` / `out=` names and array shapes. Adding an output is one entry in [`REGISTRY`]
//! and a line in the kernel that computes it.
//!
//! Buffers are row-major over samples: sample `s` of an output with `p` values per sample is
//! `buf[s * p..(s + 1) * p]`, its axes in the order declared.

use crate::error::{Error, Extent, Result};
use crate::model::Chain;

/// A per-sample axis of an output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    /// One entry per link (`n`), proximal to distal.
    Link,
    /// One entry per joint (`n`); joint k at index k − 1.
    Joint,
    /// One entry per joint of a selection (`J`, e.g. the contribution rows).
    SelectedJoint,
    /// One entry per muscle (`M`), in model order.
    Muscle,
    /// One entry per source of joint load (`S`), in the order of the algorithm's sources.
    Source,
    /// One entry per constrained contact of an induced analysis (`K`), in the order given.
    Constraint,
    /// The two world-frame components of a vector, X then Y.
    Xy,
}

impl Axis {
    /// Its name, as labelled arrays name their dimensions: `link`, `joint`, `muscle`, …
    pub fn name(self) -> &'static str {
        match self {
            Axis::Link => "link",
            Axis::Joint => "joint",
            Axis::SelectedJoint => "joint",
            Axis::Muscle => "muscle",
            Axis::Source => "source",
            Axis::Constraint => "constraint",
            Axis::Xy => "xy",
        }
    }
}

/// The sizes the axes take for one call.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Dims {
    /// Links (and joints), n.
    pub links: usize,
    /// Muscles, M.
    pub muscles: usize,
    /// Selected joints, J.
    pub selected_joints: usize,
    /// Sources, S.
    pub sources: usize,
    /// Constrained contacts, K.
    pub constraints: usize,
}

impl Dims {
    /// The dimensions of a chain, with no joint selection and no sources.
    pub fn of(chain: &Chain) -> Dims {
        Dims { links: chain.n_links(), muscles: chain.n_muscles(), ..Default::default() }
    }
    /// The size of an axis.
    pub fn size(&self, axis: Axis) -> usize {
        match axis {
            Axis::Link | Axis::Joint => self.links,
            Axis::SelectedJoint => self.selected_joints,
            Axis::Muscle => self.muscles,
            Axis::Source => self.sources,
            Axis::Constraint => self.constraints,
            Axis::Xy => 2,
        }
    }
}

/// The declaration of one output.
#[derive(Debug)]
pub struct OutputSpec {
    /// The output.
    pub output: Output,
    /// Its name in Rust and Python (`joint_torque`).
    pub name: &'static str,
    /// Its per-sample axes, outermost first.
    pub axes: &'static [Axis],
    /// SI unit of its values.
    pub unit: &'static str,
    /// What it is, with the equation it comes from.
    pub doc: &'static str,
}

macro_rules! registry {
    ($($variant:ident $name:literal [$($axis:ident),*] $unit:literal $doc:literal;)*) => {
        /// Every output of every algorithm, in the order of [`REGISTRY`].
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum Output {
            $(#[doc = $doc] $variant,)*
        }
        /// The declarations, one per [`Output`], in its order.
        pub static REGISTRY: &[OutputSpec] = &[
            $(OutputSpec { output: Output::$variant, name: $name, axes: &[$(Axis::$axis),*], unit: $unit, doc: $doc },)*
        ];
    };
}

registry! {
    JointTorque "joint_torque" [Joint] "N·m"
        "τ_k required by the dynamics: the counter-clockwise moment about J_k that the actuators spanning joint k exert on links k..n (Eq. 23 distal, Eq. 24 proximal; Eq. 13 for τ_n).";
    JointForce "joint_force" [Joint, Xy] "N"
        "Φ_{k−1,k}: the force on body k−1 exerted by link k at J_k, world frame, including the spanning muscles (Eqs. 8–11: 9 distal, 10 proximal).";
    SpanningMuscleForce "spanning_muscle_force" [Joint, Xy] "N"
        "F^M_{k−1,k}: the resultant of the muscles spanning joint k on their distal ends (Eq. 12).";
    IntersegmentalForce "intersegmental_force" [Joint, Xy] "N"
        "joint_force − spanning_muscle_force: the classical inverse-dynamics joint force.";
    MuscleTorque "muscle_torque" [Joint] "N·m"
        "τ_k produced by the given muscle tensions (Eq. 22).";
    ResidualTorque "residual_torque" [Joint] "N·m"
        "joint_torque − muscle_torque: what ideal torque actuators (or missing muscles) must add.";
    ForceResidual "force_residual" [Xy] "N"
        "E: the residual of the whole-system force balance (Eq. 4); zero when the base load is consistent.";
    ComAcceleration "com_acceleration" [Link, Xy] "m/s²"
        "a_{C_i}: the centre-of-mass accelerations relative to the (possibly translating) base frame (Eq. 5).";
    JointTorqueContributions "joint_torque_contributions" [SelectedJoint, Source] "N·m"
        "Each source's part of joint_torque at the selected joints.";
    JointForceContributions "joint_force_contributions" [SelectedJoint, Source, Xy] "N"
        "Each source's part of joint_force at the selected joints (world frame).";
    MuscleTorqueContributions "muscle_torque_contributions" [SelectedJoint, Muscle] "N·m"
        "Each muscle's part of muscle_torque at the selected joints.";
    MassMatrix "mass_matrix" [Link, Link] "kg·m²"
        "M: the matrix of the kinetic energy ½ θ̇ᵀ M θ̇ (absolute angles), symmetric positive semi-definite (definite unless some motion moves no mass); in relative joint angles with `Coordinates::Relative`, Tᵀ M T. Its entries are the θ̈ coefficients of Eqs. 17–21.";
    MomentArms "moment_arms" [Joint, Muscle] "m"
        "R_km = ∂τ^M_k/∂T_m: the moment about J_k of a unit tension of muscle m (Eq. 22 per unit tension); exactly 0 where m does not span k.";
    ThetaDdot "theta_ddot" [Link] "rad/s²"
        "θ̈: the angular accelerations the loads and the applied joint torques produce.";
    ThetaDdotContributions "theta_ddot_contributions" [Link, Source] "rad/s²"
        "Each source's part of θ̈ in an induced analysis: θ̈_s = M⁻¹ Q_s, with the constraint forces it induces.";
    InducedJointForce "induced_joint_force" [SelectedJoint, Xy] "N"
        "Φ_{k−1,k} at the selected joints in an induced analysis (world frame, as joint_force): the joint force at the induced accelerations, with the constraint forces.";
    ConstraintForce "constraint_force" [Constraint, Xy] "N"
        "The force of the world on the body of each constrained contact, at its point, that holds the point fixed (world frame).";
    ConstraintForceContributions "constraint_force_contributions" [Constraint, Source, Xy] "N"
        "Each source's part of constraint_force.";
    MuscleForces "muscle_forces" [Muscle] "N"
        "The muscle tensions static optimisation estimates: the minimum of the activation cost that meets the joint torques within the muscles' bounds.";
    Activation "activation" [Muscle] "1"
        "muscle_forces / F_max: each muscle's activation (0 to 1).";
    ReserveTorque "reserve_torque" [Joint] "N·m"
        "The torque of each joint's reserve actuator in static optimisation (0 where there is none or the joint is not balanced).";
    Objective "objective" [] "1"
        "The value of the static-optimisation cost at the estimate: Σ w_m (F_m/F_max,m)^p + Σ (r_k/ρ_k)².";
    Iterations "iterations" [] "1"
        "The number of solver iterations static optimisation took for the sample.";
    Status "status" [] "1"
        "The static-optimisation status code of the sample: 0 optimal, 1 infeasible, 2 max_iterations, 3 a non-finite input (the order of `STATUS`).";
}

/// The outputs of an induced analysis: the totals, then the per-source parts.
pub const INDUCED: [Output; 6] = [
    Output::ThetaDdot,
    Output::InducedJointForce,
    Output::ConstraintForce,
    Output::ThetaDdotContributions,
    Output::JointForceContributions,
    Output::ConstraintForceContributions,
];

/// The outputs of static optimisation.
pub const STATIC_OPTIMIZATION: [Output; 7] = [
    Output::MuscleForces,
    Output::Activation,
    Output::ReserveTorque,
    Output::JointTorque,
    Output::Objective,
    Output::Iterations,
    Output::Status,
];

/// How many outputs there are.
pub const COUNT: usize = REGISTRY.len();

/// The outputs of inverse dynamics, in the order of [`Outputs`]' fields.
pub const INVERSE_DYNAMICS: [Output; 8] = [
    Output::JointTorque,
    Output::JointForce,
    Output::SpanningMuscleForce,
    Output::IntersegmentalForce,
    Output::MuscleTorque,
    Output::ResidualTorque,
    Output::ForceResidual,
    Output::ComAcceleration,
];

/// The outputs of the per-source contributions of inverse dynamics.
pub const CONTRIBUTIONS: [Output; 3] =
    [Output::JointTorqueContributions, Output::JointForceContributions, Output::MuscleTorqueContributions];

impl Output {
    /// Its declaration.
    pub fn spec(self) -> &'static OutputSpec {
        &REGISTRY[self as usize]
    }
    /// Its name.
    pub fn name(self) -> &'static str {
        self.spec().name
    }
    /// The output with this name.
    pub fn from_name(name: &str) -> Option<Output> {
        REGISTRY.iter().find(|s| s.name == name).map(|s| s.output)
    }
    /// Values per sample.
    pub fn per_sample(self, dims: &Dims) -> usize {
        self.spec().axes.iter().map(|&a| dims.size(a)).product()
    }
    /// Per-sample shape.
    pub fn tail(self, dims: &Dims) -> Vec<usize> {
        self.spec().axes.iter().map(|&a| dims.size(a)).collect()
    }
    /// Shape for a batch of shape `batch`.
    pub fn shape(self, batch: &[usize], dims: &Dims) -> Vec<usize> {
        batch.iter().copied().chain(self.tail(dims)).collect()
    }
    /// The layout of its per-sample axes, for messages: `samples x links x 2`.
    pub fn layout(self) -> String {
        let axis = |a: &Axis| match a {
            // n of each: joints are counted as the links they end.
            Axis::Link | Axis::Joint => "links",
            Axis::SelectedJoint => "joints",
            Axis::Muscle => "muscles",
            Axis::Source => "sources",
            Axis::Constraint => "constraints",
            Axis::Xy => "2",
        };
        std::iter::once("samples").chain(self.spec().axes.iter().map(axis)).collect::<Vec<_>>().join(" x ")
    }
}

/// Caller-provided output buffers, one optional slot per [`Output`]: only the outputs given
/// are written. An algorithm rejects a buffer for an output it does not produce.
#[derive(Debug, Default)]
pub struct Buffers<'a> {
    slots: [Option<&'a mut [f64]>; COUNT],
}

/// The inverse-dynamics name of [`Buffers`].
pub type OutputsMut<'a> = Buffers<'a>;

impl<'a> Buffers<'a> {
    /// No buffers.
    pub fn new() -> Self {
        Buffers::default()
    }
    /// With a buffer for `output`.
    pub fn with(mut self, output: Output, buffer: &'a mut [f64]) -> Self {
        self.slots[output as usize] = Some(buffer);
        self
    }
    /// Set (or clear) the buffer of `output`.
    pub fn set(&mut self, output: Output, buffer: Option<&'a mut [f64]>) {
        self.slots[output as usize] = buffer;
    }
    /// The buffer of `output`, if given.
    #[inline(always)]
    pub fn get_mut(&mut self, output: Output) -> Option<&mut [f64]> {
        self.slots[output as usize].as_deref_mut()
    }
    /// Take the buffer of `output` out, if given.
    pub fn take(&mut self, output: Output) -> Option<&'a mut [f64]> {
        self.slots[output as usize].take()
    }
    /// Whether a buffer is given for `output`.
    pub fn has(&self, output: Output) -> bool {
        self.slots[output as usize].is_some()
    }

    /// Check that only outputs of `produced` have buffers and that each holds `big_n`
    /// samples.
    pub(crate) fn check(&self, big_n: usize, dims: &Dims, produced: &[Output], algorithm: &str) -> Result<()> {
        for spec in REGISTRY {
            let Some(b) = &self.slots[spec.output as usize] else { continue };
            if !produced.contains(&spec.output) {
                return Err(Error::InvalidOption {
                    argument: spec.name.into(),
                    expected: format!(
                        "an output of {algorithm} ({})",
                        produced.iter().map(|o| o.name()).collect::<Vec<_>>().join(", ")
                    ),
                    found: "a buffer for it".into(),
                });
            }
            let len = big_n * spec.output.per_sample(dims);
            if b.len() != len {
                return Err(Error::shape(
                    spec.name,
                    Extent::Values(len),
                    Extent::Values(b.len()),
                    spec.output.layout(),
                ));
            }
        }
        Ok(())
    }

    /// Split off the first `samples` samples of every buffer.
    pub(crate) fn split_front(self, samples: usize, dims: &Dims) -> (Self, Self) {
        let mut front = Buffers::default();
        let mut back = Buffers::default();
        for (i, slot) in self.slots.into_iter().enumerate() {
            if let Some(b) = slot {
                let (x, y) = b.split_at_mut(samples * REGISTRY[i].output.per_sample(dims));
                front.slots[i] = Some(x);
                back.slots[i] = Some(y);
            }
        }
        (front, back)
    }

    /// Whether every output value of the local samples `o..o + count` is finite: one pass over
    /// their (contiguous) rows of each buffer, testing the exponent bits (all ones for an
    /// infinity or a NaN) with integer operations the compiler vectorises.
    #[inline]
    pub(crate) fn samples_finite(&self, o: usize, count: usize, dims: &Dims) -> bool {
        const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
        self.slots.iter().enumerate().all(|(i, slot)| match slot {
            Some(b) => {
                let p = REGISTRY[i].output.per_sample(dims);
                let rows = &b[o * p..(o + count) * p];
                let mut any = 0u64;
                for &x in rows {
                    any |= u64::from(x.to_bits() & EXPONENT == EXPONENT);
                }
                any == 0
            }
            None => true,
        })
    }

    /// Set every output of local sample `o` to NaN.
    pub(crate) fn fill_nan(&mut self, o: usize, dims: &Dims) {
        for (i, slot) in self.slots.iter_mut().enumerate() {
            if let Some(b) = slot {
                let p = REGISTRY[i].output.per_sample(dims);
                b[o * p..(o + 1) * p].fill(f64::NAN);
            }
        }
    }
}

/// Owned outputs of an inverse-dynamics batch (every output of [`INVERSE_DYNAMICS`]),
/// row-major over samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Outputs {
    /// Number of samples N.
    pub n_samples: usize,
    /// Number of links n.
    pub n_links: usize,
    /// `N × n`: τ_k required by the dynamics, Eq. (23) (distal) or (24) (proximal).
    pub joint_torque: Vec<f64>,
    /// `N × n × 2`: Φ_{k-1,k}, world frame, Eq. (9) (distal) or (10) (proximal).
    pub joint_force: Vec<f64>,
    /// `N × n × 2`: F^M_{k-1,k}, Eq. (12).
    pub spanning_muscle_force: Vec<f64>,
    /// `N × n × 2`: joint_force − spanning_muscle_force.
    pub intersegmental_force: Vec<f64>,
    /// `N × n`: τ_k of the given muscle tensions, Eq. (22).
    pub muscle_torque: Vec<f64>,
    /// `N × n`: joint_torque − muscle_torque.
    pub residual_torque: Vec<f64>,
    /// `N × 2`: E, residual of Eq. (4).
    pub force_residual: Vec<f64>,
    /// `N × n × 2`: a_{C_i}, Eq. (5).
    pub com_acceleration: Vec<f64>,
}

impl Outputs {
    /// Zeroed outputs for `n_samples` samples of an `n_links` chain.
    pub fn zeros(n_samples: usize, n_links: usize) -> Self {
        let dims = Dims { links: n_links, ..Default::default() };
        let z = |o: Output| vec![0.0; n_samples * o.per_sample(&dims)];
        Outputs {
            n_samples,
            n_links,
            joint_torque: z(Output::JointTorque),
            joint_force: z(Output::JointForce),
            spanning_muscle_force: z(Output::SpanningMuscleForce),
            intersegmental_force: z(Output::IntersegmentalForce),
            muscle_torque: z(Output::MuscleTorque),
            residual_torque: z(Output::ResidualTorque),
            force_residual: z(Output::ForceResidual),
            com_acceleration: z(Output::ComAcceleration),
        }
    }

    /// Every buffer, as caller-provided outputs.
    pub fn as_mut(&mut self) -> Buffers<'_> {
        Buffers::new()
            .with(Output::JointTorque, &mut self.joint_torque)
            .with(Output::JointForce, &mut self.joint_force)
            .with(Output::SpanningMuscleForce, &mut self.spanning_muscle_force)
            .with(Output::IntersegmentalForce, &mut self.intersegmental_force)
            .with(Output::MuscleTorque, &mut self.muscle_torque)
            .with(Output::ResidualTorque, &mut self.residual_torque)
            .with(Output::ForceResidual, &mut self.force_residual)
            .with(Output::ComAcceleration, &mut self.com_acceleration)
    }
}
