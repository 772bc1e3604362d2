//! A kernel that panics on a worker thread while the calling thread is making interrupt
//! checks: the panic reaches the caller (it does not wait for the worker forever), and the
//! pool serves the next batch. (Its own test binary: the interrupt check is process-wide.)

use std::sync::mpsc;
use std::time::Duration;

use jointload::outputs::{Buffers, Dims, Output};
use jointload::par::{run, set_interrupt_check};
use jointload::Parallelism;
use jointload_suite::seeded_case;

fn never() -> bool {
    false
}

#[test]
fn a_panic_on_a_worker_reaches_the_caller_and_the_pool_goes_on() {
    assert!(set_interrupt_check(never));
    let case = seeded_case(2, 8, false, 1);
    let dims = Dims::of(&case.chain);
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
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
                    assert!(start != 100 * 256, "chunk 100 fails");
                    Ok(())
                },
            )
        }));
        let _ = tx.send(outcome.is_err());
    });
    let panicked = rx.recv_timeout(Duration::from_secs(20)).expect("the caller waits for the panicked worker forever");
    assert!(panicked, "the panic was lost");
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
