//! The vectorised kernel against the scalar reference kernel, and its sine and cosine
//! against the C library's.

use jointload::inverse_dynamics::{BlockScratch, Kernel as BlockKernel};
use jointload::lanes::{sin_cos, Isa, F, LANES};
use jointload::{inverse_dynamics_scalar_into, Formulation, Options, Outputs, Parallelism};
use jointload_suite::arb_case;
use proptest::prelude::*;

/// Distance in units in the last place of `reference` (at least the spacing at 2^-1074).
fn ulps(x: f64, reference: f64) -> f64 {
    if x == reference {
        return 0.0;
    }
    let spacing = f64::from_bits(reference.abs().to_bits() + 1) - reference.abs();
    (x - reference).abs() / spacing.max(f64::MIN_POSITIVE)
}

#[test]
fn sin_cos_is_within_two_ulps_of_the_library() {
    let mut worst: f64 = 0.0;
    let mut xs: Vec<f64> = vec![0.0, -0.0, 1e-300, -1e-8, 0.5, 1.0, 3.0, 7e5, -7.9e5, 8e5, 1e9, -3e15];
    xs.extend((0..40).map(|k| k as f64 * std::f64::consts::FRAC_PI_4));
    xs.extend((0..20000).map(|i| (i as f64 - 10000.0) * 0.0123456789));
    xs.extend((0..2000).map(|i| (i as f64 * 7.77).powi(2) - 1e5));
    for chunk in xs.chunks(LANES) {
        let mut lanes = [0.0; LANES];
        lanes[..chunk.len()].copy_from_slice(chunk);
        let (s, c) = sin_cos(F(lanes));
        for (i, &x) in chunk.iter().enumerate() {
            let (rs, rc) = x.sin_cos();
            // Near a zero of sin or cos the library's own result is only good to about one
            // unit at the scale of 1, so compare there on that scale.
            let es = ulps(s.0[i], rs).min((s.0[i] - rs).abs() / f64::EPSILON * 2.0);
            let ec = ulps(c.0[i], rc).min((c.0[i] - rc).abs() / f64::EPSILON * 2.0);
            worst = worst.max(es).max(ec);
            assert!(es <= 2.0 && ec <= 2.0, "x = {x}: sin {} vs {rs}, cos {} vs {rc}", s.0[i], c.0[i]);
        }
    }
    for (i, special) in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY].into_iter().enumerate() {
        let mut lanes = [0.0; LANES];
        lanes[i % LANES] = special;
        let (s, c) = sin_cos(F(lanes));
        assert!(s.0[i % LANES].is_nan() && c.0[i % LANES].is_nan());
        assert_eq!((s.0[(i + 1) % LANES], c.0[(i + 1) % LANES]), (0.0, 1.0));
    }
    eprintln!("worst sin/cos error: {worst:.3} ulp");
}

fn simd(case: &jointload_suite::Case, f: Formulation, isa: Isa) -> Outputs {
    let mut out = Outputs::zeros(case.n_samples, case.chain.n_links());
    let inputs = case.inputs();
    let k = BlockKernel::with_isa(&case.chain, &inputs, f, isa).unwrap();
    k.run(&mut BlockScratch::new(&case.chain), 0, case.n_samples, out.as_mut()).unwrap();
    out
}

