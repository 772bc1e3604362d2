//! The one batched driver: chunks of samples, threads, per-worker scratch, the first error.
//!
//! Every batched algorithm is a kernel `(scratch, start, end, buffers) → Result` that
//! evaluates samples `start..end` into buffers holding exactly those samples. [`run`] checks
//! nothing of the physics: it cuts the [`Buffers`] into chunks by the registry's per-sample
//! sizes, runs the kernel on the threads the [`Parallelism`] asks for (the calling thread for
//! small batches) in a pool of its own ([`pool`]: never rayon's global one, so that a
//! forked child works), each thread taking the next chunk in turn with one scratch of its
//! own, and reports the error of the earliest sample when several chunks fail. Parallelism is
//! explicit: `Sequential` never touches a pool.

use crate::error::{earliest, Error, Result};
use crate::inputs::Parallelism;
use crate::outputs::{Buffers, Dims};

/// The number of logical CPUs the calling thread may run on (its affinity mask and the CPU
/// quota of its control group taken into account), at least 1: what
/// `std::thread::available_parallelism` says.
///
/// That function reads the control group's files on every call, about 17 µs here (AMD EPYC,
/// 2 cores): most of the time of a one-sample call with the default threads. So its answer is
/// kept for as long as the affinity mask allows the same number of CPUs (one system call,
/// well under a microsecond, to ask), and asked again when that number changes (after
/// `os.sched_setaffinity` or `taskset`, say). A change of the quota alone is seen at the next
/// change of the mask.
pub fn available_cpus() -> usize {
    use std::sync::atomic::{AtomicU64, Ordering};
    // The affinity count (high half) and the answer for it (low half); 0 before the first.
    static LAST: AtomicU64 = AtomicU64::new(0);
    let ask = || std::thread::available_parallelism().map_or(1, |n| n.get());
    let Some(mask) = affinity_count() else { return ask() };
    let last = LAST.load(Ordering::Relaxed);
    if last >> 32 == mask as u64 {
        return (last & u64::from(u32::MAX)) as usize;
    }
    let n = ask();
    LAST.store(((mask as u64) << 32) | n as u64, Ordering::Relaxed);
    n
}

/// The number of CPUs in the calling thread's affinity mask, when the system says.
#[cfg(target_os = "linux")]
fn affinity_count() -> Option<usize> {
    // SAFETY: `cpu_set_t` is plain data (all zeros is the empty set), and the kernel writes
    // at most the size it is given.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) };
    // More CPUs than the set holds (EINVAL), or any other failure: ask std.
    let n = if r == 0 { unsafe { libc::CPU_COUNT(&set) } } else { 0 };
    (1..=i32::from(u16::MAX)).contains(&n).then_some(n as usize)
}

#[cfg(not(target_os = "linux"))]
fn affinity_count() -> Option<usize> {
    None
}

/// The number of threads a parallelism setting runs on: more threads than logical CPUs do
/// not make a compute-bound batch faster, so a count above [`available_cpus`] runs on that
/// many.
pub fn thread_count(p: Parallelism) -> Result<usize> {
    match p {
        Parallelism::Sequential => Ok(1),
        Parallelism::AllCores => Ok(available_cpus()),
        Parallelism::Threads(0) => Err(Error::InvalidOption {
            argument: "threads".into(),
            expected: "a thread count >= 1".into(),
            found: "0".into(),
        }),
        Parallelism::Threads(t) => Ok(t.min(available_cpus())),
    }
}

/// The pool of the default size (one thread per logical CPU), kept between calls, and the
/// process it was started in.
struct Kept {
    pid: u32,
    pool: Option<std::sync::Arc<rayon::ThreadPool>>,
}

