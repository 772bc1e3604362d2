//! Inverse dynamics: every stage at the given θ̈.
//!
//! kinematics and body loads ([`crate::stages::body_loads::links`]) → contacts → spanning muscles
//! (Eqs. 12, 22) → joint loads (Eqs. 9/10, 23/24), per block of samples, then the requested
//! outputs of the registry ([`crate::outputs::INVERSE_DYNAMICS`]) written from the staged
//! per-joint values. The cost is O(n + C + Σ muscle spans) per sample. The batched entry
//! points run the kernel on blocks of [`LANES`](crate::lanes::LANES) samples ([`F`] lanes, the instruction set
//! chosen at run time); [`inverse_dynamics_scalar_into`] runs the same stages one sample at a
//! time on `f64` lanes with the C library's sine and cosine, the reference the vectorised
//! path is tested against.
//!
//! Shapes and tensions are checked before anything is written. A sample with a NaN or an
//! infinity among its inputs gets NaN in every output and touches no other sample. A muscle
//! whose attachment points coincide in some sample is reported (the first such sample) after
//! the batch ran; the buffers then hold the whole batch, that muscle adding nothing where it
//! has no line of action.

use crate::error::Result;
use crate::inputs::{Formulation, Inputs, Options};
use crate::kernel::{run_block, run_lanes, BlockKernel};
use crate::lanes::{Isa, Lane, F};
use crate::model::Chain;
use crate::outputs::{Buffers, Dims, Output, Outputs, INVERSE_DYNAMICS};
use crate::stages::{body_loads, joint_loads, Workspace};

/// Samples per work item when running on several threads (a multiple of the SIMD block).
pub(crate) const CHUNK: usize = 512;

/// The scratch of the scalar kernel: one sample at a time.
pub type Scratch = Workspace<f64>;
/// The scratch of the vectorised kernel: blocks of [`LANES`](crate::lanes::LANES) samples.
pub type BlockScratch = Workspace<F>;

/// The inverse-dynamics kernel over a batch's inputs.
pub struct Kernel<'c, 'i> {
    chain: &'c Chain,
    inputs: Inputs<'i>,
    formulation: Formulation,
    n_samples: usize,
    isa: Isa,
}

impl<'c, 'i> Kernel<'c, 'i> {
    /// A kernel over a batch (its shapes and tensions are checked here), with the widest
    /// instruction set available.
    pub fn new(chain: &'c Chain, inputs: &Inputs<'i>, formulation: Formulation) -> Result<Self> {
        Self::with_isa(chain, inputs, formulation, Isa::detect())
    }

    /// A kernel with a given instruction set (one this CPU does not support falls back to
    /// the baseline); the batch's shapes and tensions are checked here.
    pub fn with_isa(chain: &'c Chain, inputs: &Inputs<'i>, formulation: Formulation, isa: Isa) -> Result<Self> {
        inputs.validate(chain)?;
        Ok(Self::prepared(chain, inputs, formulation, isa))
    }

    /// A kernel over inputs the caller has validated.
    pub(crate) fn prepared(chain: &'c Chain, inputs: &Inputs<'i>, formulation: Formulation, isa: Isa) -> Self {
        let n_samples = inputs.theta.len() / chain.n_links();
        Kernel { chain, inputs: *inputs, formulation, isa: isa.supported_or_baseline(), n_samples }
    }

    /// Evaluate samples `start..end` with the vectorised kernel; `out` holds exactly those
    /// samples, `ws` was made for this chain (both are checked).
    pub fn run(&self, ws: &mut BlockScratch, start: usize, end: usize, out: Buffers<'_>) -> Result<()> {
        self.check(ws.n_links(), start, end, &out)?;
        run_block(self, self.isa, ws, start, end, out)
    }

