//! The mass matrix, moment arms and forward dynamics, composed from the same stages as
//! inverse dynamics.
//!
//! * **Mass matrix** ([`mass_matrix`]): kinematics (û_i and the centre-of-mass offsets
//!   r_i) → [`crate::stages::mass_matrix::assemble`]. In absolute angles,
//!   $T = \tfrac12\dot\theta^{\mathsf T}M\dot\theta$; in relative joint angles
//!   ($q_k = \theta_k - \theta_{k-1}$, θ = T q) $M_q = T^{\mathsf T}MT$, which is what a
//!   recursive-composite-rigid-body algorithm (Pinocchio's `crba`) returns for a chain of
//!   revolute joints about the plane's normal. O(n²) per sample.
//! * **Moment arms** ([`moment_arms`]): kinematics (û_i, J_i) →
//!   [`crate::stages::muscles::lines_of_action`]: $R_{km} = \partial\tau^M_k/\partial T_m$, Eq. (22)
//!   per unit tension, exactly 0 where muscle m does not span joint k.
//! * **Forward dynamics** ([`forward_dynamics`]): inverse dynamics at θ̈ = 0 (distal form:
//!   the joint torques it requires, $\tau^0$, and the muscles' torques $\tau^M$), then one
//!   O(n) solve with the mass matrix per sample, which is never formed (below). With the
//!   applied joint torques $\tau^a$ (ideal
//!   actuators, default 0), the accelerations are those for which the torque the dynamics
//!   requires equals what the actuators and the muscles provide,
//!   $\tau(\ddot\theta) = \tau^a + \tau^M$. Since $\tau(\ddot\theta) = \tau^0 + $ (the
//!   distal suffix sums of $M\ddot\theta$), in generalised forces $Q_k = x_k - x_{k+1}$ of
//!   $x = \tau^a + \tau^M - \tau^0$:
//!
//!   $$M\ddot\theta = Q,$$
//!
//!   so `inverse_dynamics(θ, θ̇, θ̈).residual_torque` equals $\tau^a$ at the θ̈ returned. The
//!   distal form is used because it does not depend on the base's load.
//!
//! ## The linear algebra, and why it is not faer's
//!
//! Forward dynamics never forms M. The mass matrix of a chain is a diagonal plus a rank-2
//! semiseparable matrix ($M_{kj} = \vec q_k\cdot\vec p_j$ below the diagonal), and so is its
//! Cholesky factor: [`crate::stages::mass_matrix::solve_chain`] factors and solves it in O(n)
//! per sample, written once over lanes, so that the batched path solves four samples at once,
//! one per SIMD lane. Forward dynamics therefore costs O(n) per sample, like inverse
//! dynamics; only the mass matrix as an output is O(n²), its size.
//!
//! The criterion bench `dynamics` (group `cholesky`) times three solves of the same systems,
//! one thread, 4096 samples, on the project's 2-CPU AMD EPYC (Zen 1, AVX2), ns per sample:
//!
//! | n | O(n) chain solve (lanes) | dense Cholesky (lanes) | faer `cholesky_in_place` + solve, per sample |
//! |---:|---:|---:|---:|
//! | 3 | 40 | 26 | 143 |
//! | 6 | 93 | 80 | 561 |
//! | 12 | 191 | 314 | 1175 |
//! | 24 | 314 | 1859 | 5049 |
//! | 48 | 822 | 10946 | 11961 |
//!
//! (The chain column includes copying each block's link directions and offsets into the
//! workspace.) A general dense library pays, per matrix, a fixed cost (views, dispatch on
//! size, scalar code for tiny sizes) that exceeds the whole factorisation for the n ≤ 12 of
//! musculoskeletal chains, and vectorises within one matrix rather than across samples; at
//! n = 48 its n³ work is what remains. The dense lane-wise factorisation
//! ([`crate::stages::mass_matrix::factor_and_solve`]) wins only at n ≤ 6 on the solve alone,
//! and not in the whole forward-dynamics kernel, where it also needs M assembled (measured
//! with both paths in the kernel: n = 6, 176–182 ns against 200–237 ns per sample); it is kept
//! as the reference the O(n) solve is tested against. faer is therefore a benchmark baseline
//! (a dev-dependency), not a dependency of the library.
//!
//! ## Singular models
//!
//! A link with no rotational inertia about its joint (inertia 0, centre of mass on the joint
//! and nothing distal) makes M singular in every posture: the mass matrix and forward
//! dynamics refuse such a chain with [`Error::SingularMassMatrix`](crate::Error::SingularMassMatrix) (a model error) before
//! computing anything. A chain of point masses can also be singular in particular postures;
//! forward dynamics reports the first such sample (its pivot falls below
//! [`PIVOT_TOLERANCE`](crate::stages::mass_matrix::PIVOT_TOLERANCE) of its diagonal entry).

use crate::error::{earliest, Result};
use crate::inputs::{samples_in, Inputs, Parallelism, Uses};
use crate::kernel::{run_block, BlockKernel};
use crate::lanes::{Isa, Lane, F};
use crate::model::Chain;
use crate::outputs::{Buffers, Dims, Output};
use crate::stages::kinematics::{directions, offsets};
use crate::stages::{body_loads, forward, mass_matrix as mm, muscles, Workspace};

