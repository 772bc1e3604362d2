//! What every batched algorithm is given: per-sample inputs as row-major views, and options.
//!
//! Arrays are flat, row-major slices over samples: `theta` holds `N × n` values (sample `s`,
//! link `i` at `s * n + i - 1`), `contact_forces` holds `N × C × 2`, and so on. Leading batch
//! dimensions (trials × time) are flattened by the caller. The number of samples `N` is
//! `theta.len() / n`.
//!
//! Each algorithm states which inputs it uses ([`Uses`]); [`Inputs::validate`] checks every
//! shape against the chain, that what the algorithm needs is there and that nothing it would
//! ignore was given, and every muscle tension's sign.

use crate::error::{Error, Extent, Result};
use crate::model::Chain;

/// The number of samples in `theta` (`N × n` absolute angles), checking that it holds a whole
/// number of them.
pub fn samples_in(chain: &Chain, theta: &[f64]) -> Result<usize> {
    let n = chain.n_links();
    if theta.len() % n != 0 {
        return Err(Error::shape(
            "theta",
            Extent::MultipleOf(n),
            Extent::Values(theta.len()),
            format!("samples x {n} links"),
        ));
    }
    Ok(theta.len() / n)
}

/// Which of the paper's two data sets the joint loads are computed from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Formulation {
    /// Eqs. (9) and (23): the loads on the links distal to each joint. The base load is
    /// never used.
    #[default]
    Distal,
    /// Eqs. (10) and (24): the base load (its weight and contact force) and the loads on the
    /// links proximal to each joint for the joint force; Eq. (24) also uses every link's loads.
    Proximal,
}

/// The frame in which per-sample contact points are given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum PointFrame {
    /// In the frame of the body the contact acts on (world frame for the base).
    #[default]
    Link,
    /// In the world frame (origin `J_1`).
    World,
}

/// How many threads a batch runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Parallelism {
    /// The calling thread only.
    Sequential,
    /// One thread per logical CPU the process may use.
    #[default]
    AllCores,
    /// This many threads (≥ 1), at most one per logical CPU the process may use.
    Threads(usize),
}

/// Evaluation options.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Options {
    /// Distal (default) or proximal data set.
    pub formulation: Formulation,
    /// Threads over chunks of samples.
    pub parallelism: Parallelism,
}

impl Options {
    /// Default options with the given formulation.
    pub fn with_formulation(formulation: Formulation) -> Self {
        Options { formulation, ..Default::default() }
    }
}

/// Per-sample inputs of a batch, as row-major views. Optional inputs default to zero
/// (contact points default to the model's).
#[derive(Debug, Clone, Copy)]
pub struct Inputs<'a> {
    /// `N × n` absolute link angles θ_i, rad.
    pub theta: &'a [f64],
    /// `N × n` angular velocities, rad/s.
    pub theta_dot: &'a [f64],
    /// `N × n` angular accelerations, rad/s² (inverse dynamics needs them; forward dynamics
    /// computes them).
    pub theta_ddot: Option<&'a [f64]>,
    /// `N × n` torques of ideal actuators at the joints, N·m (forward dynamics: the applied
    /// torque τ_k about `J_k` on links k..n, besides the muscles').
    pub joint_torque: Option<&'a [f64]>,
    /// `N × M` muscle tensions, N (≥ 0).
    pub muscle_forces: Option<&'a [f64]>,
    /// `N × C × 2` contact forces, world frame, N.
    pub contact_forces: Option<&'a [f64]>,
    /// `N × C × 2` contact application points, m, in `contact_point_frame`.
    pub contact_points: Option<&'a [f64]>,
    /// Frame of `contact_points`.
    pub contact_point_frame: PointFrame,
    /// `N × C` free moments (pure couples) of the contacts, N·m, counter-clockwise positive.
    pub contact_moments: Option<&'a [f64]>,
    /// `N × 2` world-frame acceleration of `J_1` (the base translates without rotating), m/s².
    pub base_acceleration: Option<&'a [f64]>,
}

impl<'a> Inputs<'a> {
    /// Kinematics only, for inverse dynamics; every load defaults to zero.
    pub fn new(theta: &'a [f64], theta_dot: &'a [f64], theta_ddot: &'a [f64]) -> Self {
        Inputs { theta_ddot: Some(theta_ddot), ..Self::state(theta, theta_dot) }
    }
    /// Positions and velocities only, for forward dynamics; every load and the joint torques
    /// default to zero.
    pub fn state(theta: &'a [f64], theta_dot: &'a [f64]) -> Self {
        Inputs {
            theta,
            theta_dot,
            theta_ddot: None,
            joint_torque: None,
            muscle_forces: None,
            contact_forces: None,
            contact_points: None,
            contact_point_frame: PointFrame::Link,
            contact_moments: None,
            base_acceleration: None,
        }
    }
    /// With ideal joint torques (`N × n`), for forward dynamics.
    pub fn joint_torque(mut self, v: &'a [f64]) -> Self {
        self.joint_torque = Some(v);
        self
    }
    /// With muscle tensions (`N × M`).
    pub fn muscle_forces(mut self, v: &'a [f64]) -> Self {
        self.muscle_forces = Some(v);
        self
    }
    /// With contact forces (`N × C × 2`).
    pub fn contact_forces(mut self, v: &'a [f64]) -> Self {
        self.contact_forces = Some(v);
        self
    }
    /// With per-sample contact points (`N × C × 2`) in the given frame.
    pub fn contact_points(mut self, v: &'a [f64], frame: PointFrame) -> Self {
        self.contact_points = Some(v);
        self.contact_point_frame = frame;
        self
    }
    /// With contact free moments (`N × C`).
    pub fn contact_moments(mut self, v: &'a [f64]) -> Self {
        self.contact_moments = Some(v);
        self
    }
    /// With a base acceleration (`N × 2`).
    pub fn base_acceleration(mut self, v: &'a [f64]) -> Self {
        self.base_acceleration = Some(v);
        self
    }

