//! The threaded driver with an interrupt check registered: a kernel that panics on a worker
//! thread reaches the caller (who does not wait for the worker forever) without the rest of
//! the batch being run first, and the pool serves the next batch; batches started from
//! inside threads of the pool complete. (Its own test binary: the check is process-wide.)

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{mpsc, Mutex};
use std::time::Duration;

use jointload::outputs::{Buffers, Dims, Output};
use jointload::par::{available_cpus, run, set_interrupt_check};
use jointload::Parallelism;
use jointload_suite::seeded_case;

fn never() -> bool {
    false
}

#[test]
fn a_panic_on_a_worker_reaches_the_caller_and_the_pool_goes_on() {
    if available_cpus() < 2 {
        eprintln!("one CPU: batches run on the calling thread, and this test has nothing to check");
        return;
    }
    let _ = set_interrupt_check(never);
    // The panic hook runs before the panic unwinds, and with RUST_BACKTRACE set it takes
    // longer than the batch (resolving the backtrace): keep it quiet for the one panic made
    // here, so that what is measured is the driver's stopping.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if info.payload_as_str() != Some("chunk 100 fails") {
            hook(info)
        }
    }));
    let case = seeded_case(2, 8, false, 1);
    let dims = Dims::of(&case.chain);
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let ran = AtomicUsize::new(0);
        let n_samples = 64 * 1024;
        let mut out = vec![0.0; n_samples * 2];
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let buffers = Buffers::new().with(Output::JointTorque, &mut out);
            run(
                n_samples,
                256,
                Parallelism::Threads(2),
                &dims,
                buffers,
                || (),
                |_, start, _, _| {
                    // Slow enough that the caller makes its checks, then one chunk panics.
                    std::thread::sleep(Duration::from_micros(200));
                    ran.fetch_add(1, Ordering::Relaxed);
                    assert!(start != 100 * 256, "chunk 100 fails");
                    Ok(())
                },
            )
        }));
        let _ = tx.send((outcome.is_err(), ran.load(Ordering::Relaxed)));
    });
    let (panicked, ran) =
        rx.recv_timeout(Duration::from_secs(20)).expect("the caller waits for the panicked worker forever");
    assert!(panicked, "the panic was lost");
    // The other thread stops taking chunks once the panic unwinds: it does not go on through
    // the 155 chunks left.
    assert!(ran < 140, "{ran} of 256 chunks ran though chunk 100 panicked");
    // The kept pool still runs batches.
    let mut out = vec![0.0; 4096 * 2];
    let buffers = Buffers::new().with(Output::JointTorque, &mut out);
    run(
        4096,
        256,
        Parallelism::Threads(2),
        &dims,
        buffers,
        || (),
        |_, start, end, mut o| {
            let b = o.get_mut(Output::JointTorque).unwrap();
            for (i, x) in b.iter_mut().enumerate() {
                *x = (start * 2 + i) as f64;
            }
            assert_eq!(b.len(), (end - start) * 2);
            Ok(())
        },
    )
    .unwrap();
    assert!(out.iter().enumerate().all(|(i, &x)| x == i as f64));
}

/// Threaded batches started from every thread of the kept pool at once (a parallel loop over
/// trials, each a threaded batch) complete: the threads help run the inner chunks instead of
/// all waiting for them.
#[test]
fn batches_started_inside_the_pool_complete() {
    if available_cpus() < 2 {
        eprintln!("one CPU: nothing to check");
        return;
    }
    let _ = set_interrupt_check(never);
    let case = seeded_case(2, 8, false, 1);
    let dims = Dims::of(&case.chain);
    let pool = jointload::par::pool(available_cpus()).unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let sums = Mutex::new(vec![0.0; 8]);
        pool.scope(|s| {
            for trial in 0..8 {
                let (sums, dims) = (&sums, &dims);
                s.spawn(move |_| {
                    let mut out = vec![0.0; 8192 * 2];
                    let buffers = Buffers::new().with(Output::JointTorque, &mut out);
                    run(
                        8192,
                        256,
                        Parallelism::Threads(2),
                        dims,
                        buffers,
                        || (),
                        |_, start, _, mut o| {
                            std::thread::sleep(Duration::from_micros(100));
                            o.get_mut(Output::JointTorque).unwrap().fill((trial + start) as f64);
                            Ok(())
                        },
                    )
                    .unwrap();
                    sums.lock().unwrap()[trial] = out.iter().sum();
                });
            }
        });
        let _ = tx.send(sums.into_inner().unwrap());
    });
    let sums = rx.recv_timeout(Duration::from_secs(20)).expect("the batches started inside the pool never end");
    // Chunk c of a trial holds trial + 256 c in each of its 512 values.
    for (trial, s) in sums.iter().enumerate() {
        let want: f64 = (0..32).map(|c| 512.0 * (trial + 256 * c) as f64).sum();
        assert_eq!(*s, want, "trial {trial}");
    }
}

