//! Which threads the driver runs a batch on when no interrupt check is registered (the
//! process of a Rust program that never sets one): a batch of at most one chunk runs on the
//! calling thread whatever the thread count, and a longer batch on several threads runs on
//! the pool's threads, more than one of them at once. (Its own test binary: a check, once
//! registered, is process-wide, and none may be registered here.)

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::thread::ThreadId;
use std::time::{Duration, Instant};

use jointload::outputs::{Buffers, Dims};
use jointload::par::{available_cpus, run};
use jointload::Parallelism;

/// The threads `run` ran the kernel on, one entry per call, for a batch of `n_samples` in
/// chunks of `chunk`; `wait` is called in each kernel call.
fn threads_of(n_samples: usize, chunk: usize, parallelism: Parallelism, wait: impl Fn() + Sync) -> Vec<ThreadId> {
    let seen = Mutex::new(Vec::new());
    run(
        n_samples,
        chunk,
        parallelism,
        &Dims::default(),
        Buffers::new(),
        || (),
        |_, start, end, _| {
            assert!(end > start && end <= n_samples, "{start}..{end}");
            seen.lock().unwrap().push(std::thread::current().id());
            wait();
            Ok(())
        },
    )
    .unwrap();
    seen.into_inner().unwrap()
}

#[test]
fn a_batch_of_one_chunk_runs_on_the_calling_thread() {
    let me = std::thread::current().id();
    for parallelism in [Parallelism::Threads(2), Parallelism::AllCores, Parallelism::Sequential] {
        for n in [1, 255, 256] {
            assert_eq!(threads_of(n, 256, parallelism, || ()), vec![me], "{parallelism:?}, {n} samples");
        }
    }
}

/// Each kernel call waits (up to 10 s) until a second call has started: on one thread the
/// batch would take 10 s a chunk and the second call would start only after the first.
#[test]
fn a_long_batch_on_two_threads_runs_on_two_threads_at_once() {
    if available_cpus() < 2 {
        eprintln!("one CPU: two threads run as one, and this test has nothing to check");
        return;
    }
    let started = AtomicUsize::new(0);
    let overlapped = AtomicUsize::new(0);
    let ids = threads_of(64, 4, Parallelism::Threads(2), || {
        let k = started.fetch_add(1, Ordering::SeqCst);
        if k == 0 {
            let t = Instant::now();
            while started.load(Ordering::SeqCst) < 2 && t.elapsed() < Duration::from_secs(10) {
                std::thread::sleep(Duration::from_millis(1));
            }
            if started.load(Ordering::SeqCst) >= 2 {
                overlapped.fetch_add(1, Ordering::SeqCst);
            }
        }
    });
    assert_eq!(ids.len(), 16, "one call a chunk");
    assert_eq!(overlapped.load(Ordering::SeqCst), 1, "the second chunk started only after the first ended");
    let me = std::thread::current().id();
    assert!(!ids.contains(&me), "the calling thread waits; the pool's threads run the chunks");
    let distinct: std::collections::HashSet<ThreadId> = ids.iter().copied().collect();
    assert_eq!(distinct.len(), 2, "{ids:?}");
}
