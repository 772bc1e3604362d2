//! Criterion benchmarks of the batched engine, grouped by algorithm and parameterised by the
//! number of links n and the number of samples N. Inputs are seeded and built outside the
//! timed loop; outputs are preallocated.
//!
//! `cargo bench` runs the whole matrix (n ∈ {2, 3, 6, 12, 24, 48, 96}, N ∈ {10³, 10⁵, 10⁶});
//! `cargo test --benches` (CI) runs each benchmark of a reduced matrix once, as a smoke test.
//! Throughput is reported in samples per second.

use criterion::{criterion_group, BenchmarkId, Criterion, Throughput};
use jointload::{
    contributions_into, inverse_dynamics_into, Buffers, Formulation, Options, Output, OutputsMut, Parallelism,
};
use jointload_suite::seeded_case;

/// The full matrix under `cargo bench`, a small one under `cargo test --benches`.
fn matrix() -> (Vec<usize>, Vec<usize>) {
    if std::env::args().any(|a| a == "--bench") {
        (vec![2, 3, 6, 12, 24, 48, 96], vec![1_000, 100_000, 1_000_000])
    } else {
        (vec![2, 3, 12], vec![1_000])
    }
}

fn options(threads: usize) -> Options {
    Options {
        formulation: Formulation::Distal,
        parallelism: if threads == 1 { Parallelism::Sequential } else { Parallelism::Threads(threads) },
    }
}

/// Totals only (joint_torque and joint_force), kinematics only and with muscles and contacts,
/// on one and two threads.
fn totals(c: &mut Criterion) {
    let (ns, big_ns) = matrix();
    let mut g = c.benchmark_group("totals");
    g.sample_size(10);
    for &big_n in &big_ns {
        for &n in &ns {
            if n * big_n > 48_000_000 {
                continue; // about 1.2 GB of inputs and outputs: beyond this machine's comfort
            }
            for loads in [false, true] {
                let case = seeded_case(n, big_n, loads, 42);
                let mut tau = vec![0.0; big_n * n];
                let mut phi = vec![0.0; 2 * big_n * n];
                g.throughput(Throughput::Elements(big_n as u64));
                for threads in [1, 2] {
                    let id =
                        format!("n={n}/N={big_n}/{}/threads={threads}", if loads { "loads" } else { "kinematics" });
                    g.bench_function(BenchmarkId::from_parameter(id), |b| {
                        let inputs = if loads {
                            case.inputs()
                        } else {
                            jointload::Inputs::new(&case.theta, &case.theta_dot, &case.theta_ddot)
                        };
                        b.iter(|| {
                            let out = OutputsMut::new()
                                .with(Output::JointTorque, &mut tau)
                                .with(Output::JointForce, &mut phi);
                            inverse_dynamics_into(&case.chain, &inputs, &options(threads), out).unwrap();
                        })
                    });
                }
            }
        }
    }
    g.finish();
}

/// Every contribution of every source at every joint (output-bound).
fn contributions(c: &mut Criterion) {
    let (ns, big_ns) = matrix();
    let mut g = c.benchmark_group("contributions");
    g.sample_size(10);
    for &big_n in &big_ns {
        for &n in &ns {
            let case = seeded_case(n, big_n, true, 42);
            let s = jointload::sources(&case.chain).len();
            let m = case.chain.n_muscles();
            if big_n * n * s > 30_000_000 {
                continue; // the outputs alone would pass 700 MB
            }
            let mut tq = vec![0.0; big_n * n * s];
            let mut fc = vec![0.0; 2 * big_n * n * s];
            let mut mt = vec![0.0; big_n * n * m];
            g.throughput(Throughput::Bytes((8 * (tq.len() + fc.len() + mt.len())) as u64));
            g.bench_function(BenchmarkId::from_parameter(format!("n={n}/N={big_n}/threads=1")), |b| {
                b.iter(|| {
                    let out = Buffers::new()
                        .with(Output::JointTorqueContributions, &mut tq)
                        .with(Output::JointForceContributions, &mut fc)
                        .with(Output::MuscleTorqueContributions, &mut mt);
                    contributions_into(&case.chain, &case.inputs(), &options(1), None, out).unwrap();
                })
            });
        }
    }
    g.finish();
}

/// The literal Θ(n³) transcriptions, for contrast (small batches only).
fn paper_literal(c: &mut Criterion) {
    let mut g = c.benchmark_group("paper_literal");
    g.sample_size(10);
    for n in [2, 3, 6, 12] {
        let case = seeded_case(n, 100, true, 42);
        g.throughput(Throughput::Elements(100));
        g.bench_function(BenchmarkId::from_parameter(format!("n={n}/N=100")), |b| {
            b.iter(|| {
                let mut acc = 0.0;
                for s in 0..case.n_samples {
                    let inputs = case.inputs();
                    let sample = jointload::paper::Sample::from_batch(&case.chain, &inputs, s).unwrap();
                    let st = jointload::paper::State::new(&case.chain, &sample).unwrap();
                    for k in 1..=n {
                        acc += jointload::paper::eq23(&st, k);
                    }
                }
                acc
            })
        });
    }
    g.finish();
}

criterion_group!(benches, totals, contributions, paper_literal);

fn main() {
    benches();
    criterion::Criterion::default().configure_from_args().final_summary();
}