fn scalar(case: &jointload_suite::Case, f: Formulation) -> Outputs {
    let mut out = Outputs::zeros(case.n_samples, case.chain.n_links());
    let o = Options { formulation: f, parallelism: Parallelism::Sequential };
    inverse_dynamics_scalar_into(&case.chain, &case.inputs(), &o, out.as_mut()).unwrap();
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Every output of the vectorised kernel equals the scalar kernel's to a few ulps of the
    /// magnitudes summed (the two differ only in their sine and cosine), for batch sizes that
    /// are not multiples of the block; every instruction set gives the same bits.
    #[test]
    fn vectorised_kernel_matches_the_scalar_kernel(case in arb_case(12, 19)) {
        for f in [Formulation::Distal, Formulation::Proximal] {
            let reference = scalar(&case, f);
            let base = simd(&case, f, Isa::Baseline);
            for isa in [Isa::Avx2, Isa::Avx512] {
                prop_assert_eq!(&simd(&case, f, isa), &base);
            }
            let scale = 1.0 + reference.joint_force.iter().chain(&reference.joint_torque).fold(0.0f64, |a, b| a.max(b.abs()));
            let pairs = [
                (&base.joint_torque, &reference.joint_torque),
                (&base.joint_force, &reference.joint_force),
                (&base.spanning_muscle_force, &reference.spanning_muscle_force),
                (&base.intersegmental_force, &reference.intersegmental_force),
                (&base.muscle_torque, &reference.muscle_torque),
                (&base.residual_torque, &reference.residual_torque),
                (&base.force_residual, &reference.force_residual),
                (&base.com_acceleration, &reference.com_acceleration),
            ];
            for (a, b) in pairs {
                for (x, y) in a.iter().zip(b.iter()) {
                    prop_assert!((x - y).abs() <= 1e-14 * scale * case.chain.n_links() as f64, "{} vs {}", x, y);
                }
            }
        }
    }
}

/// A scratch keeps nothing of an earlier batch: after a batch with muscle tensions, a batch
/// without any (on the same scratch, as a worker thread reuses it) gives the bits that a
/// fresh scratch gives, and so does a batch whose tensions are all zero.
#[test]
fn a_reused_scratch_forgets_the_previous_muscle_loads() {
    let case = jointload_suite::seeded_case(5, 9, true, 7);
    assert!(case.chain.n_muscles() > 0 && case.muscle_forces.iter().any(|&t| t > 0.0));
    let zeros = vec![0.0; case.muscle_forces.len()];
    let without = jointload::Inputs::new(&case.theta, &case.theta_dot, &case.theta_ddot);
    let zero_tension = without.muscle_forces(&zeros);
    let run = |inputs: &jointload::Inputs<'_>, sc: &mut BlockScratch| {
        let mut out = Outputs::zeros(case.n_samples, case.chain.n_links());
        let k = BlockKernel::new(&case.chain, inputs, Formulation::Distal).unwrap();
        k.run(sc, 0, case.n_samples, out.as_mut()).unwrap();
        out
    };
    for later in [&without, &zero_tension] {
        let fresh = run(later, &mut BlockScratch::new(&case.chain));
        let mut reused = BlockScratch::new(&case.chain);
        let loaded = run(&case.inputs(), &mut reused);
        assert_ne!(loaded.joint_force, fresh.joint_force, "the muscles must change the joint forces");
        assert_eq!(run(later, &mut reused), fresh);
    }
}

/// A kernel run over part of its batch (as the batched driver runs chunks) writes exactly
/// those samples: into buffers that hold only them, the rows of a run over the whole batch.
#[test]
fn a_kernel_run_over_part_of_the_batch_gives_those_rows() {
    let case = jointload_suite::seeded_case(3, 11, true, 3);
    let n = case.chain.n_links();
    let inputs = case.inputs();
    let k = BlockKernel::new(&case.chain, &inputs, Formulation::Distal).unwrap();
    let mut whole = Outputs::zeros(case.n_samples, n);
    k.run(&mut BlockScratch::new(&case.chain), 0, case.n_samples, whole.as_mut()).unwrap();
    let (start, end) = (3, 9);
    let mut part = Outputs::zeros(end - start, n);
    k.run(&mut BlockScratch::new(&case.chain), start, end, part.as_mut()).unwrap();
    assert_eq!(part.joint_torque, whole.joint_torque[start * n..end * n]);
    assert_eq!(part.joint_force, whole.joint_force[start * n * 2..end * n * 2]);
}

