//! Runs the contributions kernel in a loop, for profilers and for comparing it with the
//! memory floor: `cargo run --release --example profile_contributions -- N_LINKS N_SAMPLES
//! REPEATS [FORMULATION: distal|proximal]`.
//!
//! A seeded chain with muscles and contacts (`jointload_suite::seeded_case`), every joint,
//! all three contribution arrays into buffers allocated and touched once. Prints the best time
//! per entry (one joint and source of one sample: a torque and a 2-vector) and per byte
//! written, and the best time of filling the same buffers with a constant (the floor).

use jointload::{contributions_into, sources, Buffers, Formulation, Options, Output, Parallelism};
use jointload_suite::seeded_case;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let num = |i: usize, d: usize| args.get(i).map_or(d, |s| s.parse().expect("a whole number"));
    let (n, big_n, reps) = (num(0, 6), num(1, 20_000), num(2, 10));
    let formulation = match args.get(3).map(String::as_str) {
        Some("proximal") => Formulation::Proximal,
        _ => Formulation::Distal,
    };
    let case = seeded_case(n, big_n, true, 42);
    let (ns, nm) = (sources(&case.chain).len(), case.chain.n_muscles());
    // Ones, not zeros: calloc'd zeros would leave the first touch to the first repeat.
    let mut tq = vec![1.0; big_n * n * ns];
    let mut fc = vec![1.0; 2 * big_n * n * ns];
    let mut mt = vec![1.0; big_n * n * nm];
    let bytes = 8 * (tq.len() + fc.len() + mt.len());
    let o = Options { formulation, parallelism: Parallelism::Sequential };
    let (mut best, mut floor) = (f64::INFINITY, f64::INFINITY);
    for r in 0..reps.max(1) {
        let t = std::time::Instant::now();
        let out = Buffers::new()
            .with(Output::JointTorqueContributions, &mut tq)
            .with(Output::JointForceContributions, &mut fc)
            .with(Output::MuscleTorqueContributions, &mut mt);
        contributions_into(&case.chain, &case.inputs(), &o, None, out).unwrap();
        best = best.min(t.elapsed().as_secs_f64());
        let t = std::time::Instant::now();
        for b in [&mut tq, &mut fc, &mut mt] {
            b.fill(r as f64);
        }
        floor = floor.min(t.elapsed().as_secs_f64());
        std::hint::black_box((&tq, &fc, &mt));
    }
    let entries = (big_n * n * ns) as f64;
    println!(
        "n = {n}, N = {big_n}, S = {ns}, {formulation:?}: {:.2} ns per entry, {:.2} GB/s; fill floor {:.2} ns per entry ({:.1}x)",
        best / entries * 1e9,
        bytes as f64 / best / 1e9,
        floor / entries * 1e9,
        best / floor
    );
}
