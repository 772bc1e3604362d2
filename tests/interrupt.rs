//! A registered interrupt check stops a long batch (on one thread: between its parts; on
//! several: no chunk is taken after it), having written every sample before the point it
//! stopped at and none after; on one thread the parts grow while they are quick and shrink
//! when they are slow, so that the check comes about every 50 ms of work. (Its own test
//! binary: the check is process-wide.)

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

use jointload::outputs::{Buffers, Dims};
use jointload::par::{run, set_interrupt_check};
use jointload::{inverse_dynamics, Error, Inputs, Options, Outputs, Parallelism};
use jointload_suite::seeded_case;

/// The checks made so far, and the call (counted from 1) that interrupts.
static CALLS: AtomicUsize = AtomicUsize::new(0);
static STOP_AT: AtomicUsize = AtomicUsize::new(usize::MAX);

fn check() -> bool {
    CALLS.fetch_add(1, Ordering::SeqCst) + 1 == STOP_AT.load(Ordering::SeqCst)
}

/// The tests of this binary share the check's counters: one at a time, each from a count of
/// zero with the check interrupting at call `stop_at`.
fn counters(stop_at: usize) -> MutexGuard<'static, ()> {
    static ONE: Mutex<()> = Mutex::new(());
    let guard = ONE.lock().unwrap_or_else(|e| e.into_inner());
    let _ = set_interrupt_check(check);
    CALLS.store(0, Ordering::SeqCst);
    STOP_AT.store(stop_at, Ordering::SeqCst);
    guard
}

#[test]
fn an_interrupted_batch_has_written_the_samples_before_the_stop_and_no_other() {
    let _one = counters(usize::MAX);
    let case = seeded_case(6, 400_000, true, 5);
    let inputs = case.inputs();
    let clean = inverse_dynamics(&case.chain, &inputs, &Options::default()).unwrap();
    STOP_AT.store(3, Ordering::SeqCst);
    assert!(!set_interrupt_check(check), "a second check is refused");
    for parallelism in [Parallelism::Sequential, Parallelism::Threads(2)] {
        CALLS.store(0, Ordering::SeqCst);
        let mut out = Outputs::zeros(case.n_samples, 6);
        out.joint_torque.fill(f64::NAN);
        let options = Options { parallelism, ..Options::default() };
        let e = jointload::inverse_dynamics_into(&case.chain, &inputs, &options, out.as_mut()).unwrap_err();
        let Error::Interrupted { completed } = e else { panic!("{e}") };
        assert_eq!(CALLS.load(Ordering::SeqCst), 3, "{parallelism:?}");
        assert!(completed > 0 && completed < case.n_samples, "{completed}");
        assert_eq!(out.joint_torque[..6 * completed], clean.joint_torque[..6 * completed]);
        assert!(out.joint_torque[6 * completed..].iter().all(|x| x.is_nan()), "{parallelism:?}");
        assert_eq!(e.kind(), jointload::ErrorKind::Interrupted);
    }
    // Without an interrupt, parts change no bit of the result.
    STOP_AT.store(usize::MAX, Ordering::SeqCst);
    let parts = inverse_dynamics(
        &case.chain,
        &Inputs { ..inputs },
        &Options { parallelism: Parallelism::Sequential, ..Options::default() },
    )
    .unwrap();
    assert_eq!(parts, clean);
}

/// One kernel call of a batch on one thread: its samples and how long it took.
struct Part {
    start: usize,
    end: usize,
    took: Duration,
}

/// The parts `run` cuts a one-thread batch into; `cost(start, end)` is how long the kernel
/// sleeps for those samples. Checks that the parts are whole chunks covering the batch in
/// order, the first one chunk, and that the check was made between every two parts and at no
/// other time.
fn parts(n_samples: usize, chunk: usize, cost: impl Fn(usize, usize) -> Duration + Sync) -> Vec<Part> {
    let seen = Mutex::new(Vec::new());
    run(
        n_samples,
        chunk,
        Parallelism::Sequential,
        &Dims::default(),
        Buffers::new(),
        || (),
        |_, start, end, _| {
            assert!(end > start, "an empty part at {start}");
            let t = Instant::now();
            std::thread::sleep(cost(start, end));
            seen.lock().unwrap().push(Part { start, end, took: t.elapsed() });
            Ok(())
        },
    )
    .unwrap();
    let seen = seen.into_inner().unwrap();
    assert_eq!(seen[0].end - seen[0].start, chunk, "the first part is one chunk");
    let mut at = 0;
    for p in &seen {
        assert_eq!(p.start, at, "parts in order, each where the last ended");
        assert_eq!((p.end - p.start) % chunk, 0, "a part of {}..{} is not whole chunks of {chunk}", p.start, p.end);
        at = p.end;
    }
    assert_eq!(at, n_samples);
    assert_eq!(CALLS.load(Ordering::SeqCst), seen.len() - 1, "a check between every two parts, and only there");
    seen
}

