//! Batched inputs, options and outputs, and the batched evaluation itself.
//!
//! Arrays are flat, row-major slices over samples: `theta` holds `N × n` values (sample `s`,
//! link `i` at `s * n + i - 1`), `contact_forces` holds `N × C × 2`, and so on. Leading batch
//! dimensions (trials × time) are flattened by the caller. The number of samples `N` is
//! `theta.len() / n`.
//!
//! The evaluation checks every shape and every muscle tension first, then runs the per-sample
//! kernel of [`crate::engine`] over chunks of samples, optionally on several threads, with one
//! scratch buffer per worker and no allocation per sample. A NaN or infinity in one sample's
//! kinematics or loads makes that sample's outputs NaN and touches no other sample.

use rayon::prelude::*;

use crate::engine::{Kernel, Scratch};
use crate::error::{Error, Result};
use crate::model::Chain;
use crate::simd::{BlockKernel, BlockScratch, Isa};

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
    /// Rayon's global pool (all cores unless `RAYON_NUM_THREADS` says otherwise).
    #[default]
    AllCores,
    /// A pool of exactly this many threads (≥ 1).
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
    /// `N × n` angular accelerations, rad/s².
    pub theta_ddot: &'a [f64],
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
    /// Kinematics only; every load defaults to zero.
    pub fn new(theta: &'a [f64], theta_dot: &'a [f64], theta_ddot: &'a [f64]) -> Self {
        Inputs {
            theta,
            theta_dot,
            theta_ddot,
            muscle_forces: None,
            contact_forces: None,
            contact_points: None,
            contact_point_frame: PointFrame::Link,
            contact_moments: None,
            base_acceleration: None,
        }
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

    /// Number of samples, checking that `theta` holds a whole number of them.
    pub fn n_samples(&self, chain: &Chain) -> Result<usize> {
        let n = chain.n_links();
        if self.theta.len() % n != 0 {
            return Err(Error::Shape {
                argument: "theta".into(),
                expected: format!("a multiple of {n} values (samples x {n} links)"),
                found: format!("{} values", self.theta.len()),
            });
        }
        Ok(self.theta.len() / n)
    }

    /// Whether every input value of sample `s` is finite (shapes must have been validated).
    ///
    /// A sample with a NaN or an infinity among its inputs gets NaN in every output: the
    /// kernels compute it as usual and then overwrite its outputs, so a non-finite value
    /// never leaks into other samples and never shows up as a misleading ±∞ or a finite
    /// component next to a NaN one.
    #[inline]
    pub(crate) fn sample_is_finite(&self, chain: &Chain, s: usize) -> bool {
        let n = chain.n_links();
        let (m, c) = (chain.n_muscles(), chain.n_contacts());
        let row = |v: &[f64], per: usize| v[s * per..(s + 1) * per].iter().all(|x| x.is_finite());
        let opt = |v: Option<&[f64]>, per: usize| v.is_none_or(|v| row(v, per));
        row(self.theta, n)
            && row(self.theta_dot, n)
            && row(self.theta_ddot, n)
            && opt(self.muscle_forces, m)
            && opt(self.contact_forces, 2 * c)
            && opt(self.contact_points, 2 * c)
            && opt(self.contact_moments, c)
            && opt(self.base_acceleration, 2)
    }

    /// Check every shape against the chain and every tension's sign; return `N`.
    pub fn validate(&self, chain: &Chain) -> Result<usize> {
        let n = chain.n_links();
        let big_n = self.n_samples(chain)?;
        let m = chain.n_muscles();
        let c = chain.n_contacts();
        // The description of what was expected is only written when something is wrong.
        let check = |argument: &str, v: Option<&[f64]>, per: usize, what: &dyn Fn() -> String| -> Result<()> {
            match v {
                Some(v) if v.len() != big_n * per => Err(Error::Shape {
                    argument: argument.into(),
                    expected: format!("{} values ({big_n} samples x {})", big_n * per, what()),
                    found: format!("{} values", v.len()),
                }),
                _ => Ok(()),
            }
        };
        check("theta_dot", Some(self.theta_dot), n, &|| format!("{n} links"))?;
        check("theta_ddot", Some(self.theta_ddot), n, &|| format!("{n} links"))?;
        check("muscle_forces", self.muscle_forces, m, &|| format!("{m} muscles"))?;
        check("contact_forces", self.contact_forces, 2 * c, &|| format!("{c} contacts x 2"))?;
        check("contact_points", self.contact_points, 2 * c, &|| format!("{c} contacts x 2"))?;
        check("contact_moments", self.contact_moments, c, &|| format!("{c} contacts"))?;
        check("base_acceleration", self.base_acceleration, 2, &|| "2".to_owned())?;
        if let Some(t) = self.muscle_forces {
            if let Some(pos) = t.iter().position(|&x| x < 0.0) {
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

/// Caller-provided output buffers. Each is optional: only the outputs given are written.
/// Sizes: `N × n` for torques, `N × n × 2` for joint forces and centre-of-mass accelerations,
/// `N × 2` for the force residual. Joint `k` is stored at index `k - 1`.
#[derive(Debug, Default)]
pub struct OutputsMut<'a> {
    /// τ_k required by the dynamics, Eq. (23) or (24) (Eq. (13) for τ_n).
    pub joint_torque: Option<&'a mut [f64]>,
    /// Φ_{k-1,k}, force on body k−1 exerted by link k at J_k, world frame, Eqs. (8)–(11).
    pub joint_force: Option<&'a mut [f64]>,
    /// F^M_{k-1,k}, the resultant of the muscles spanning joint k on the distal side, Eq. (12).
    pub spanning_muscle_force: Option<&'a mut [f64]>,
    /// joint_force − spanning_muscle_force: the classical intersegmental force.
    pub intersegmental_force: Option<&'a mut [f64]>,
    /// τ_k produced by the given muscle tensions, Eq. (22).
    pub muscle_torque: Option<&'a mut [f64]>,
    /// joint_torque − muscle_torque.
    pub residual_torque: Option<&'a mut [f64]>,
    /// E, the residual of the whole-system force balance, Eq. (4).
    pub force_residual: Option<&'a mut [f64]>,
    /// a_{C_i}, Eq. (5), relative to the (possibly translating) base frame.
    pub com_acceleration: Option<&'a mut [f64]>,
}

/// Owned outputs of a batch (every output of SPEC §3), row-major over samples.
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
        let t = n_samples * n_links;
        Outputs {
            n_samples,
            n_links,
            joint_torque: vec![0.0; t],
            joint_force: vec![0.0; 2 * t],
            spanning_muscle_force: vec![0.0; 2 * t],
            intersegmental_force: vec![0.0; 2 * t],
            muscle_torque: vec![0.0; t],
            residual_torque: vec![0.0; t],
            force_residual: vec![0.0; 2 * n_samples],
            com_acceleration: vec![0.0; 2 * t],
        }
    }

    /// Every buffer, as caller-provided outputs.
    pub fn as_mut(&mut self) -> OutputsMut<'_> {
        OutputsMut {
            joint_torque: Some(&mut self.joint_torque),
            joint_force: Some(&mut self.joint_force),
            spanning_muscle_force: Some(&mut self.spanning_muscle_force),
            intersegmental_force: Some(&mut self.intersegmental_force),
            muscle_torque: Some(&mut self.muscle_torque),
            residual_torque: Some(&mut self.residual_torque),
            force_residual: Some(&mut self.force_residual),
            com_acceleration: Some(&mut self.com_acceleration),
        }
    }
}