/// A pool of exactly `threads` threads. The pool of the default size is kept for the next
/// call; one of another size is started for this call and ends with it.
///
/// The kept pool belongs to the process that started it: a child made by `fork` has none of
/// its threads, so the first call in the child starts a pool of its own (and leaves the
/// parent's, which it cannot use, alone). The library never uses rayon's global pool, which
/// cannot be rebuilt after a fork.
pub fn pool(threads: usize) -> Result<std::sync::Arc<rayon::ThreadPool>> {
    use std::sync::{Arc, Mutex};
    static KEPT: Mutex<Kept> = Mutex::new(Kept { pid: 0, pool: None });
    let build = || {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().map(Arc::new).map_err(|e| Error::InvalidOption {
            argument: "threads".into(),
            expected: "a thread count the system can start".into(),
            found: format!("{threads} ({e})"),
        })
    };
    if threads != available_cpus() {
        return build();
    }
    let mut kept = KEPT.lock().unwrap_or_else(|e| e.into_inner());
    let pid = std::process::id();
    if kept.pid != pid {
        // A pool inherited through fork has no threads in this process: dropping it could
        // wait on them, so it is let go without being dropped.
        std::mem::forget(kept.pool.take());
        kept.pid = pid;
    }
    // A pool kept when the default size was another (before the affinity mask changed) is
    // replaced.
    if let Some(p) = kept.pool.as_ref().filter(|p| p.current_num_threads() == threads) {
        return Ok(p.clone());
    }
    let p = build()?;
    kept.pool = Some(p.clone());
    Ok(p)
}

/// The check of [`set_interrupt_check`].
static INTERRUPT: std::sync::OnceLock<fn() -> bool> = std::sync::OnceLock::new();

/// Register, once per process, a check that a long batch makes on the calling thread: on one
/// thread between its parts (about every 50 ms of work), on several while the threads work
/// (after 1, 2, 4 … ms, then every 50 ms). When it returns `true` the batch stops with
/// [`Error::Interrupted`]. The Python bindings register one that runs Python's signal
/// handlers, so that Ctrl-C interrupts a long call. Returns `false` if a check was already
/// registered.
pub fn set_interrupt_check(check: fn() -> bool) -> bool {
    INTERRUPT.set(check).is_ok()
}

/// How long a part of a batch runs between two interrupt checks, at most about.
const PART: std::time::Duration = std::time::Duration::from_millis(50);

/// The first wait of the calling thread between two interrupt checks of a threaded batch;
/// the waits double up to [`PART`].
const FIRST_WAIT: std::time::Duration = std::time::Duration::from_millis(1);

/// Run `kernel` over samples `0..n_samples` in chunks of `chunk` samples (a multiple of the
/// SIMD block), writing `out`, whose buffers the caller has checked hold `n_samples` samples
/// of the sizes `dims` gives.
///
/// On one thread, a batch of more than one chunk runs in parts of whole chunks, in order;
/// between parts the registered interrupt check (if any) is made. On several threads, each
/// thread takes the next chunk not yet taken, in order, until none is left: no thread waits
/// for another before the end, so an uneven chunk costs at most one chunk's time. The calling
/// thread waits meanwhile, making the interrupt check at growing intervals (1 ms, doubling
/// to 50 ms); on an interrupt no chunk is taken any more and those taken are finished. Either
/// way an interrupted batch has written every sample before the point it stopped at
/// ([`Error::Interrupted`] says how many) and none after.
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
    let check = INTERRUPT.get().copied();
    if n_samples <= chunk || (threads <= 1 && check.is_none()) {
        let mut sc = scratch();
        return kernel(&mut sc, 0, n_samples, out);
    }
    if threads > 1 {
        return run_threaded(n_samples, chunk, threads, check, dims, out, scratch, kernel);
    }
    let mut sc = scratch();
    let mut first = Ok(());
    let mut rest = out;
    let mut start = 0;
    // Parts start at one chunk and grow until one takes about PART.
    let mut part = chunk;
    while start < n_samples {
        let len = part.min(n_samples - start);
        let (head, tail) = rest.split_front(len, dims);
        let began = std::time::Instant::now();
        first = earliest(first, kernel(&mut sc, start, start + len, head));
        start += len;
        rest = tail;
        if start < n_samples {
            if let Some(interrupted) = check {
                if interrupted() {
                    return Err(Error::Interrupted { completed: start });
                }
            }
            let took = began.elapsed();
            if took < PART / 2 {
                part *= 2;
            } else if took > PART * 2 && part > chunk {
                part /= 2;
            }
        }
    }
    first
}

