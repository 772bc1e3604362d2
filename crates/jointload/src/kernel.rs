//! Block kernels and how a range of samples runs through one.
//!
//! An algorithm's kernel evaluates one block of `L::WIDTH` samples into the workspace and
//! writes its outputs ([`BlockKernel::block`]). [`run_lanes`] walks a range of samples block
//! by block (a last, partial block repeats its last sample and writes only its real ones)
//! and gives every output of a sample with a non-finite input the value NaN — and of a
//! sample whose outputs overflowed (finite but huge inputs: an infinity, or the NaN of
//! ∞ − ∞, in some output), so that a sample is either wholly finite or wholly NaN. [`run_block`]
//! runs it on [`F`] lanes compiled for the instruction set chosen at run time: the kernel
//! and every stage it inlines are compiled once per instruction set.

use crate::error::Result;
use crate::lanes::{Isa, Lane, F};
use crate::outputs::{Buffers, Dims};
use crate::stages::Workspace;

/// The per-worker scratch of a block kernel: the stages' [`Workspace`], or one that holds it.
pub trait LaneScratch<L: Lane> {
    /// 0 in a lane of the last block whose inputs were all finite, NaN otherwise.
    fn bad(&self) -> L;
}

impl<L: Lane> LaneScratch<L> for Workspace<L> {
    #[inline(always)]
    fn bad(&self) -> L {
        self.bad
    }
}

/// One algorithm's evaluation of a block of samples.
pub trait BlockKernel: Sync {
    /// Its per-worker scratch for lanes `L`.
    type Scratch<L: Lane>: LaneScratch<L>;
    /// The sizes of the outputs' axes.
    fn dims(&self) -> Dims;
    /// Evaluate samples `s0..s0 + valid` and write them at local sample `o0` of `out`; record
    /// which lanes had a non-finite input ([`LaneScratch::bad`]). Returns the error of the
    /// block's earliest failing sample.
    fn block<L: Lane>(
        &self,
        sc: &mut Self::Scratch<L>,
        s0: usize,
        valid: usize,
        o0: usize,
        out: &mut Buffers<'_>,
    ) -> Result<()>;
}

/// Samples per overflow check: the outputs just written, still in cache.
const CHECKED: usize = 256;

/// A sample whose outputs overflowed from finite inputs (an infinity, or the NaN of ∞ − ∞, in
/// some output) is NaN throughout: one pass over the outputs of local samples `a..b`, then
/// sample by sample only if it found one.
#[inline(always)]
fn finite_or_nan(out: &mut Buffers<'_>, a: usize, b: usize, dims: &Dims) {
    if !out.samples_finite(a, b - a, dims) {
        for o in a..b {
            if !out.samples_finite(o, 1, dims) {
                out.fill_nan(o, dims);
            }
        }
    }
}

/// Samples `start..end` block by block into `out`, which holds exactly those samples.
#[inline(always)]
pub fn run_lanes<K: BlockKernel, L: Lane>(
    k: &K,
    ws: &mut K::Scratch<L>,
    start: usize,
    end: usize,
    mut out: Buffers<'_>,
) -> Result<()> {
    let dims = k.dims();
    let mut first = None;
    let mut s0 = start;
    // Local samples before this one have had their outputs checked for overflow.
    let mut checked = 0;
    while s0 < end {
        let valid = L::WIDTH.min(end - s0);
        if let (Err(e), None) = (k.block(ws, s0, valid, s0 - start, &mut out), &first) {
            first = Some(e);
        }
        let bad = ws.bad();
        if bad.any_nan() {
            for lane in 0..valid {
                if bad.get(lane).is_nan() {
                    out.fill_nan(s0 - start + lane, &dims);
                }
            }
        }
        s0 += L::WIDTH;
        let done = s0.min(end) - start;
        if done - checked >= CHECKED || s0 >= end {
            finite_or_nan(&mut out, checked, done, &dims);
            checked = done;
        }
    }
    first.map_or(Ok(()), Err)
}

/// [`run_lanes`] on [`F`] lanes with the instruction set `isa` (one the CPU supports: see
/// [`Isa::supported_or_baseline`]).
pub fn run_block<K: BlockKernel>(
    k: &K,
    isa: Isa,
    ws: &mut K::Scratch<F>,
    start: usize,
    end: usize,
    out: Buffers<'_>,
) -> Result<()> {
    match isa.supported_or_baseline() {
        // SAFETY: the CPU was detected to support the instruction set.
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => unsafe { avx512(k, ws, start, end, out) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => unsafe { avx2(k, ws, start, end, out) },
        _ => run_lanes(k, ws, start, end, out),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn avx512<K: BlockKernel>(
    k: &K,
    ws: &mut K::Scratch<F>,
    start: usize,
    end: usize,
    out: Buffers<'_>,
) -> Result<()> {
    run_lanes(k, ws, start, end, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn avx2<K: BlockKernel>(
    k: &K,
    ws: &mut K::Scratch<F>,
    start: usize,
    end: usize,
    out: Buffers<'_>,
) -> Result<()> {
    run_lanes(k, ws, start, end, out)
}