/// Samples per work item when running on several threads (a multiple of the SIMD block).
const CHUNK: usize = 512;

impl OutputsMut<'_> {
    /// Set every output of local sample `o` to NaN (see [`Inputs::sample_is_finite`]).
    pub(crate) fn fill_nan(&mut self, o: usize, n: usize) {
        let nan = f64::NAN;
        for b in [&mut self.joint_torque, &mut self.muscle_torque, &mut self.residual_torque].into_iter().flatten() {
            b[o * n..(o + 1) * n].fill(nan);
        }
        for b in [
            &mut self.joint_force,
            &mut self.spanning_muscle_force,
            &mut self.intersegmental_force,
            &mut self.com_acceleration,
        ]
        .into_iter()
        .flatten()
        {
            b[2 * o * n..2 * (o + 1) * n].fill(nan);
        }
        if let Some(b) = self.force_residual.as_deref_mut() {
            b[2 * o..2 * o + 2].fill(nan);
        }
    }

    /// Check the buffers hold `big_n` samples of an `n`-link chain.
    pub(crate) fn check(&self, big_n: usize, n: usize) -> Result<()> {
        let t = big_n * n;
        let items: [(&str, &Option<&mut [f64]>, usize, &str); 8] = [
            ("joint_torque", &self.joint_torque, t, "samples x links"),
            ("joint_force", &self.joint_force, 2 * t, "samples x links x 2"),
            ("spanning_muscle_force", &self.spanning_muscle_force, 2 * t, "samples x links x 2"),
            ("intersegmental_force", &self.intersegmental_force, 2 * t, "samples x links x 2"),
            ("muscle_torque", &self.muscle_torque, t, "samples x links"),
            ("residual_torque", &self.residual_torque, t, "samples x links"),
            ("force_residual", &self.force_residual, 2 * big_n, "samples x 2"),
            ("com_acceleration", &self.com_acceleration, 2 * t, "samples x links x 2"),
        ];
        for (argument, buf, len, what) in items {
            if let Some(b) = buf {
                if b.len() != len {
                    return Err(Error::Shape {
                        argument: argument.into(),
                        expected: format!("{len} values ({what})"),
                        found: format!("{} values", b.len()),
                    });
                }
            }
        }
        Ok(())
    }

    /// Split off the first `samples` samples.
    fn split_front(self, samples: usize, n: usize) -> (Self, Self) {
        fn sp(b: Option<&mut [f64]>, at: usize) -> (Option<&mut [f64]>, Option<&mut [f64]>) {
            match b {
                Some(b) => {
                    let (x, y) = b.split_at_mut(at);
                    (Some(x), Some(y))
                }
                None => (None, None),
            }
        }
        let t = samples * n;
        let (a0, b0) = sp(self.joint_torque, t);
        let (a1, b1) = sp(self.joint_force, 2 * t);
        let (a2, b2) = sp(self.spanning_muscle_force, 2 * t);
        let (a3, b3) = sp(self.intersegmental_force, 2 * t);
        let (a4, b4) = sp(self.muscle_torque, t);
        let (a5, b5) = sp(self.residual_torque, t);
        let (a6, b6) = sp(self.force_residual, 2 * samples);
        let (a7, b7) = sp(self.com_acceleration, 2 * t);
        (
            OutputsMut {
                joint_torque: a0,
                joint_force: a1,
                spanning_muscle_force: a2,
                intersegmental_force: a3,
                muscle_torque: a4,
                residual_torque: a5,
                force_residual: a6,
                com_acceleration: a7,
            },
            OutputsMut {
                joint_torque: b0,
                joint_force: b1,
                spanning_muscle_force: b2,
                intersegmental_force: b3,
                muscle_torque: b4,
                residual_torque: b5,
                force_residual: b6,
                com_acceleration: b7,
            },
        )
    }
}