/// A chunk of a threaded batch: its buffers until a thread takes them, then its result.
struct Slot<'a> {
    out: Option<Buffers<'a>>,
    result: Result<()>,
}

/// [`run`] on `threads` threads of a pool: each takes the next chunk (an atomic counter, so
/// chunks are taken in order) until none is left or an interrupt stops the taking.
#[allow(clippy::too_many_arguments)] // run's arguments, with its thread count and check
fn run_threaded<S, K>(
    n_samples: usize,
    chunk: usize,
    threads: usize,
    check: Option<fn() -> bool>,
    dims: &Dims,
    out: Buffers<'_>,
    scratch: impl Fn() -> S + Sync,
    kernel: K,
) -> Result<()>
where
    K: Fn(&mut S, usize, usize, Buffers<'_>) -> Result<()> + Sync,
{
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    use std::sync::{Condvar, Mutex};
    let pool = pool(threads)?;
    // Called from a thread of the pool itself (a batch inside a parallel loop on that pool):
    // this thread must help run the chunks (rayon's wait at the end of the scope does), not
    // wait for them, or every thread of the pool could end up waiting. Interrupt checks are
    // then left to the outer caller.
    let check = if pool.current_thread_index().is_some() { None } else { check };
    let n_chunks = n_samples.div_ceil(chunk);
    let mut slots = Vec::with_capacity(n_chunks);
    let mut rest = out;
    for c in 0..n_chunks {
        let (head, tail) = rest.split_front(chunk.min(n_samples - c * chunk), dims);
        slots.push(Mutex::new(Slot { out: Some(head), result: Ok(()) }));
        rest = tail;
    }
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let workers = threads.min(n_chunks);
    let finished = (Mutex::new(0usize), Condvar::new());
    let mut interrupted = false;
    pool.in_place_scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|_| {
                let _finished = Finished(&finished, &stop);
                let mut sc = scratch();
                while !stop.load(Ordering::Relaxed) {
                    let c = next.fetch_add(1, Ordering::Relaxed);
                    let Some(slot) = slots.get(c) else { break };
                    let mut slot = slot.lock().unwrap_or_else(|e| e.into_inner());
                    if let Some(o) = slot.out.take() {
                        let s = c * chunk;
                        slot.result = kernel(&mut sc, s, (s + chunk).min(n_samples), o);
                    }
                }
            });
        }
        if let Some(check) = check {
            let (count, cv) = &finished;
            let mut wait = FIRST_WAIT;
            let mut done = count.lock().unwrap_or_else(|e| e.into_inner());
            while *done < workers {
                done = cv.wait_timeout(done, wait).unwrap_or_else(|e| e.into_inner()).0;
                if *done < workers {
                    drop(done);
                    if check() {
                        stop.store(true, Ordering::Relaxed);
                        interrupted = true;
                        return;
                    }
                    wait = (wait * 2).min(PART);
                    done = count.lock().unwrap_or_else(|e| e.into_inner());
                }
            }
        }
    });
    // Every chunk taken has been run, and chunks are taken in order: the first `taken` are
    // written and no other.
    let taken = next.load(Ordering::Relaxed).min(n_chunks);
    if interrupted {
        return Err(Error::Interrupted { completed: (taken * chunk).min(n_samples) });
    }
    let mut first = Ok(());
    for slot in slots {
        first = earliest(first, slot.into_inner().unwrap_or_else(|e| e.into_inner()).result);
    }
    first
}

/// Counts a worker of [`run_threaded`] as finished when it ends, by returning or by a panic
/// (which the pool passes on to the caller once every worker has ended); a panic also stops
/// the other workers taking chunks, so that it reaches the caller without the rest of the
/// batch being run first.
struct Finished<'a>(&'a (std::sync::Mutex<usize>, std::sync::Condvar), &'a std::sync::atomic::AtomicBool);

impl Drop for Finished<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.1.store(true, std::sync::atomic::Ordering::Relaxed);
        }
        let (count, cv) = self.0;
        *count.lock().unwrap_or_else(|e| e.into_inner()) += 1;
        cv.notify_one();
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
