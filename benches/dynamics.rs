//! Criterion benchmarks of the mass matrix and forward dynamics, and of the solve behind
//! forward dynamics, three ways on the same systems: the kernel's O(n) solve of the chain's
//! semiseparable mass matrix (`chain`), a dense lane-wise Cholesky of the assembled matrix
//! (`dense_lanes`; both four samples at once, one per SIMD lane), and faer's dense Cholesky
//! called once per sample (`faer`).
//!
//! The group `induced` times the induced analysis of a three-link leg with nine muscles (one
//! contact held fixed, and none) beside forward dynamics and inverse dynamics with and
//! without the contributions, on the same 10⁵ samples, one thread.
//!
//! `cargo bench --bench dynamics`; throughput is in samples. Inputs are built outside the
//! timed loops; the faer path reuses one matrix, one right-hand side and one scratch buffer
//! (no allocation per sample).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::{factor, solve};
use faer::{Conj, Mat, Par};
use jointload::dynamics::{forward_dynamics_into, mass_matrix, mass_matrix_into, Coordinates};
use jointload::induced::induced_into;
use jointload::lanes::{Lane, F, LANES};
use jointload::outputs::{CONTRIBUTIONS, INDUCED};
use jointload::stages::mass_matrix::{factor_and_solve, solve_chain, suffix_masses};
use jointload::stages::{body_loads, kinematics, Workspace};
use jointload::{
    contributions_into, inverse_dynamics_into, Buffers, Chain, ChainSpec, Contact, Inputs, Link, Muscle, Options,
    Parallelism,
};
use jointload_suite::seeded_case;

const SAMPLES: usize = 4096;

fn sizes() -> Vec<usize> {
    vec![3, 6, 12, 24, 48]
}

/// The whole algorithms, one thread.
fn algorithms(c: &mut Criterion) {
    let mut g = c.benchmark_group("dynamics");
    g.sample_size(20);
    g.throughput(Throughput::Elements(SAMPLES as u64));
    for n in sizes() {
        let case = seeded_case(n, SAMPLES, false, 42);
        let mut a = vec![0.0; SAMPLES * n];
        let mut m = vec![0.0; SAMPLES * n * n];
        g.bench_function(BenchmarkId::new("forward_dynamics", n), |b| {
            let inputs = Inputs::state(&case.theta, &case.theta_dot);
            b.iter(|| forward_dynamics_into(&case.chain, &inputs, Parallelism::Sequential, &mut a).unwrap())
        });
        g.bench_function(BenchmarkId::new("mass_matrix", n), |b| {
            b.iter(|| {
                mass_matrix_into(&case.chain, &case.theta, Coordinates::Absolute, Parallelism::Sequential, &mut m)
                    .unwrap()
            })
        });
    }
    g.finish();
}