/// Quick parts double: 1024 chunks of a kernel that does nothing take about 11 parts (1, 2,
/// 4 … 512 chunks, then the one left), not one a chunk. (At most 40 allows for parts slowed
/// down by a loaded machine, which are not doubled.)
#[test]
fn parts_grow_while_they_are_quick() {
    let _one = counters(usize::MAX);
    let seen = parts(3 * 1024, 3, |_, _| Duration::ZERO);
    assert!(seen.len() <= 40, "{} parts", seen.len());
}

/// A part that takes more than 100 ms is halved (unless it is one chunk), one of 25–100 ms
/// keeps its size. The kernel sleeps 60 ms a sample for the first chunk (2 samples, 120 ms:
/// it stays one chunk), nothing for samples 2..256 (the parts double to 256 samples), then
/// 0.5 ms a sample: the first slow part (256 samples, 128 ms) is halved, and the next ones
/// (128 samples, 64 ms) keep their size. The sleeps can only be longer than asked, so each
/// rule is checked on the durations the kernel saw, with a margin where the driver's own clock
/// (which also counts the call) could see a part on the other side of a bound.
#[test]
fn parts_shrink_when_slow_and_keep_their_size_in_between() {
    let _one = counters(usize::MAX);
    let (chunk, n) = (2, 896);
    let slow = |s: usize| match s {
        0..2 => Duration::from_millis(60),
        2..256 => Duration::ZERO,
        _ => Duration::from_micros(500),
    };
    let seen = parts(n, chunk, |start, end| (start..end).map(slow).sum());
    let ms = Duration::from_millis;
    let mut halved = 0;
    for (p, next) in seen.iter().zip(&seen[1..]) {
        let (len, left) = (p.end - p.start, n - p.end);
        let next_len = next.end - next.start;
        let want = if p.took > ms(100) {
            halved += usize::from(len > chunk);
            Some(if len > chunk { len / 2 } else { len })
        } else if p.took > ms(30) && p.took < ms(90) {
            Some(len)
        } else {
            None
        };
        if let Some(want) = want {
            assert_eq!(next_len, want.min(left), "after {}..{} ({:?})", p.start, p.end, p.took);
        }
    }
    assert_eq!(seen[1].end - seen[1].start, chunk, "one slow chunk is not split further");
    assert!(halved >= 1, "the first slow part (256 samples, 128 ms) was not halved");
}

/// On several threads the calling thread checks after 1, 2, 4 … ms, then every 50 ms, while
/// the threads work: a batch of about 200 ms is checked a handful of times, not constantly.
/// (A worker finishing wakes the caller early, one more check each.)
#[test]
fn threads_are_checked_at_growing_intervals() {
    if jointload::par::available_cpus() < 2 {
        eprintln!("one CPU: two threads run as one");
        return;
    }
    let _one = counters(usize::MAX);
    let t = Instant::now();
    run(
        40,
        1,
        Parallelism::Threads(2),
        &Dims::default(),
        Buffers::new(),
        || (),
        |_, _, _, _| {
            std::thread::sleep(Duration::from_millis(10));
            Ok(())
        },
    )
    .unwrap();
    let took = t.elapsed();
    let calls = CALLS.load(Ordering::SeqCst);
    // Waits of 1 + 2 + … + 32 = 63 ms in six checks, then one per 50 ms, and one per worker.
    let most = 6 + (took.as_millis() / 50) as usize + 1 + 2;
    assert!(calls >= 2 && calls <= most, "{calls} checks in {took:?} (at most {most})");
}
