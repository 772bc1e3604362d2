//! A child made by `fork` runs threaded batches: the pool the parent kept has no threads in
//! the child, so the child's first batch starts a pool of its own instead of waiting on the
//! parent's forever. (Its own test binary: a fork copies every thread's locks, and no other
//! test may hold one at that moment.)

#[cfg(target_os = "linux")]
#[test]
fn a_forked_child_runs_threaded_batches() {
    use std::time::{Duration, Instant};

    use jointload::outputs::{Buffers, Dims};
    use jointload::par::{available_cpus, run};
    use jointload::Parallelism;

    let threads = available_cpus();
    if threads < 2 {
        eprintln!("one CPU: batches run on the calling thread, and no pool is kept");
        return;
    }
    // A threaded batch of `n` one-sample chunks; the sum of the samples each saw.
    let batch = |n: usize| {
        let sum = std::sync::atomic::AtomicUsize::new(0);
        run(
            n,
            1,
            Parallelism::AllCores,
            &Dims::default(),
            Buffers::new(),
            || (),
            |_, start, end, _| {
                sum.fetch_add((start..end).sum(), std::sync::atomic::Ordering::Relaxed);
                Ok(())
            },
        )
        .map(|()| sum.into_inner())
    };
    // The parent keeps its pool of the default size.
    assert_eq!(batch(1000).unwrap(), 499_500);
    // SAFETY: the child only runs a batch and leaves with `_exit`, never returning into the
    // test harness.
    let pid = unsafe { libc::fork() };
    assert!(pid >= 0, "fork failed");
    if pid == 0 {
        let ok = batch(1000).is_ok_and(|s| s == 499_500);
        unsafe { libc::_exit(if ok { 0 } else { 1 }) };
    }
    let t = Instant::now();
    let mut status = 0;
    loop {
        let r = unsafe { libc::waitpid(pid, &mut status, libc::WNOHANG) };
        assert!(r >= 0, "waitpid failed");
        if r == pid {
            break;
        }
        if t.elapsed() > Duration::from_secs(20) {
            unsafe { libc::kill(pid, libc::SIGKILL) };
            unsafe { libc::waitpid(pid, &mut status, 0) };
            panic!("the child's batch never ended: it waits on the parent's pool");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0, "the child's batch failed (status {status})");
    // And the parent's pool still serves the parent.
    assert_eq!(batch(1000).unwrap(), 499_500);
}
