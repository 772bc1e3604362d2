//! The one batched driver: chunks of samples, threads, per-worker scratch, the first error.
//!
//! Every batched algorithm is a kernel `(scratch, start, end, buffers) → Result` that
//! evaluates samples `start..end` into buffers holding exactly those samples. [`run`] checks
//! nothing of the physics: it cuts the [`Buffers`] into chunks by the registry's per-sample
//! sizes, runs the kernel on the threads the [`Parallelism`] asks for (the calling thread for
//! small batches), with one scratch per work split (rayon's `map_init`), and reports the error of the earliest sample
//! when several chunks fail. Parallelism is explicit: `Sequential` never touches a pool.

use rayon::prelude::*;

use crate::error::{earliest, Error, Result};
use crate::inputs::Parallelism;
use crate::outputs::{Buffers, Dims};

/// The number of threads a parallelism setting runs on.
pub fn thread_count(p: Parallelism) -> Result<usize> {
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

/// How many thread pools of distinct sizes are kept alive between calls.
const MAX_CACHED_POOLS: usize = 4;

/// A shared pool of exactly `threads` threads.
pub fn pool(threads: usize) -> Result<std::sync::Arc<rayon::ThreadPool>> {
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

/// Run `kernel` over samples `0..n_samples` in chunks of `chunk` samples (a multiple of the
/// SIMD block), writing `out`, whose buffers the caller has checked hold `n_samples` samples
/// of the sizes `dims` gives.
pub fn run<S, K>(
    n_samples: usize,
    chunk: usize,
    parallelism: Parallelism,
    dims: &Dims,
    out: Buffers<'_>,
    scratch: impl Fn() -> S + Sync,
    kernel: K,
) -> Result<()>
where
    K: Fn(&mut S, usize, usize, Buffers<'_>) -> Result<()> + Sync,
{
    let threads = thread_count(parallelism)?;
    if threads <= 1 || n_samples <= chunk {
        let mut sc = scratch();
        return kernel(&mut sc, 0, n_samples, out);
    }
    let mut chunks = Vec::with_capacity(n_samples.div_ceil(chunk));
    let mut rest = out;
    let mut start = 0;
    while start < n_samples {
        let len = chunk.min(n_samples - start);
        let (head, tail) = rest.split_front(len, dims);
        chunks.push((start, len, head));
        rest = tail;
        start += len;
    }
    let work = || {
        chunks
            .into_par_iter()
            .map_init(&scratch, |sc, (start, len, o)| kernel(sc, start, start + len, o))
            .reduce(|| Ok(()), earliest)
    };
    match parallelism {
        Parallelism::Threads(t) => pool(t)?.install(work),
        _ => work(),
    }
}

/// Check a public kernel call on a validated batch of `n_samples`: the sample range and the
/// scratch's chain (`scratch_links` against `n`).
pub(crate) fn check_range(n_samples: usize, start: usize, end: usize, scratch_links: usize, n: usize) -> Result<()> {
    if start > end || end > n_samples {
        return Err(Error::InvalidOption {
            argument: "start..end".into(),
            expected: format!("a range of samples within 0..{n_samples}"),
            found: format!("{start}..{end}"),
        });
    }
    if scratch_links != n {
        return Err(Error::InvalidOption {
            argument: "scratch".into(),
            expected: format!("scratch made for a chain of {n} links"),
            found: format!("scratch for {scratch_links} links"),
        });
    }
    Ok(())
}