/// Cholesky factorisation and solve of the same mass matrices: lane-wise against faer.
fn cholesky(c: &mut Criterion) {
    let mut g = c.benchmark_group("cholesky");
    g.sample_size(20);
    g.throughput(Throughput::Elements(SAMPLES as u64));
    for n in sizes() {
        let case = seeded_case(n, SAMPLES, false, 42);
        let ms = mass_matrix(&case.chain, &case.theta, Coordinates::Absolute, Parallelism::Sequential).unwrap();
        let rhs: Vec<f64> = (0..SAMPLES * n).map(|i| (i as f64 * 0.37).sin()).collect();
        // The matrices in lane layout: per block, entry e of lane l = sample 4 · block + l.
        let blocks: Vec<(Vec<F>, Vec<F>)> = (0..SAMPLES / LANES)
            .map(|blk| {
                let m = (0..n * n).map(|e| F::from_fn(|l| ms[(blk * LANES + l) * n * n + e])).collect();
                let b = (0..n).map(|k| F::from_fn(|l| rhs[(blk * LANES + l) * n + k])).collect();
                (m, b)
            })
            .collect();
        // Both paths solve the same systems: check the first block before timing.
        {
            let mut ws = Workspace::<F>::new(&case.chain);
            ws.mm = blocks[0].0.clone();
            ws.rhs[..n].copy_from_slice(&blocks[0].1);
            factor_and_solve(&mut ws, &case.chain, 0, LANES).unwrap();
            let m = &ms[..n * n];
            let a = Mat::<f64>::from_fn(n, n, |i, j| m[i * n + j]);
            let mut x = Mat::<f64>::from_fn(n, 1, |i, _| rhs[i]);
            let mut mem = MemBuffer::new(factor::cholesky_in_place_scratch::<f64>(n, Par::Seq, Default::default()));
            let mut l = a.clone();
            factor::cholesky_in_place(
                l.as_mut(),
                Default::default(),
                Par::Seq,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .unwrap();
            solve::solve_in_place_with_conj(l.as_ref(), Conj::No, x.as_mut(), Par::Seq, MemStack::new(&mut mem));
            for k in 0..n {
                let (p, q) = (ws.rhs[k].get(0), x[(k, 0)]);
                assert!((p - q).abs() <= 1e-9 * (1.0 + q.abs()), "n = {n}: lanes {p} vs faer {q}");
            }
        }
        // The kernel's inputs for the O(n) solve: link directions and centre-of-mass offsets.
        let mu = suffix_masses(&case.chain);
        let geometry: Vec<(Vec<_>, Vec<_>)> = (0..SAMPLES / LANES)
            .map(|blk| {
                let mut ws = Workspace::<F>::new(&case.chain);
                for i in 0..n {
                    ws.th[i] = F::from_fn(|l| case.theta[(blk * LANES + l) * n + i]);
                }
                body_loads::positions(&mut ws, &case.chain);
                for i in 1..=n {
                    ws.r[i] = kinematics::offset(ws.u[i], case.chain.coms()[i]);
                }
                (ws.u.clone(), ws.r.clone())
            })
            .collect();
        g.bench_function(BenchmarkId::new("chain", n), |b| {
            let mut ws = Workspace::<F>::new(&case.chain);
            b.iter(|| {
                for (blk, ((u, r), (_, rhs))) in geometry.iter().zip(&blocks).enumerate() {
                    ws.u.copy_from_slice(u);
                    ws.r.copy_from_slice(r);
                    ws.rhs[..n].copy_from_slice(rhs);
                    solve_chain(&mut ws, &case.chain, &mu, blk * LANES, LANES).unwrap();
                    black_box(&ws.rhs);
                }
            })
        });
        g.bench_function(BenchmarkId::new("dense_lanes", n), |b| {
            let mut ws = Workspace::<F>::new(&case.chain);
            ws.mm = vec![F::zero(); n * n];
            b.iter(|| {
                for (blk, (m, r)) in blocks.iter().enumerate() {
                    ws.mm.copy_from_slice(m);
                    ws.rhs[..n].copy_from_slice(r);
                    factor_and_solve(&mut ws, &case.chain, blk * LANES, LANES).unwrap();
                    black_box(&ws.rhs);
                }
            })
        });
        g.bench_function(BenchmarkId::new("faer", n), |b| {
            let mut a = Mat::<f64>::zeros(n, n);
            let mut x = Mat::<f64>::zeros(n, 1);
            let req = factor::cholesky_in_place_scratch::<f64>(n, Par::Seq, Default::default());
            let mut mem = MemBuffer::new(req);
            b.iter(|| {
                for s in 0..SAMPLES {
                    let m = &ms[s * n * n..(s + 1) * n * n];
                    for i in 0..n {
                        for j in 0..n {
                            a[(i, j)] = m[i * n + j];
                        }
                        x[(i, 0)] = rhs[s * n + i];
                    }
                    let stack = MemStack::new(&mut mem);
                    factor::cholesky_in_place(a.as_mut(), Default::default(), Par::Seq, stack, Default::default())
                        .unwrap();
                    let stack = MemStack::new(&mut mem);
                    solve::solve_in_place_with_conj(a.as_ref(), Conj::No, x.as_mut(), Par::Seq, stack);
                    black_box(&x);
                }
            })
        });
    }
    g.finish();
}

/// A thigh–shank–foot leg with nine muscles and a ground contact on the foot.
fn leg_with_nine_muscles() -> Chain {
    let muscles = [
        ("iliopsoas", 0, [0.05, 0.02], 1, [0.08, 0.02]),
        ("gluteus_maximus", 0, [-0.08, -0.02], 1, [0.1, -0.03]),
        ("rectus_femoris", 0, [0.04, 0.03], 2, [0.06, 0.035]),
        ("hamstrings", 0, [-0.07, -0.05], 2, [0.025, -0.03]),
        ("vastus_lateralis", 1, [0.2, 0.03], 2, [0.06, 0.035]),
        ("biceps_femoris_short", 1, [0.25, -0.02], 2, [0.03, -0.03]),
        ("gastrocnemius", 1, [0.41, -0.025], 3, [-0.05, -0.03]),
        ("soleus", 2, [0.12, -0.02], 3, [-0.05, -0.03]),
        ("tibialis_anterior", 2, [0.15, 0.02], 3, [0.06, 0.02]),
    ];
    Chain::new(ChainSpec {
        links: vec![
            Link::new("thigh", 0.43, 7.5, [0.19, 0.0], 0.14),
            Link::new("shank", 0.43, 3.5, [0.19, 0.0], 0.05),
            Link::new("foot", 0.16, 1.1, [0.08, 0.0], 0.006),
        ],
        muscles: muscles.iter().map(|&(name, a, pa, b, pb)| Muscle::new(name, (a, pa), (b, pb))).collect(),
        contacts: vec![Contact::new("ground", 3, [0.16, -0.02])],
        ..Default::default()
    })
    .expect("valid leg")
}

/// The induced analysis against forward dynamics and inverse dynamics (with and without the
/// contributions) on the same leg and samples, one thread, N = 10⁵.
fn induced_analysis(c: &mut Criterion) {
    const N: usize = 100_000;
    let chain = leg_with_nine_muscles();
    let (n, m, nc) = (chain.n_links(), chain.n_muscles(), chain.n_contacts());
    let mut x = 0.1f64;
    let mut next = || {
        // A fixed sequence of postures around a landing-like one, and tensions.
        x = (x * 3.7 + 0.13).fract();
        x
    };
    let theta: Vec<f64> =
        (0..N).flat_map(|_| [-0.96 + 0.2 * next(), -1.92 + 0.2 * next(), -0.44 + 0.2 * next()]).collect();
    let theta_dot: Vec<f64> = (0..N * n).map(|_| 0.5 * (next() - 0.5)).collect();
    let theta_ddot: Vec<f64> = (0..N * n).map(|_| 20.0 * (next() - 0.5)).collect();
    let tension: Vec<f64> = (0..N * m).map(|_| 1000.0 * next()).collect();
    let ground: Vec<f64> = (0..N * nc * 2).map(|i| if i % 2 == 0 { 50.0 * next() } else { 900.0 * next() }).collect();
    let mut g = c.benchmark_group("induced");
    g.sample_size(10);
    g.throughput(Throughput::Elements(N as u64));
    let state = Inputs::state(&theta, &theta_dot).muscle_forces(&tension);
    for constraints in [&[0usize][..], &[][..]] {
        let name = if constraints.is_empty() { "all_sources_free" } else { "all_sources_one_constraint" };
        let d = jointload::induced::dims(&chain, n, constraints);
        let mut bufs: Vec<Vec<f64>> = INDUCED.iter().map(|o| vec![0.0; N * o.per_sample(&d)]).collect();
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut out = Buffers::new();
                for (&o, buf) in INDUCED.iter().zip(bufs.iter_mut()) {
                    out.set(o, Some(buf.as_mut_slice()));
                }
                induced_into(&chain, &state, constraints, None, Parallelism::Sequential, out).unwrap()
            })
        });
    }
    let mut a = vec![0.0; N * n];
    g.bench_function("forward_dynamics", |b| {
        b.iter(|| forward_dynamics_into(&chain, &state, Parallelism::Sequential, &mut a).unwrap())
    });
    let full = Inputs::new(&theta, &theta_dot, &theta_ddot).muscle_forces(&tension).contact_forces(&ground);
    let options = Options { parallelism: Parallelism::Sequential, ..Default::default() };
    let mut totals = jointload::Outputs::zeros(N, n);
    g.bench_function("inverse_dynamics", |b| {
        b.iter(|| inverse_dynamics_into(&chain, &full, &options, totals.as_mut()).unwrap())
    });
    let d = jointload::contributions::dims(&chain, n);
    let mut parts: Vec<Vec<f64>> = CONTRIBUTIONS.iter().map(|o| vec![0.0; N * o.per_sample(&d)]).collect();
    g.bench_function("inverse_dynamics_with_contributions", |b| {
        b.iter(|| {
            inverse_dynamics_into(&chain, &full, &options, totals.as_mut()).unwrap();
            let mut out = Buffers::new();
            for (&o, buf) in CONTRIBUTIONS.iter().zip(parts.iter_mut()) {
                out.set(o, Some(buf.as_mut_slice()));
            }
            contributions_into(&chain, &full, &options, None, out).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, algorithms, cholesky, induced_analysis);
criterion_main!(benches);