/// Samples per work item on several threads.
const CHUNK: usize = 256;

/// The coordinates a mass matrix is expressed in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Coordinates {
    /// The absolute link angles θ_i (the paper's).
    #[default]
    Absolute,
    /// The relative joint angles q_k = θ_k − θ_{k−1} (q_1 = θ_1).
    Relative,
}

/// Run `kernel` over the batch into the one output `output`.
fn drive<K: BlockKernel<Scratch<F> = Workspace<F>>>(
    chain: &Chain,
    kernel: &K,
    big_n: usize,
    output: Output,
    algorithm: &str,
    parallelism: Parallelism,
    out: &mut [f64],
) -> Result<()> {
    let dims = kernel.dims();
    let out = Buffers::new().with(output, out);
    out.check(big_n, &dims, &[output], algorithm)?;
    let isa = Isa::detect();
    crate::par::run(
        big_n,
        CHUNK,
        parallelism,
        &dims,
        out,
        || Workspace::<F>::new(chain),
        |ws, a, b, o| run_block(kernel, isa, ws, a, b, o),
    )
}

struct MassMatrixKernel<'a> {
    chain: &'a Chain,
    theta: &'a [f64],
    mu: Vec<f64>,
    coordinates: Coordinates,
}

impl BlockKernel for MassMatrixKernel<'_> {
    type Scratch<L: Lane> = Workspace<L>;
    fn dims(&self) -> Dims {
        Dims::of(self.chain)
    }
    #[inline(always)]
    fn block<L: Lane>(
        &self,
        ws: &mut Workspace<L>,
        s0: usize,
        valid: usize,
        o0: usize,
        out: &mut Buffers<'_>,
    ) -> Result<()> {
        let ch = self.chain;
        let n = ch.n_links();
        ws.bad = L::load_rows(&mut ws.th[..n], self.theta, s0, valid, n, 0);
        directions(&ws.th[..n], &mut ws.u[1..=n]);
        offsets(&ws.u, ch.coms(), &mut ws.r, n);
        mm::assemble(ws, ch, &self.mu);
        if self.coordinates == Coordinates::Relative {
            mm::to_relative(&mut ws.mm, n);
        }
        if let Some(b) = out.get_mut(Output::MassMatrix) {
            let m = &ws.mm;
            L::store_rows(b, o0, valid, n * n, 0, n * n, |i| m[i]);
        }
        Ok(())
    }
}

/// The mass matrix of every sample (`N × n × n`, row-major) into `out`.
///
/// `theta`: `N × n` absolute link angles. A sample with a non-finite angle is NaN.
pub fn mass_matrix_into(
    chain: &Chain,
    theta: &[f64],
    coordinates: Coordinates,
    parallelism: Parallelism,
    out: &mut [f64],
) -> Result<()> {
    let big_n = samples_in(chain, theta)?;
    mm::check_model(chain)?;
    let kernel = MassMatrixKernel { chain, theta, mu: mm::suffix_masses(chain), coordinates };
    drive(chain, &kernel, big_n, Output::MassMatrix, "the mass matrix", parallelism, out)
}

/// [`mass_matrix_into`], returning the `N × n × n` matrices.
///
/// # Example
///
/// ```
/// use jointload::dynamics::{mass_matrix, Coordinates};
/// use jointload::{Chain, ChainSpec, Link, Parallelism};
/// // A rod turning about one end: M = I_C + m l_C².
/// let chain = Chain::new(ChainSpec { links: vec![Link::new("rod", 1.0, 2.0, [0.5, 0.0], 0.1)], ..Default::default() })
///     .unwrap();
/// let m = mass_matrix(&chain, &[0.3], Coordinates::Absolute, Parallelism::Sequential).unwrap();
/// assert!((m[0] - (0.1 + 2.0 * 0.25)).abs() < 1e-15);
/// ```
pub fn mass_matrix(
    chain: &Chain,
    theta: &[f64],
    coordinates: Coordinates,
    parallelism: Parallelism,
) -> Result<Vec<f64>> {
    let big_n = samples_in(chain, theta)?;
    let n = chain.n_links();
    let mut out = vec![0.0; big_n * n * n];
    mass_matrix_into(chain, theta, coordinates, parallelism, &mut out)?;
    Ok(out)
}

struct MomentArmsKernel<'a> {
    chain: &'a Chain,
    theta: &'a [f64],
}

impl BlockKernel for MomentArmsKernel<'_> {
    type Scratch<L: Lane> = Workspace<L>;
    fn dims(&self) -> Dims {
        Dims::of(self.chain)
    }
    #[inline(always)]
    fn block<L: Lane>(
        &self,
        ws: &mut Workspace<L>,
        s0: usize,
        valid: usize,
        o0: usize,
        out: &mut Buffers<'_>,
    ) -> Result<()> {
        let ch = self.chain;
        let (n, m) = (ch.n_links(), ch.n_muscles());
        ws.bad = L::load_rows(&mut ws.th[..n], self.theta, s0, valid, n, 0);
        body_loads::positions(ws, ch);
        let err = muscles::lines_of_action(ws, ch, s0, valid);
        if let Some(b) = out.get_mut(Output::MomentArms) {
            let ws = &*ws;
            // Joint by joint: no integer division per value.
            for k in 1..=n {
                L::store_rows(b, o0, valid, n * m, (k - 1) * m, m, |i| muscles::moment_arm(ws, ch, k, i));
            }
        }
        err
    }
}

