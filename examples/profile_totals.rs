//! Runs the totals kernel in a loop, for profilers and for `benches/compare.py`:
//! `cargo run --release --example profile_totals -- N_LINKS N_SAMPLES REPEATS [THREADS]`.
//!
//! Kinematics only (no muscles or contacts), joint_torque and joint_force into buffers
//! allocated and touched once, as in the criterion bench `totals`. Prints the best and the
//! mean time per sample over the repeats.

use jointload::{inverse_dynamics_into, Formulation, Inputs, Options, Output, OutputsMut, Parallelism};
use jointload_suite::seeded_case;

fn main() {
    let a: Vec<usize> = std::env::args().skip(1).map(|s| s.parse().expect("a whole number")).collect();
    let (n, big_n, reps) =
        (a.first().copied().unwrap_or(3), a.get(1).copied().unwrap_or(100_000), a.get(2).copied().unwrap_or(20));
    let threads = a.get(3).copied().unwrap_or(1);
    let case = seeded_case(n, big_n, false, 42);
    let inputs = Inputs::new(&case.theta, &case.theta_dot, &case.theta_ddot);
    // Ones, not zeros: calloc'd zeros would leave the first touch to the first repeat.
    let mut tau = vec![1.0; big_n * n];
    let mut phi = vec![1.0; 2 * big_n * n];
    let parallelism = if threads == 1 { Parallelism::Sequential } else { Parallelism::Threads(threads) };
    let o = Options { formulation: Formulation::Distal, parallelism };
    let (mut best, mut total) = (f64::INFINITY, 0.0);
    for _ in 0..reps.max(1) {
        let t = std::time::Instant::now();
        let out = OutputsMut::new().with(Output::JointTorque, &mut tau).with(Output::JointForce, &mut phi);
        inverse_dynamics_into(&case.chain, &inputs, &o, out).unwrap();
        let ns = t.elapsed().as_nanos() as f64 / big_n as f64;
        best = best.min(ns);
        total += ns;
    }
    let mean = total / reps.max(1) as f64;
    println!(
        "n = {n}, N = {big_n}, threads = {threads}: best {best:.2} ns/sample, mean {mean:.2} ({:.2} ns per link)",
        best / n as f64
    );
}
