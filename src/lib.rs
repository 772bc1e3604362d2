//! Shared fixtures for the workspace-level tests and benchmarks: random chains with their
//! per-sample inputs (proptest strategies), and the sample models of the docs.

use jointload::{Base, Chain, ChainSpec, Contact, Inputs, Link, Muscle, PointFrame};
use proptest::prelude::*;

pub mod fuzzing;

/// A chain and owned, row-major inputs for `n_samples` samples.
#[derive(Debug, Clone)]
pub struct Case {
    /// The chain.
    pub chain: Chain,
    /// Number of samples.
    pub n_samples: usize,
    /// `N × n` absolute angles.
    pub theta: Vec<f64>,
    /// `N × n` angular velocities.
    pub theta_dot: Vec<f64>,
    /// `N × n` angular accelerations.
    pub theta_ddot: Vec<f64>,
    /// `N × M` tensions.
    pub muscle_forces: Vec<f64>,
    /// `N × C × 2` contact forces.
    pub contact_forces: Vec<f64>,
    /// `N × C × 2` contact points in the contact's body frame, if per-sample points are used.
    pub contact_points: Option<Vec<f64>>,
    /// `N × C` free moments.
    pub contact_moments: Vec<f64>,
    /// `N × 2` base accelerations, if any.
    pub base_acceleration: Option<Vec<f64>>,
}

impl Case {
    /// The inputs as views.
    pub fn inputs(&self) -> Inputs<'_> {
        let mut i = Inputs::new(&self.theta, &self.theta_dot, &self.theta_ddot)
            .muscle_forces(&self.muscle_forces)
            .contact_forces(&self.contact_forces)
            .contact_moments(&self.contact_moments);
        if let Some(p) = &self.contact_points {
            i = i.contact_points(p, PointFrame::Link);
        }
        if let Some(a) = &self.base_acceleration {
            i = i.base_acceleration(a);
        }
        i
    }
}

/// Random non-slender link parameters: lengths 0.05–1 m, masses 0.1–10 kg, centres of mass
/// off the link axis, inertias ≥ 0.
pub fn arb_link(i: usize) -> impl Strategy<Value = Link> {
    (0.05f64..1.0, 0.1f64..10.0, -0.3f64..1.0, -0.2f64..0.2, 0.0f64..0.5).prop_map(move |(l, m, cx, cy, ic)| {
        Link::new(format!("link{}", i + 1), l, m, [cx * l, cy * l], ic * m * l * l / 12.0 + 1e-4 * (i as f64))
    })
}

/// A point in a body frame of size about 1 m.
fn arb_point() -> impl Strategy<Value = [f64; 2]> {
    (-0.6f64..1.0, -0.3f64..0.3).prop_map(|(x, y)| [x, y])
}

/// A random chain with `n` in `1..=max_n` links, base mass ≥ 0, muscles spanning 1..n joints
/// (some attached to the base), and several contacts per body (the base included).
pub fn arb_chain(max_n: usize) -> impl Strategy<Value = Chain> {
    (1..=max_n)
        .prop_flat_map(|n| {
            let links = (0..n).map(arb_link).collect::<Vec<_>>();
            let muscles = prop::collection::vec(
                (0..=n, 1..=n, arb_point(), arb_point()).prop_map(move |(a, span, pa, pb)| {
                    let b = (a + span).min(n);
                    let a = if a == b { b - 1 } else { a };
                    (a, b, pa, pb)
                }),
                0..=(n + 2),
            );
            let contacts = prop::collection::vec((0..=n, arb_point()), 0..=(2 * n + 1));
            (Just(n), links, 0.0f64..20.0, muscles, contacts, -12.0f64..12.0, -12.0f64..0.0)
        })
        .prop_map(|(_n, links, m0, muscles, contacts, gx, gy)| {
            let muscles = muscles
                .into_iter()
                .enumerate()
                .map(|(i, (a, b, pa, pb))| {
                    // Alternate which end is called the origin, so both orders are exercised.
                    if i % 2 == 0 {
                        Muscle::new(format!("m{i}"), (a, pa), (b, pb))
                    } else {
                        Muscle::new(format!("m{i}"), (b, pb), (a, pa))
                    }
                })
                .collect();
            let contacts =
                contacts.into_iter().enumerate().map(|(i, (b, p))| Contact::new(format!("c{i}"), b, p)).collect();
            Chain::new(ChainSpec {
                links,
                base: Base::new("ground", m0, [0.1, -0.2]),
                muscles,
                contacts,
                gravity: [gx, gy],
                metadata: Default::default(),
            })
            .expect("generated chains are valid")
        })
}