    /// Samples `a..b` of every input, as inputs of their own (the shapes must have been
    /// checked).
    pub fn window(&self, chain: &Chain, a: usize, b: usize) -> Inputs<'a> {
        let (n, m, c) = (chain.n_links(), chain.n_muscles(), chain.n_contacts());
        let cut = |v: &'a [f64], per: usize| &v[a * per..b * per];
        Inputs {
            theta: cut(self.theta, n),
            theta_dot: cut(self.theta_dot, n),
            theta_ddot: self.theta_ddot.map(|v| cut(v, n)),
            joint_torque: self.joint_torque.map(|v| cut(v, n)),
            muscle_forces: self.muscle_forces.map(|v| cut(v, m)),
            contact_forces: self.contact_forces.map(|v| cut(v, 2 * c)),
            contact_points: self.contact_points.map(|v| cut(v, 2 * c)),
            contact_point_frame: self.contact_point_frame,
            contact_moments: self.contact_moments.map(|v| cut(v, c)),
            base_acceleration: self.base_acceleration.map(|v| cut(v, 2)),
        }
    }

    /// Number of samples, checking that `theta` holds a whole number of them.
    pub fn n_samples(&self, chain: &Chain) -> Result<usize> {
        samples_in(chain, self.theta)
    }

    /// Check every shape against the chain, the inputs against what `uses` says the
    /// algorithm takes, and every tension's sign; return `N`.
    pub fn validate_for(&self, chain: &Chain, uses: &Uses) -> Result<usize> {
        let big_n = self.validate_shapes(chain)?;
        for (argument, given, usage) in
            [("theta_ddot", self.theta_ddot, uses.theta_ddot), ("joint_torque", self.joint_torque, uses.joint_torque)]
        {
            match (given, usage) {
                (None, Use::Required) => return Err(Error::MissingInput { argument, algorithm: uses.algorithm }),
                (Some(v), Use::Unused) => {
                    return Err(Error::UnusedInput {
                        argument,
                        algorithm: uses.algorithm,
                        found: format!("{} values", v.len()),
                    })
                }
                _ => {}
            }
        }
        Ok(big_n)
    }

    /// [`Inputs::validate_for`] inverse dynamics (θ̈ required, no joint torques).
    pub fn validate(&self, chain: &Chain) -> Result<usize> {
        self.validate_for(chain, &Uses::INVERSE_DYNAMICS)
    }

    fn validate_shapes(&self, chain: &Chain) -> Result<usize> {
        let n = chain.n_links();
        let big_n = self.n_samples(chain)?;
        let m = chain.n_muscles();
        let c = chain.n_contacts();
        // The description of what was expected is only written when something is wrong.
        let check = |argument: &str, v: Option<&[f64]>, per: usize, what: &dyn Fn() -> String| -> Result<()> {
            match v {
                Some(v) if v.len() != big_n * per => Err(Error::shape(
                    argument,
                    Extent::Values(big_n * per),
                    Extent::Values(v.len()),
                    format!("{big_n} samples x {}", what()),
                )),
                _ => Ok(()),
            }
        };
        let links = || format!("{n} links");
        check("theta_dot", Some(self.theta_dot), n, &links)?;
        check("theta_ddot", self.theta_ddot, n, &links)?;
        check("joint_torque", self.joint_torque, n, &|| format!("{n} joints"))?;
        check("muscle_forces", self.muscle_forces, m, &|| format!("{m} muscles"))?;
        check("contact_forces", self.contact_forces, 2 * c, &|| format!("{c} contacts x 2"))?;
        check("contact_points", self.contact_points, 2 * c, &|| format!("{c} contacts x 2"))?;
        check("contact_moments", self.contact_moments, c, &|| format!("{c} contacts"))?;
        check("base_acceleration", self.base_acceleration, 2, &|| "2".to_owned())?;
        if let Some(t) = self.muscle_forces {
            // A non-finite tension is not rejected: like any non-finite input, it makes its
            // sample NaN.
            if let Some(pos) = t.iter().position(|&x| x < 0.0 && x.is_finite()) {
                let muscle = pos % m;
                return Err(Error::NegativeTension {
                    sample: pos / m,
                    muscle,
                    name: chain.muscle_names()[muscle].to_owned(),
                    found: t[pos],
                });
            }
        }
        Ok(big_n)
    }
}

/// Whether an algorithm takes an optional input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Use {
    /// It must be given.
    Required,
    /// It may be given (zero by default).
    Optional,
    /// It must not be given: the algorithm would ignore it.
    Unused,
}

/// Which of the inputs that only some algorithms take an algorithm uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Uses {
    /// The algorithm's name, for error messages.
    pub algorithm: &'static str,
    /// θ̈.
    pub theta_ddot: Use,
    /// Ideal joint torques.
    pub joint_torque: Use,
}

impl Uses {
    /// Inverse dynamics: θ̈ given, the torques are computed.
    pub const INVERSE_DYNAMICS: Uses =
        Uses { algorithm: "inverse dynamics", theta_ddot: Use::Required, joint_torque: Use::Unused };
    /// Forward dynamics: torques given (zero by default), θ̈ computed.
    pub const FORWARD_DYNAMICS: Uses =
        Uses { algorithm: "forward dynamics", theta_ddot: Use::Unused, joint_torque: Use::Optional };
    /// The induced analysis: as forward dynamics.
    pub const INDUCED: Uses =
        Uses { algorithm: "the induced analysis", theta_ddot: Use::Unused, joint_torque: Use::Optional };
}
