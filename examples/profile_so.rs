//! Where static optimisation's time goes: the whole call against its inverse dynamics and
//! moment arms alone, on a smooth trajectory (`cargo run --release --example profile_so`).

use std::time::Instant;

use jointload::dynamics::moment_arms;
use jointload::optimisation::{static_optimization, Settings};
use jointload::{inverse_dynamics, Chain, ChainSpec, Inputs, Link, Muscle, Options, Parallelism};

fn chain(joints: usize) -> Chain {
    let links =
        (0..joints).map(|i| Link::new(format!("l{}", i + 1), 0.4, 4.0 - 0.3 * i as f64, [0.18, 0.01], 0.05)).collect();
    let mut muscles = Vec::new();
    for k in 1..=joints {
        let x = if k > 1 { 0.25 } else { 0.0 };
        muscles.push(Muscle::new(format!("a{k}"), (k - 1, [x, 0.04]), (k, [0.06, 0.035])).with_max_force(3000.0));
        muscles
            .push(Muscle::new(format!("p{k}"), (k - 1, [x * 0.8, -0.05]), (k, [0.05, -0.03])).with_max_force(2500.0));
        let d = (k + 1).min(joints);
        let (a, b) = if d == k { (k.saturating_sub(2), k) } else { (k - 1, d) };
        muscles.push(Muscle::new(format!("b{k}"), (a, [0.15, -0.04]), (b, [0.05, -0.025])).with_max_force(1500.0));
    }
    Chain::new(ChainSpec { links, muscles, ..Default::default() }).unwrap()
}

fn main() {
    let only: Option<usize> = std::env::var("JOINTS").ok().and_then(|v| v.parse().ok());
    for joints in [3, 9].into_iter().filter(|j| only.is_none_or(|o| o == *j)) {
        let ch = chain(joints);
        let n_samples: usize = std::env::var("N").ok().and_then(|v| v.parse().ok()).unwrap_or(100_000);
        let (mut th, mut thd, mut thdd) = (vec![], vec![], vec![]);
        for s in 0..n_samples {
            let t = 10.0 * s as f64 / n_samples as f64;
            for i in 0..joints {
                let w = 2.0 * std::f64::consts::PI;
                let ph = w * t + 0.7 * i as f64;
                th.push(-std::f64::consts::FRAC_PI_2 + 0.25 * ph.sin());
                thd.push(0.25 * w * ph.cos());
                thdd.push(-0.25 * w * w * ph.sin());
            }
        }
        let inputs = Inputs::new(&th, &thd, &thdd);
        let reserves = vec![200.0; joints];
        let settings =
            Settings { reserves: Some(&reserves), parallelism: Parallelism::Sequential, ..Default::default() };
        let time = |f: &dyn Fn()| {
            let mut best = f64::INFINITY;
            for _ in 0..3 {
                let t0 = Instant::now();
                f();
                best = best.min(t0.elapsed().as_secs_f64());
            }
            best / n_samples as f64 * 1e9
        };
        let so = time(&|| {
            std::hint::black_box(static_optimization(&ch, &inputs, &settings).unwrap());
        });
        let one = Options { parallelism: Parallelism::Sequential, ..Default::default() };
        let id = time(&|| {
            std::hint::black_box(inverse_dynamics(&ch, &inputs, &one).unwrap());
        });
        let arms = time(&|| {
            std::hint::black_box(moment_arms(&ch, &th, Parallelism::Sequential).unwrap());
        });
        println!(
            "{joints} joints: static optimisation {so:.0} ns/sample; inverse dynamics {id:.0}; moment arms {arms:.0}"
        );
    }
}