/// A thread keeps its last scratch for the next call, but only for a chain of the same
/// shape: calls alternating between chains of different link and muscle counts give, on one
/// thread, the bits each gives on a thread of its own.
#[test]
fn the_scratch_a_thread_keeps_serves_only_a_chain_of_its_shape() {
    let case = jointload_suite::seeded_case(3, 5, true, 11);
    let m = case.chain.n_muscles();
    assert!(m >= 2, "the case needs muscles to drop");
    let mut spec = case.chain.spec().clone();
    spec.muscles.truncate(1);
    let few = jointload::Chain::new(spec).unwrap();
    let first: Vec<f64> = case.muscle_forces.chunks(m).map(|row| row[0]).collect();
    let motion = || jointload::Inputs::new(&case.theta, &case.theta_dot, &case.theta_ddot);
    let (many_in, few_in) = (motion().muscle_forces(&case.muscle_forces), motion().muscle_forces(&first));
    let seq = Options { parallelism: Parallelism::Sequential, ..Default::default() };
    let solve = |chain: &jointload::Chain, inputs: &jointload::Inputs<'_>| {
        jointload::inverse_dynamics(chain, inputs, &seq).unwrap()
    };
    let alone = |chain, inputs| std::thread::scope(|s| s.spawn(|| solve(chain, inputs)).join().unwrap());
    // Two links and, as `few`, one muscle.
    let two = jointload_suite::seeded_case(2, 5, true, 12);
    let mut spec = two.chain.spec().clone();
    spec.muscles.truncate(1);
    let short = jointload::Chain::new(spec).unwrap();
    let two_first: Vec<f64> = two.muscle_forces.chunks(two.chain.n_muscles()).map(|row| row[0]).collect();
    let short_in = jointload::Inputs::new(&two.theta, &two.theta_dot, &two.theta_ddot).muscle_forces(&two_first);
    let (want_few, want_many) = (alone(&few, &few_in), alone(&case.chain, &many_in));
    let want_short = alone(&short, &short_in);
    assert_ne!(want_few.joint_force, want_many.joint_force, "the muscles must change the joint forces");
    // On a thread of its own, so that the first call finds no scratch; the short chain first,
    // so that a longer one could be handed its smaller scratch.
    std::thread::scope(|s| {
        s.spawn(|| {
            for _ in 0..2 {
                assert_eq!(solve(&short, &short_in), want_short);
                assert_eq!(solve(&few, &few_in), want_few);
                assert_eq!(solve(&case.chain, &many_in), want_many);
            }
        })
        .join()
        .unwrap()
    });
}

/// The cosine's 1 − z/2 is summed with its rounding error carried (w = 1 − z/2, then
/// w + ((1 − w) − z/2) + …, as in the fdlibm kernel): without it every result stays within an
/// ulp, but more of them are off by one (the sine too: it is the cosine's polynomial in odd
/// quadrants). Over 400,000 points of ±2,469 rad the mean distance from the library's results
/// is 0.161 ulp for the cosine and 0.159 for the sine, measured; with w = 1 + z/2, the same
/// sum in exact arithmetic, it is 0.198 and 0.197.
#[test]
fn sin_cos_keeps_the_rounding_of_the_cosine_s_leading_terms() {
    let xs: Vec<f64> = (0..400_000).map(|i| (i as f64 - 200_000.0) * 0.0123456789).collect();
    let (mut sum_s, mut sum_c) = (0.0, 0.0);
    for chunk in xs.chunks(LANES) {
        let (s, c) = sin_cos(F(chunk.try_into().unwrap()));
        for (i, &x) in chunk.iter().enumerate() {
            let (rs, rc) = x.sin_cos();
            sum_s += ulps(s.0[i], rs).min(1.0);
            sum_c += ulps(c.0[i], rc).min(1.0);
        }
    }
    let (mean_s, mean_c) = (sum_s / xs.len() as f64, sum_c / xs.len() as f64);
    eprintln!("mean distance from the library: sin {mean_s:.4} ulp, cos {mean_c:.4} ulp");
    assert!(mean_c < 0.18 && mean_s < 0.18, "sin {mean_s} ulp, cos {mean_c} ulp");
}
