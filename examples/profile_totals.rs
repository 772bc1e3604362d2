//! Runs the totals kernel in a loop, for profilers: `cargo run --release --example
//! profile_totals -- N_LINKS N_SAMPLES REPEATS`.

use jointload::{inverse_dynamics_into, Formulation, Inputs, Options, OutputsMut, Parallelism};
use jointload_suite::seeded_case;

fn main() {
    let a: Vec<usize> = std::env::args().skip(1).map(|s| s.parse().expect("a whole number")).collect();
    let (n, big_n, reps) =
        (a.first().copied().unwrap_or(3), a.get(1).copied().unwrap_or(100_000), a.get(2).copied().unwrap_or(20));
    let case = seeded_case(n, big_n, false, 42);
    let inputs = Inputs::new(&case.theta, &case.theta_dot, &case.theta_ddot);
    let mut tau = vec![0.0; big_n * n];
    let mut phi = vec![0.0; 2 * big_n * n];
    let o = Options { formulation: Formulation::Distal, parallelism: Parallelism::Sequential };
    let t = std::time::Instant::now();
    for _ in 0..reps {
        let out = OutputsMut { joint_torque: Some(&mut tau), joint_force: Some(&mut phi), ..Default::default() };
        inverse_dynamics_into(&case.chain, &inputs, &o, out).unwrap();
    }
    let ns = t.elapsed().as_nanos() as f64 / (reps * big_n) as f64;
    println!("n = {n}, N = {big_n}: {ns:.1} ns/sample ({:.2} ns per link)", ns / n as f64);
}