fn arb_vec(len: usize, lo: f64, hi: f64) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(lo..hi, len)
}

/// A random chain with random states and loads for `n_samples` samples.
pub fn arb_case(max_n: usize, n_samples: usize) -> impl Strategy<Value = Case> {
    arb_chain(max_n).prop_flat_map(move |chain| {
        let n = chain.n_links();
        let m = chain.n_muscles();
        let c = chain.n_contacts();
        let s = n_samples;
        (
            Just(chain),
            arb_vec(s * n, -std::f64::consts::PI, std::f64::consts::PI),
            arb_vec(s * n, -5.0, 5.0),
            arb_vec(s * n, -30.0, 30.0),
            arb_vec(s * m, 0.0, 500.0),
            arb_vec(s * c * 2, -200.0, 200.0),
            prop::option::of(arb_vec(s * c * 2, -0.5, 1.0)),
            arb_vec(s * c, -20.0, 20.0),
            prop::option::of(arb_vec(s * 2, -8.0, 8.0)),
        )
            .prop_map(move |(chain, th, thd, thdd, t, f, p, mo, a)| Case {
                chain,
                n_samples: s,
                theta: th,
                theta_dot: thd,
                theta_ddot: thdd,
                muscle_forces: t,
                contact_forces: f,
                contact_points: p,
                contact_moments: mo,
                base_acceleration: a,
            })
    })
}

/// A fixed, dependency-free stream of numbers (SplitMix64), so that seeded inputs never
/// change.
pub struct Stream(u64);

impl Stream {
    pub fn new(seed: u64) -> Stream {
        Stream(seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407))
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform in 0..n.
    pub fn below(&mut self, n: usize) -> usize {
        ((self.unit() * n as f64) as usize).min(n - 1)
    }
}

/// A seeded, deterministic case for benchmarks: `n` links, `n_samples` samples, with or
/// without one muscle per joint pair and one contact per link.
pub fn seeded_case(n: usize, n_samples: usize, loads: bool, seed: u64) -> Case {
    let mut stream = Stream::new(seed);
    let mut next = move || stream.unit();
    let links: Vec<Link> = (0..n)
        .map(|i| {
            let l = 0.1 + 0.4 * next();
            Link::new(format!("link{}", i + 1), l, 0.5 + 5.0 * next(), [0.45 * l, 0.05 * l * (next() - 0.5)], 0.01)
        })
        .collect();
    let (muscles, contacts) = if loads {
        (
            (0..n)
                .map(|i| Muscle::new(format!("m{i}"), (i, [0.05, 0.02]), ((i + 2).min(n), [0.03, -0.01])))
                .filter(|m| m.origin.link != m.insertion.link)
                .collect(),
            (1..=n).map(|i| Contact::new(format!("c{i}"), i, [0.05, 0.0])).collect(),
        )
    } else {
        (Vec::new(), Vec::new())
    };
    let chain = Chain::new(ChainSpec { links, muscles, contacts, ..Default::default() }).expect("valid chain");
    let (m, c) = (chain.n_muscles(), chain.n_contacts());
    let mut v = |len: usize, scale: f64, offset: f64| (0..len).map(|_| offset + scale * next()).collect::<Vec<_>>();
    Case {
        n_samples,
        theta: v(n_samples * n, 6.0, -3.0),
        theta_dot: v(n_samples * n, 10.0, -5.0),
        theta_ddot: v(n_samples * n, 60.0, -30.0),
        muscle_forces: v(n_samples * m, 300.0, 0.0),
        contact_forces: v(n_samples * c * 2, 100.0, -50.0),
        contact_points: None,
        contact_moments: v(n_samples * c, 2.0, -1.0),
        base_acceleration: None,
        chain,
    }
}
