//! The fuzz targets' bodies (`fuzz/`, cargo-fuzz on nightly), kept here so that the tests can
//! replay the fuzzers' corpus on the stable toolchain (`tests/fuzz_corpus.rs`).

use jointload::dynamics::{mass_matrix, Coordinates};
use jointload::optimisation::{static_optimization, Settings};
use jointload::{
    contributions, forward_dynamics, induced, inverse_dynamics, Base, Chain, ChainSpec, Contact, Formulation, Inputs,
    Link, Muscle, Options, Parallelism, PointFrame,
};

/// Any bytes as a model's JSON: reading never panics, and a model that reads writes back to
/// JSON that reads as the same model.
pub fn model_json(data: &[u8]) {
    if let Ok(chain) = serde_json::from_slice::<Chain>(data) {
        let json = serde_json::to_string(&chain).expect("a valid model serialises");
        let back: Chain = serde_json::from_str(&json).expect("its own JSON reads back");
        assert_eq!(back, chain);
    }
}

struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn byte(&mut self) -> u8 {
        let (b, rest) = self.0.split_first().map(|(b, r)| (*b, r)).unwrap_or((0, &[]));
        self.0 = rest;
        b
    }
    /// Any f64 bit pattern (NaN, infinities, subnormals, huge) — or, one time in two, a tame
    /// number, so that chains that validate are common.
    fn number(&mut self) -> f64 {
        let mut raw = [0u8; 8];
        for r in &mut raw {
            *r = self.byte();
        }
        let x = f64::from_le_bytes(raw);
        if raw[0] & 1 == 0 {
            (u32::from_le_bytes([raw[1], raw[2], raw[3], raw[4]]) as f64 / u32::MAX as f64) * 2.0 - 0.5
        } else {
            x
        }
    }
    fn numbers(&mut self, k: usize) -> Vec<f64> {
        (0..k).map(|_| self.number()).collect()
    }
}

/// Any bytes as a chain and a batch of samples (shapes from the first bytes, every number any
/// f64 bit pattern): no algorithm panics, each returns a result or a typed error, and every
/// sample of an inverse-dynamics result is all finite or all NaN.
pub fn batch(data: &[u8]) {
    let mut b = Bytes(data);
    let n = 1 + (b.byte() % 5) as usize;
    let big_n = (b.byte() % 6) as usize;
    let m = (b.byte() % 4) as usize;
    let c = (b.byte() % 3) as usize;
    let links = (0..n)
        .map(|i| {
            let (l, mass, cx, cy, inertia) = (b.number(), b.number(), b.number(), b.number(), b.number());
            let link = Link::new(format!("l{i}"), l, mass, [cx, cy], inertia);
            if b.byte() % 4 == 0 {
                link.with_joint(format!("j{i}"))
            } else {
                link
            }
        })
        .collect();
    let muscles = (0..m)
        .map(|i| {
            let (o, ins) = ((b.byte() as usize) % (n + 1), (b.byte() as usize) % (n + 1));
            let muscle = Muscle::new(format!("m{i}"), (o, [b.number(), b.number()]), (ins, [b.number(), b.number()]));
            if b.byte() % 2 == 0 {
                muscle.with_max_force(b.number().abs() * 1000.0)
            } else {
                muscle
            }
        })
        .collect();
    let contacts = (0..c)
        .map(|i| Contact::new(format!("c{i}"), (b.byte() as usize) % (n + 1), [b.number(), b.number()]))
        .collect();
    let spec = ChainSpec {
        links,
        base: Base::new("base", b.number().abs(), [b.number(), b.number()]),
        muscles,
        contacts,
        gravity: [b.number(), b.number()],
        metadata: Default::default(),
    };
    let Ok(chain) = Chain::new(spec) else { return };
    let theta = b.numbers(big_n * n);
    let theta_dot = b.numbers(big_n * n);
    let theta_ddot = b.numbers(big_n * n);
    let tension = b.numbers(big_n * m);
    let forces = b.numbers(big_n * c * 2);
    let points = b.numbers(big_n * c * 2);
    let moments = b.numbers(big_n * c);
    let accel = b.numbers(big_n * 2);
    let torque = b.numbers(big_n * n);
    let frame = if b.byte() % 2 == 0 { PointFrame::Link } else { PointFrame::World };
    let mut inputs = Inputs::new(&theta, &theta_dot, &theta_ddot)
        .muscle_forces(&tension)
        .contact_forces(&forces)
        .contact_moments(&moments)
        .base_acceleration(&accel);
    if b.byte() % 2 == 0 {
        inputs.contact_points = Some(&points);
        inputs.contact_point_frame = frame;
    }
    let formulation = if b.byte() % 2 == 0 { Formulation::Distal } else { Formulation::Proximal };
    let options = Options { formulation, parallelism: Parallelism::Sequential };
    if let Ok(out) = inverse_dynamics(&chain, &inputs, &options) {
        // Every output, split into its samples.
        let all = [
            &out.joint_torque,
            &out.joint_force,
            &out.spanning_muscle_force,
            &out.intersegmental_force,
            &out.muscle_torque,
            &out.residual_torque,
            &out.force_residual,
            &out.com_acceleration,
        ];
        for s in 0..big_n {
            let mut sample = all.iter().flat_map(|o| {
                let per = o.len() / big_n;
                &o[s * per..(s + 1) * per]
            });
            let finite = sample.clone().all(|x| x.is_finite());
            assert!(finite || sample.all(|x| x.is_nan()), "sample {s} is partly NaN: {out:?}");
        }
    }
    let _ = contributions(&chain, &inputs, &options, None);
    let _ = mass_matrix(&chain, &theta, Coordinates::Absolute, Parallelism::Sequential);
    let state = Inputs { joint_torque: Some(&torque), theta_ddot: None, ..inputs };
    let _ = forward_dynamics(&chain, &state, Parallelism::Sequential);
    let constraints: Vec<usize> = if c > 0 && b.byte() % 2 == 0 { vec![0] } else { vec![] };
    let _ = induced(&chain, &state, &constraints, None, Parallelism::Sequential);
    let settings = Settings {
        exponent: 1.0 + (b.byte() % 3) as f64 * 0.5,
        parallelism: Parallelism::Sequential,
        ..Default::default()
    };
    let _ = static_optimization(&chain, &inputs, &settings);
}
