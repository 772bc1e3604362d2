//! A registered interrupt check stops a long batch (on one thread: between its parts; on
//! several: no chunk is taken after it), having written every sample before the point it
//! stopped at and none after. (Its own test binary: the check is process-wide.)

use std::sync::atomic::{AtomicUsize, Ordering};

use jointload::par::set_interrupt_check;
use jointload::{inverse_dynamics, Error, Inputs, Options, Outputs, Parallelism};
use jointload_suite::seeded_case;

static CALLS: AtomicUsize = AtomicUsize::new(0);

/// Interrupts at its third call.
fn third_time() -> bool {
    CALLS.fetch_add(1, Ordering::SeqCst) == 2
}

#[test]
fn an_interrupted_batch_has_written_the_samples_before_the_stop_and_no_other() {
    let case = seeded_case(6, 400_000, true, 5);
    let inputs = case.inputs();
    let clean = inverse_dynamics(&case.chain, &inputs, &Options::default()).unwrap();
    assert!(set_interrupt_check(third_time));
    assert!(!set_interrupt_check(third_time), "a second check is refused");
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
    CALLS.store(100, Ordering::SeqCst);
    let parts = inverse_dynamics(
        &case.chain,
        &Inputs { ..inputs },
        &Options { parallelism: Parallelism::Sequential, ..Options::default() },
    )
    .unwrap();
    assert_eq!(parts, clean);
}