/// The calling thread's affinity mask, as CPU numbers.
fn mask() -> Vec<usize> {
    // SAFETY: plain data, written by the kernel within the size given.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    assert_eq!(unsafe { libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) }, 0);
    (0..libc::CPU_SETSIZE as usize).filter(|&c| unsafe { libc::CPU_ISSET(c, &set) }).collect()
}

/// Restrict the calling thread to `cpus`.
fn pin(cpus: &[usize]) {
    // SAFETY: as in `mask`.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    for &c in cpus {
        unsafe { libc::CPU_SET(c, &mut set) };
    }
    assert_eq!(unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) }, 0);
}

/// The CPU count follows the thread's affinity mask (std's answer is the oracle), although it
/// is not asked of std on every call; and the kept pool follows the count: a pool kept at one
/// default size is not handed out for another.
#[test]
fn the_cpu_count_and_the_kept_pool_follow_the_affinity_mask() {
    let std_count = || std::thread::available_parallelism().unwrap().get();
    let all = mask();
    assert_eq!(available_cpus(), std_count());
    if all.len() < 2 {
        eprintln!("one CPU: the mask cannot be narrowed");
        return;
    }
    let before = available_cpus();
    // On its own thread, so that no other test's thread is pinned.
    std::thread::spawn(move || {
        let pool = jointload::par::pool(before).unwrap();
        assert_eq!(pool.current_num_threads(), before);
        pin(&all[..1]);
        assert_eq!((available_cpus(), std_count()), (1, 1));
        // The default size is now 1: the pool kept at the old size is not handed out.
        assert_eq!(jointload::par::pool(1).unwrap().current_num_threads(), 1);
        pin(&all);
        assert_eq!(available_cpus(), before);
        assert_eq!(jointload::par::pool(before).unwrap().current_num_threads(), before);
    })
    .join()
    .unwrap();
}

/// The pool of the default size is kept between calls (the same pool each time); a pool of
/// another size is started for its call and not kept.
#[test]
fn only_the_default_pool_is_kept() {
    let default = available_cpus();
    let (a, b) = (jointload::par::pool(default).unwrap(), jointload::par::pool(default).unwrap());
    assert!(std::sync::Arc::ptr_eq(&a, &b), "the default pool was started again");
    let other = default + 1;
    let (c, d) = (jointload::par::pool(other).unwrap(), jointload::par::pool(other).unwrap());
    assert!(!std::sync::Arc::ptr_eq(&c, &d), "a pool of another size was kept");
    assert_eq!(c.current_num_threads(), other);
}

/// With an interrupt check registered, a batch on one thread still runs on the calling thread
/// only, in parts (the pool is for batches on several threads).
#[test]
fn a_batch_on_one_thread_runs_on_the_calling_thread() {
    let _ = set_interrupt_check(never);
    let me = std::thread::current().id();
    for parallelism in [Parallelism::Sequential, Parallelism::Threads(1)] {
        let seen = Mutex::new(Vec::new());
        run(
            4096,
            16,
            parallelism,
            &Dims::default(),
            Buffers::new(),
            || (),
            |_, start, end, _| {
                seen.lock().unwrap().push((std::thread::current().id(), start, end));
                Ok(())
            },
        )
        .unwrap();
        let seen = seen.into_inner().unwrap();
        assert!(seen.len() > 1, "{parallelism:?}: one part, so no check was made");
        assert!(seen.iter().all(|&(id, ..)| id == me), "{parallelism:?}: a part ran on another thread");
        assert_eq!((seen[0].1, seen.last().unwrap().2), (0, 4096));
    }
}