/// The number of threads a parallelism setting runs on.
pub(crate) fn thread_count(p: Parallelism) -> Result<usize> {
    match p {
        Parallelism::Sequential => Ok(1),
        Parallelism::AllCores => Ok(rayon::current_num_threads()),
        Parallelism::Threads(0) => Err(Error::InvalidOption {
            argument: "threads".into(),
            expected: "a thread count >= 1".into(),
            found: "0".into(),
        }),
        Parallelism::Threads(t) => Ok(t),
    }
}

/// Check a public kernel call against its validated batch: the sample range, the scratch's
/// chain and the output buffers (which hold exactly the samples of the range).
pub(crate) fn check_run(
    n_samples: usize,
    start: usize,
    end: usize,
    scratch_links: usize,
    n: usize,
    out: &OutputsMut<'_>,
) -> Result<()> {
    if start > end || end > n_samples {
        return Err(Error::Shape {
            argument: "start..end".into(),
            expected: format!("a range of samples within 0..{n_samples}"),
            found: format!("{start}..{end}"),
        });
    }
    if scratch_links != n {
        return Err(Error::Shape {
            argument: "scratch".into(),
            expected: format!("scratch made for a chain of {n} links"),
            found: format!("scratch for {scratch_links} links"),
        });
    }
    out.check(end - start, n)
}

/// How many thread pools of distinct sizes are kept alive between calls.
const MAX_CACHED_POOLS: usize = 4;

/// A shared pool of exactly `threads` threads.
pub(crate) fn pool(threads: usize) -> Result<std::sync::Arc<rayon::ThreadPool>> {
    use std::collections::HashMap;
    use std::sync::{Arc, Mutex, OnceLock};
    static POOLS: OnceLock<Mutex<HashMap<usize, Arc<rayon::ThreadPool>>>> = OnceLock::new();
    let pools = POOLS.get_or_init(|| Mutex::new(HashMap::new()));
    let mut guard = pools.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(p) = guard.get(&threads) {
        return Ok(p.clone());
    }
    let p = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| Error::InvalidOption {
        argument: "threads".into(),
        expected: "a thread count the system can start".into(),
        found: format!("{threads} ({e})"),
    })?;
    let p = Arc::new(p);
    // Pools are kept for reuse, a few sizes at most: a program that asks for many different
    // thread counts gets a fresh pool (freed after the call) for the ones beyond.
    if guard.len() < MAX_CACHED_POOLS {
        guard.insert(threads, p.clone());
    }
    Ok(p)
}

