//! Times the vectorised sine/cosine alone: `cargo run --release --example profile_sincos`.
use jointload::lanes::{sin_cos, Lane, F, LANES};

/// The loop, compiled with AVX2 (the example must run on a CPU that has it).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run(xs: &[f64]) -> F {
    let mut acc = F::zero();
    for c in xs.chunks_exact(LANES) {
        let (s, co) = sin_cos(F(c.try_into().unwrap()));
        acc = acc + s + co;
    }
    acc
}

#[cfg(target_arch = "x86_64")]
fn main() {
    assert!(std::arch::is_x86_feature_detected!("avx2"), "this example needs AVX2");
    let xs: Vec<f64> = (0..1_000_000).map(|i| (i as f64) * 1e-5 - 5.0).collect();
    let t = std::time::Instant::now();
    let mut acc = 0.0;
    for _ in 0..20 {
        // SAFETY: AVX2 was detected above.
        acc += unsafe { run(&xs) }.0[0];
    }
    let ns = t.elapsed().as_nanos() as f64 / (20.0 * xs.len() as f64);
    println!("{ns:.2} ns per sin_cos ({acc})");
}

#[cfg(not(target_arch = "x86_64"))]
fn main() {}