/// The moment arms of every muscle about every joint (`N × n × M`, row-major) into `out`.
///
/// A muscle whose attachment points coincide in some sample has no line of action there:
/// [`Error::CoincidentAttachments`](crate::Error::CoincidentAttachments) for the first such sample (its moment arms are 0 in it).
pub fn moment_arms_into(chain: &Chain, theta: &[f64], parallelism: Parallelism, out: &mut [f64]) -> Result<()> {
    let big_n = samples_in(chain, theta)?;
    let kernel = MomentArmsKernel { chain, theta };
    drive(chain, &kernel, big_n, Output::MomentArms, "the moment arms", parallelism, out)
}

/// [`moment_arms_into`], returning the `N × n × M` moment arms.
pub fn moment_arms(chain: &Chain, theta: &[f64], parallelism: Parallelism) -> Result<Vec<f64>> {
    let big_n = samples_in(chain, theta)?;
    let mut out = vec![0.0; big_n * chain.n_links() * chain.n_muscles()];
    moment_arms_into(chain, theta, parallelism, &mut out)?;
    Ok(out)
}

struct ForwardKernel<'c, 'i> {
    chain: &'c Chain,
    inputs: Inputs<'i>,
    mu: Vec<f64>,
}

impl BlockKernel for ForwardKernel<'_, '_> {
    type Scratch<L: Lane> = Workspace<L>;
    fn dims(&self) -> Dims {
        Dims::of(self.chain)
    }
    #[inline(always)]
    fn block<L: Lane>(
        &self,
        ws: &mut Workspace<L>,
        s0: usize,
        valid: usize,
        o0: usize,
        out: &mut Buffers<'_>,
    ) -> Result<()> {
        let (ch, inp) = (self.chain, &self.inputs);
        let n = ch.n_links();
        // Inverse dynamics at θ̈ = 0, then M θ̈ = Q.
        let err = forward::loads_at_rest(ws, ch, inp, s0, valid);
        forward::unbalanced_torques(ws, n);
        forward::generalised_forces(&ws.tau[..n + 2], &mut ws.rhs[..n]);
        let err = earliest(err, mm::solve_chain(ws, ch, &self.mu, s0, valid));
        if let Some(b) = out.get_mut(Output::ThetaDdot) {
            let x = &ws.rhs;
            L::store_rows(b, o0, valid, n, 0, n, |k| x[k]);
        }
        err
    }
}

/// The angular accelerations θ̈ (`N × n`) that the loads, the muscle tensions and the
/// applied joint torques (`inputs.joint_torque`, default 0) produce, into `out`.
///
/// `inputs` is built with [`Inputs::state`] (no θ̈). Checks as inverse dynamics does (shapes,
/// tensions), and [`Error::SingularMassMatrix`](crate::Error::SingularMassMatrix) for a chain whose mass matrix is singular. A
/// sample with a non-finite input is NaN.
pub fn forward_dynamics_into(
    chain: &Chain,
    inputs: &Inputs<'_>,
    parallelism: Parallelism,
    out: &mut [f64],
) -> Result<()> {
    let big_n = inputs.validate_for(chain, &Uses::FORWARD_DYNAMICS)?;
    mm::check_model(chain)?;
    let kernel = ForwardKernel { chain, inputs: *inputs, mu: mm::suffix_masses(chain) };
    drive(chain, &kernel, big_n, Output::ThetaDdot, "forward dynamics", parallelism, out)
}

/// [`forward_dynamics_into`], returning θ̈ (`N × n`).
///
/// # Example
///
/// ```
/// use jointload::dynamics::forward_dynamics;
/// use jointload::{Chain, ChainSpec, Inputs, Link, Parallelism};
/// // A horizontal rod released from rest falls with θ̈ = −m g l_C / (I_C + m l_C²).
/// let chain = Chain::new(ChainSpec { links: vec![Link::new("rod", 1.0, 2.0, [0.5, 0.0], 0.1)], ..Default::default() })
///     .unwrap();
/// let a = forward_dynamics(&chain, &Inputs::state(&[0.0], &[0.0]), Parallelism::Sequential).unwrap();
/// assert!((a[0] + 2.0 * 9.81 * 0.5 / (0.1 + 2.0 * 0.25)).abs() < 1e-12);
/// ```
pub fn forward_dynamics(chain: &Chain, inputs: &Inputs<'_>, parallelism: Parallelism) -> Result<Vec<f64>> {
    let big_n = inputs.validate_for(chain, &Uses::FORWARD_DYNAMICS)?;
    let mut out = vec![0.0; big_n * chain.n_links()];
    forward_dynamics_into(chain, inputs, parallelism, &mut out)?;
    Ok(out)
}