    /// [`Kernel::run`] one sample at a time on `f64` lanes (the C library's sine and cosine).
    pub fn run_scalar(&self, ws: &mut Scratch, start: usize, end: usize, out: Buffers<'_>) -> Result<()> {
        self.check(ws.n_links(), start, end, &out)?;
        run_lanes(self, ws, start, end, out)
    }

    fn check(&self, scratch_links: usize, start: usize, end: usize, out: &Buffers<'_>) -> Result<()> {
        let n = self.chain.n_links();
        crate::par::check_range(self.n_samples, start, end, scratch_links, n)?;
        out.check(end - start, &Dims::of(self.chain), &INVERSE_DYNAMICS, "inverse dynamics")
    }
}

impl BlockKernel for Kernel<'_, '_> {
    type Scratch<L: Lane> = Workspace<L>;
    fn dims(&self) -> Dims {
        Dims::of(self.chain)
    }

    /// Every stage for the block of samples `s0..s0 + valid`, then every requested output
    /// written from the staged per-joint values.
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
        // Validated inputs: inverse dynamics always has θ̈.
        let thdd = self.inputs.theta_ddot.unwrap_or_default();
        let err = body_loads::block::<L, false>(ws, ch, &self.inputs, Some(thdd), s0, valid);

        let total = joint_loads::joint_loads(ws, ch.lengths(), n, self.formulation);
        let (fm, tm, tau, phi, ac) = (&ws.fm[1..=n], &ws.tm[1..=n], &ws.tau[1..=n], &ws.phi[1..=n], &ws.ac[1..=n]);
        if let Some(b) = out.get_mut(Output::JointTorque) {
            L::store_rows(b, o0, valid, n, 0, n, |k| tau[k]);
        }
        if let Some(b) = out.get_mut(Output::MuscleTorque) {
            L::store_rows(b, o0, valid, n, 0, n, |k| tm[k]);
        }
        if let Some(b) = out.get_mut(Output::ResidualTorque) {
            L::store_rows(b, o0, valid, n, 0, n, |k| tau[k] - tm[k]);
        }
        if let Some(b) = out.get_mut(Output::JointForce) {
            L::store_rows2(b, o0, valid, n, |k| phi[k].add(fm[k]));
        }
        if let Some(b) = out.get_mut(Output::SpanningMuscleForce) {
            L::store_rows2(b, o0, valid, n, |k| fm[k]);
        }
        if let Some(b) = out.get_mut(Output::IntersegmentalForce) {
            L::store_rows2(b, o0, valid, n, |k| phi[k]);
        }
        if let Some(b) = out.get_mut(Output::ComAcceleration) {
            L::store_rows2(b, o0, valid, n, |k| ac[k]);
        }
        if let Some(b) = out.get_mut(Output::ForceResidual) {
            L::store_rows2(b, o0, valid, 1, |_| total.neg());
        }
        err
    }
}

thread_local! {
    /// The last block scratch this thread used, kept for the next call on a chain with the
    /// same number of links and muscles: a call on a small batch then allocates nothing for
    /// its scratch.
    static BLOCK_SCRATCH: std::cell::RefCell<Option<BlockScratch>> = const { std::cell::RefCell::new(None) };
}

/// A block scratch taken from this thread's spare (or new), given back when dropped.
pub(crate) struct ReusedScratch(BlockScratch);

impl ReusedScratch {
    pub(crate) fn take(chain: &Chain) -> Self {
        let spare = BLOCK_SCRATCH.try_with(|c| c.borrow_mut().take()).ok().flatten();
        let fits = spare.filter(|s| s.n_links() == chain.n_links() && s.line.len() == chain.n_muscles());
        ReusedScratch(fits.unwrap_or_else(|| BlockScratch::new(chain)))
    }
}

impl Drop for ReusedScratch {
    fn drop(&mut self) {
        let s = std::mem::replace(&mut self.0, BlockScratch::empty());
        // During thread teardown the slot may be gone: the scratch is then just freed.
        let _ = BLOCK_SCRATCH.try_with(|c| *c.borrow_mut() = Some(s));
    }
}