/// Evaluate every requested output for a batch, writing into caller-provided buffers.
///
/// Shapes and tensions are checked before anything is written. A muscle whose attachment
/// points coincide in some sample is reported (the first such sample) after the batch ran;
/// the buffers then hold partial results.
///
/// This runs the vectorised kernel of [`crate::simd`].
pub fn inverse_dynamics_into(chain: &Chain, inputs: &Inputs<'_>, options: &Options, out: OutputsMut<'_>) -> Result<()> {
    let kernel = BlockKernel::prepared(chain, inputs, options.formulation, Isa::detect());
    run_chunks(
        chain,
        inputs,
        options,
        out,
        || ReusedScratch::take(chain),
        |sc, a, b, o| kernel.run_unchecked(sc, a, b, o),
    )
}

thread_local! {
    /// The last block scratch this thread used, kept for the next call on a chain with the
    /// same number of links: a call on a small batch then allocates nothing for its scratch.
    static BLOCK_SCRATCH: std::cell::RefCell<Option<BlockScratch>> = const { std::cell::RefCell::new(None) };
}

/// A block scratch taken from this thread's spare (or new), given back when dropped.
struct ReusedScratch(BlockScratch);

impl ReusedScratch {
    fn take(chain: &Chain) -> Self {
        let spare = BLOCK_SCRATCH.try_with(|c| c.borrow_mut().take()).ok().flatten();
        let fits = spare.filter(|s| s.n_links() == chain.n_links());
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

/// [`inverse_dynamics_into`] with the scalar kernel of [`crate::engine`], one sample at a
/// time with the C library's sine and cosine: the reference the vectorised kernel is tested
/// against (they agree to a few units in the last place).
pub fn inverse_dynamics_scalar_into(
    chain: &Chain,
    inputs: &Inputs<'_>,
    options: &Options,
    out: OutputsMut<'_>,
) -> Result<()> {
    let kernel = Kernel::prepared(chain, inputs, options.formulation);
    run_chunks(chain, inputs, options, out, || Scratch::new(chain), |sc, a, b, o| kernel.run_unchecked(sc, a, b, o))
}

/// Check the batch, cut the outputs into chunks of samples and run `kernel` on each, on the
/// threads `options` asks for, with one scratch per worker.
fn run_chunks<S, K>(
    chain: &Chain,
    inputs: &Inputs<'_>,
    options: &Options,
    out: OutputsMut<'_>,
    scratch: impl Fn() -> S + Sync,
    kernel: K,
) -> Result<()>
where
    K: Fn(&mut S, usize, usize, OutputsMut<'_>) -> Result<()> + Sync,
{
    let big_n = inputs.validate(chain)?;
    let n = chain.n_links();
    out.check(big_n, n)?;
    let threads = thread_count(options.parallelism)?;
    if threads <= 1 || big_n <= CHUNK {
        let mut sc = scratch();
        return kernel(&mut sc, 0, big_n, out);
    }
    let mut chunks = Vec::with_capacity(big_n.div_ceil(CHUNK));
    let mut rest = out;
    let mut start = 0;
    while start < big_n {
        let len = CHUNK.min(big_n - start);
        let (head, tail) = rest.split_front(len, n);
        chunks.push((start, len, head));
        rest = tail;
        start += len;
    }
    let work = || {
        chunks
            .into_par_iter()
            .map_init(&scratch, |sc, (start, len, o)| kernel(sc, start, start + len, o))
            .reduce(|| Ok(()), first_error)
    };
    match options.parallelism {
        Parallelism::Threads(t) => pool(t)?.install(work),
        _ => work(),
    }
}

/// Of two chunk results, the error of the earlier sample.
pub(crate) fn first_error(a: Result<()>, b: Result<()>) -> Result<()> {
    match (a, b) {
        (Ok(()), r) | (r, Ok(())) => r,
        (Err(x), Err(y)) => {
            let s = |e: &Error| match e {
                Error::CoincidentAttachments { sample, .. } => *sample,
                _ => usize::MAX,
            };
            if s(&y) < s(&x) {
                Err(y)
            } else {
                Err(x)
            }
        }
    }
}

/// Evaluate every output of SPEC §3 for a batch and return them.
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