impl std::ops::Deref for ReusedScratch {
    type Target = BlockScratch;
    fn deref(&self) -> &BlockScratch {
        &self.0
    }
}

impl std::ops::DerefMut for ReusedScratch {
    fn deref_mut(&mut self) -> &mut BlockScratch {
        &mut self.0
    }
}

/// Evaluate every requested output for a batch, writing into caller-provided buffers.
///
/// Shapes and tensions are checked before anything is written. A muscle whose attachment
/// points coincide in some sample is reported (the first such sample) after the batch ran;
/// the buffers then hold the whole batch, that muscle adding nothing where it has no line of
/// action.
pub fn inverse_dynamics_into(chain: &Chain, inputs: &Inputs<'_>, options: &Options, out: Buffers<'_>) -> Result<()> {
    let big_n = inputs.validate(chain)?;
    let dims = Dims::of(chain);
    out.check(big_n, &dims, &INVERSE_DYNAMICS, "inverse dynamics")?;
    let kernel = Kernel::prepared(chain, inputs, options.formulation, Isa::detect());
    crate::par::run(
        big_n,
        CHUNK,
        options.parallelism,
        &dims,
        out,
        || ReusedScratch::take(chain),
        |ws, a, b, o| run_block(&kernel, kernel.isa, ws, a, b, o),
    )
}

/// [`inverse_dynamics_into`] with the scalar path: the same stages one sample at a time on
/// `f64` lanes, with the C library's sine and cosine. The reference the vectorised path is
/// tested against (they agree to a few units in the last place).
pub fn inverse_dynamics_scalar_into(
    chain: &Chain,
    inputs: &Inputs<'_>,
    options: &Options,
    out: Buffers<'_>,
) -> Result<()> {
    let big_n = inputs.validate(chain)?;
    let dims = Dims::of(chain);
    out.check(big_n, &dims, &INVERSE_DYNAMICS, "inverse dynamics")?;
    let kernel = Kernel::prepared(chain, inputs, options.formulation, Isa::Baseline);
    crate::par::run(
        big_n,
        CHUNK,
        options.parallelism,
        &dims,
        out,
        || Scratch::new(chain),
        |ws, a, b, o| run_lanes(&kernel, ws, a, b, o),
    )
}

/// Evaluate every inverse-dynamics output for a batch and return them.
///
/// # Example
///
/// ```
/// use jointload::{inverse_dynamics, Chain, ChainSpec, Inputs, Link, Options};
/// // One link hanging still: the joint carries its weight, the torque holds it level.
/// let chain = Chain::new(ChainSpec {
///     links: vec![Link::new("rod", 1.0, 2.0, [0.5, 0.0], 0.1)],
///     ..Default::default()
/// })
/// .unwrap();
/// let out = inverse_dynamics(&chain, &Inputs::new(&[0.0], &[0.0], &[0.0]), &Options::default()).unwrap();
/// // τ_1 = m g l_C = 2 · 9.81 · 0.5, counter-clockwise.
/// assert!((out.joint_torque[0] - 9.81).abs() < 1e-12);
/// // Φ_{0,1}: the rod pulls the base down with its weight.
/// assert!((out.joint_force[1] + 2.0 * 9.81).abs() < 1e-12);
/// ```
pub fn inverse_dynamics(chain: &Chain, inputs: &Inputs<'_>, options: &Options) -> Result<Outputs> {
    let big_n = inputs.validate(chain)?;
    let mut out = Outputs::zeros(big_n, chain.n_links());
    inverse_dynamics_into(chain, inputs, options, out.as_mut())?;
    Ok(out)
}

impl Chain {
    /// [`inverse_dynamics`] on this chain.
    pub fn inverse_dynamics(&self, inputs: &Inputs<'_>, options: &Options) -> Result<Outputs> {
        inverse_dynamics(self, inputs, options)
    }
}
