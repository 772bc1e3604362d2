//! Every bad model and bad input returns its typed error, naming what was wrong.

use jointload::{
    inverse_dynamics, inverse_dynamics_into, Base, Chain, ChainSpec, Contact, Error, ErrorKind, Inputs, Link, Muscle,
    Options, OutputsMut, Parallelism,
};

fn two_links() -> ChainSpec {
    ChainSpec {
        links: vec![Link::new("thigh", 0.45, 7.0, [0.2, 0.0], 0.1), Link::new("shank", 0.4, 3.0, [0.18, 0.01], 0.04)],
        base: Base::new("pelvis", 10.0, [0.0, 0.1]),
        muscles: vec![Muscle::new("rf", ("pelvis", [0.03, 0.05]), ("shank", [0.06, 0.03]))],
        contacts: vec![Contact::new("ankle", "shank", [0.38, 0.0])],
        gravity: [0.0, -9.81],
        metadata: Default::default(),
    }
}

fn model_error(edit: impl FnOnce(&mut ChainSpec)) -> Error {
    let mut spec = two_links();
    edit(&mut spec);
    let e = Chain::new(spec).expect_err("the model should be rejected");
    assert_eq!(e.kind(), ErrorKind::Model, "{e}");
    e
}

#[test]
fn every_bad_model_is_a_model_error_naming_the_item() {
    let e = model_error(|s| s.links.clear());
    assert_eq!(e, Error::NoLinks);

    let e = model_error(|s| s.links[1].mass = f64::NAN);
    assert!(matches!(&e, Error::NonFinite { argument, .. } if argument == "links[1].mass"), "{e}");
    let e = model_error(|s| s.links[0].com[1] = f64::INFINITY);
    assert!(matches!(&e, Error::NonFinite { argument, .. } if argument == "links[0].com[1]"), "{e}");
    let e = model_error(|s| s.gravity[0] = f64::NAN);
    assert!(e.to_string().starts_with("gravity[0]"), "{e}");
    let e = model_error(|s| s.muscles[0].insertion.point[0] = f64::NAN);
    assert!(e.to_string().starts_with("muscles[0].insertion.point[0]"), "{e}");

    for m in [0.0, -1.0] {
        let e = model_error(|s| s.links[1].mass = m);
        assert_eq!(e, Error::NonPositiveMass { argument: "links[1].mass".into(), found: m });
    }
    let e = model_error(|s| s.links[0].inertia = -0.1);
    assert_eq!(e, Error::Negative { argument: "links[0].inertia".into(), found: -0.1 });
    let e = model_error(|s| s.links[1].length = -0.4);
    assert_eq!(e, Error::Negative { argument: "links[1].length".into(), found: -0.4 });
    let e = model_error(|s| s.base.mass = -2.0);
    assert_eq!(e, Error::Negative { argument: "base.mass".into(), found: -2.0 });

    let e = model_error(|s| s.muscles[0].origin.link = "hip".into());
    match &e {
        Error::UnknownBody { argument, name, known } => {
            assert_eq!(argument, "muscles[0].origin");
            assert_eq!(name, "hip");
            assert_eq!(known, &["pelvis", "thigh", "shank"]);
        }
        _ => panic!("{e}"),
    }
    let e = model_error(|s| s.contacts[0].link = 3.into());
    assert_eq!(e, Error::BodyIndexOutOfRange { argument: "contacts[0].link".into(), max: 2, found: 3 });

    let e = model_error(|s| s.muscles[0].origin.link = 2.into());
    assert_eq!(e, Error::MuscleOnOneBody { index: 0, muscle: "rf".into(), body: "shank".into() });

    let e = model_error(|s| s.links[1].name = "pelvis".into());
    assert_eq!(e, Error::DuplicateName { kind: "bodies", name: "pelvis".into(), first: 0, second: 2 });
    let e = model_error(|s| s.muscles.push(s.muscles[0].clone()));
    assert_eq!(e, Error::DuplicateName { kind: "muscles", name: "rf".into(), first: 0, second: 1 });
    let e = model_error(|s| s.contacts.push(Contact::new("ankle", 1, [0.0, 0.0])));
    assert_eq!(e, Error::DuplicateName { kind: "contacts", name: "ankle".into(), first: 0, second: 1 });
}

/// Every bit of every number survives the JSON round trip, for numbers that need all 17
/// significant digits (serde_json parses floats exactly only with `float_roundtrip`).
#[test]
fn json_round_trips_are_bit_identical_for_arbitrary_numbers() {
    let mut state = 0x2545F4914F6CDD1Du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        // A positive finite double with random mantissa bits, spread over many magnitudes.
        f64::from_bits((state & 0x000F_FFFF_FFFF_FFFF) | ((1000 + (state >> 52) % 48) << 52))
    };
    for _ in 0..500 {
        let mut spec = two_links();
        for l in &mut spec.links {
            (l.length, l.mass, l.com, l.inertia) = (next(), next(), [next(), -next()], next());
        }
        spec.base.mass = next();
        spec.muscles[0].insertion.point = [next(), next()];
        spec.gravity = [next(), -next()];
        let chain = Chain::new(spec).unwrap();
        let back: Chain = serde_json::from_str(&serde_json::to_string(&chain).unwrap()).unwrap();
        assert_eq!(back, chain);
    }
}

#[test]
fn the_model_round_trips_through_json_and_is_validated_when_read() {
    let chain = Chain::new(two_links()).unwrap();
    let json = serde_json::to_string(&chain).unwrap();
    let back: Chain = serde_json::from_str(&json).unwrap();
    assert_eq!(back, chain);
    // A file with a massless link is refused on reading, with the model error's message.
    let bad = json.replace("\"mass\":7.0", "\"mass\":0.0");
    assert_ne!(bad, json);
    let e = serde_json::from_str::<Chain>(&bad).unwrap_err();
    assert!(e.to_string().contains("links[0].mass: expected a mass > 0 kg, found 0"), "{e}");
}

#[test]
fn metadata_is_kept_with_the_model_and_absent_when_empty() {
    let plain = Chain::new(two_links()).unwrap();
    let json = serde_json::to_string(&plain).unwrap();
    assert!(!json.contains("metadata"), "{json}");
    let mut spec = two_links();
    spec.metadata.insert("side".into(), "left".into());
    spec.metadata.insert("model".into(), "lower_limb".into());
    let labelled = Chain::new(spec).unwrap();
    let json = serde_json::to_string(&labelled).unwrap();
    assert!(json.ends_with(r#""metadata":{"model":"lower_limb","side":"left"}}"#), "{json}");
    let back: Chain = serde_json::from_str(&json).unwrap();
    assert_eq!(back, labelled);
    assert_eq!(back.spec().metadata["side"], "left");
    // Labels count in equality: the same bodies with other labels are another model.
    assert_ne!(labelled, plain);
}

fn shape_error(r: jointload::Result<impl std::fmt::Debug>, argument: &str) -> Error {
    let e = r.expect_err("the input should be rejected");
    assert_eq!(e.kind(), ErrorKind::Shape, "{e}");
    match &e {
        Error::Shape { argument: a, .. } => assert_eq!(a, argument),
        _ => panic!("{e}"),
    }
    e
}

#[test]
fn every_bad_shape_is_a_shape_error_naming_the_argument() {
    let chain = Chain::new(two_links()).unwrap();
    let (th, thd, thdd) = (vec![0.1; 6], vec![0.0; 6], vec![0.0; 6]);
    let o = Options::default();
    let e = shape_error(inverse_dynamics(&chain, &Inputs::new(&th[..5], &thd[..5], &thdd[..5]), &o), "theta");
    assert_eq!(e.to_string(), "theta: expected a multiple of 2 values (samples x 2 links), found 5 values");
    let e = shape_error(inverse_dynamics(&chain, &Inputs::new(&th, &thd[..4], &thdd), &o), "theta_dot");
    assert_eq!(e.to_string(), "theta_dot: expected 6 values (3 samples x 2 links), found 4 values");
    shape_error(inverse_dynamics(&chain, &Inputs::new(&th, &thd, &thdd[..2]), &o), "theta_ddot");
    let base = Inputs::new(&th, &thd, &thdd);
    let two = [1.0, 2.0];
    shape_error(inverse_dynamics(&chain, &base.muscle_forces(&two), &o), "muscle_forces");
    shape_error(inverse_dynamics(&chain, &base.contact_forces(&two), &o), "contact_forces");
    shape_error(inverse_dynamics(&chain, &base.contact_points(&two, Default::default()), &o), "contact_points");
    shape_error(inverse_dynamics(&chain, &base.contact_moments(&two), &o), "contact_moments");
    shape_error(inverse_dynamics(&chain, &base.base_acceleration(&two), &o), "base_acceleration");

    let mut small = vec![0.0; 5];
    let out = OutputsMut::new().with(jointload::Output::JointTorque, &mut small);
    let e = shape_error(inverse_dynamics_into(&chain, &base, &o, out), "joint_torque");
    assert_eq!(e.to_string(), "joint_torque: expected 6 values (samples x links), found 5 values");
}

#[test]
fn bad_values_are_input_errors_naming_the_sample() {
    let chain = Chain::new(two_links()).unwrap();
    let (th, thd, thdd) = (vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6], vec![0.0; 6], vec![0.0; 6]);
    let o = Options::default();
    let t = [10.0, 0.0, -1.0];
    let e = inverse_dynamics(&chain, &Inputs::new(&th, &thd, &thdd).muscle_forces(&t), &o).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Input);
    assert_eq!(e, Error::NegativeTension { sample: 2, muscle: 0, name: "rf".into(), found: -1.0 });
    assert!(e.to_string().starts_with("muscle_forces: expected tensions >= 0 N, found -1 at sample 2"), "{e}");
    // With two muscles, the tensions are laid out samples x muscles: the sixth is sample 2's
    // second muscle.
    let mut spec = two_links();
    spec.muscles.push(Muscle::new("bf", ("pelvis", [-0.03, -0.05]), ("shank", [0.05, -0.02])));
    let two = Chain::new(spec).unwrap();
    let t = [10.0, 0.0, 0.0, 5.0, 0.0, -1.0];
    let e = inverse_dynamics(&two, &Inputs::new(&th, &thd, &thdd).muscle_forces(&t), &o).unwrap_err();
    assert_eq!(e, Error::NegativeTension { sample: 2, muscle: 1, name: "bf".into(), found: -1.0 });

    // A muscle between the base origin and a shank point that lands on it: with the thigh
    // pointing from J_1 and the shank folded back onto it, the shank point (0.45, 0) of the
    // shank frame sits at the origin when θ_2 = θ_1 + π.
    let mut spec = two_links();
    spec.muscles = vec![Muscle::new("folded", (0, [0.0, 0.0]), ("shank", [0.45, 0.0]))];
    let chain = Chain::new(spec).unwrap();
    let th = [0.3, 0.3 + 0.5, 0.3, 0.3 + std::f64::consts::PI];
    let z = [0.0; 4];
    let t = [5.0, 5.0];
    for p in [Parallelism::Sequential, Parallelism::Threads(2)] {
        let e = inverse_dynamics(&chain, &Inputs::new(&th, &z, &z).muscle_forces(&t), &Options { parallelism: p, ..o })
            .unwrap_err();
        assert_eq!(e.kind(), ErrorKind::Input);
        assert!(matches!(e, Error::CoincidentAttachments { sample: 1, muscle: 0, .. }), "{e}");
    }
    // With no tension the line of action is irrelevant and nothing is reported.
    assert!(inverse_dynamics(&chain, &Inputs::new(&th, &z, &z).muscle_forces(&[5.0, 0.0]), &o).is_ok());
    // Nor when the folded sample has a non-finite input: that sample is NaN, whatever its
    // geometry, and the other is computed.
    let thd = [0.0, 0.0, f64::NAN, 0.0];
    let out = inverse_dynamics(&chain, &Inputs::new(&th, &thd, &z).muscle_forces(&t), &o).unwrap();
    assert!(out.joint_torque[..2].iter().all(|x| x.is_finite()) && out.joint_torque[2..].iter().all(|x| x.is_nan()));

    let e = inverse_dynamics(&chain, &Inputs::new(&th, &z, &z), &Options { parallelism: Parallelism::Threads(0), ..o })
        .unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Input);
    assert!(e.to_string().starts_with("threads: expected a thread count >= 1, found 0"), "{e}");
}

#[test]
fn an_empty_batch_is_fine() {
    let chain = Chain::new(two_links()).unwrap();
    let out = inverse_dynamics(&chain, &Inputs::new(&[], &[], &[]), &Options::default()).unwrap();
    assert_eq!(out.n_samples, 0);
    assert!(out.joint_force.is_empty() && out.force_residual.is_empty());
}

/// The public kernels check what they are given instead of indexing out of bounds.
#[test]
fn kernels_called_directly_check_their_range_buffers_and_scratch() {
    use jointload::inverse_dynamics::{BlockScratch, Kernel, Scratch};
    use jointload::{Formulation, Outputs};
    let chain = Chain::new(two_links()).unwrap();
    let one =
        Chain::new(ChainSpec { links: vec![Link::new("a", 1.0, 1.0, [0.5, 0.0], 0.1)], ..Default::default() }).unwrap();
    let (th, z) = (vec![0.1; 6], vec![0.0; 6]);
    let inputs = Inputs::new(&th, &z, &z);
    let k = Kernel::new(&chain, &inputs, Formulation::Distal).unwrap();
    let mut out = Outputs::zeros(3, 2);
    let e = k.run(&mut BlockScratch::new(&chain), 2, 4, out.as_mut()).unwrap_err();
    assert_eq!(e.to_string(), "start..end: expected a range of samples within 0..3, found 2..4");
    let e = k.run(&mut BlockScratch::new(&one), 0, 3, out.as_mut()).unwrap_err();
    assert!(e.to_string().starts_with("scratch: expected scratch made for a chain of 2 links"), "{e}");
    let e = k.run(&mut BlockScratch::new(&chain), 0, 2, out.as_mut()).unwrap_err();
    assert!(e.to_string().starts_with("joint_torque: expected 4 values"), "{e}");
    assert!(k.run(&mut BlockScratch::new(&chain), 0, 3, out.as_mut()).is_ok());
    // A reversed range is refused; an empty one is a range of no samples, and writes nothing.
    let e = k.run(&mut BlockScratch::new(&chain), 2, 1, out.as_mut()).unwrap_err();
    assert_eq!(e.to_string(), "start..end: expected a range of samples within 0..3, found 2..1");
    let mut none = Outputs::zeros(0, 2);
    for at in [0, 1, 3] {
        assert!(k.run(&mut BlockScratch::new(&chain), at, at, none.as_mut()).is_ok(), "{at}..{at}");
    }
    let s = Kernel::new(&chain, &inputs, Formulation::Distal).unwrap();
    assert!(s.run_scalar(&mut Scratch::new(&one), 0, 3, out.as_mut()).is_err());
    assert!(Kernel::new(&chain, &Inputs::new(&th[..5], &z, &z), Formulation::Distal).is_err());
    // Out-of-range look-ups answer None.
    assert_eq!(chain.spanned_joints(1), None);
    assert_eq!(chain.body_name(3), None);
    assert_eq!(jointload::Source::Muscle(5).label(&chain), None);
    assert_eq!(jointload::Source::AngularVelocity(0).label(&chain), None);
}

/// When several samples of one block of four fail, every path reports the earliest sample,
/// whichever muscle fails first in model order: the vectorised and the scalar inverse
/// dynamics, the contributions and the moment arms agree.
#[test]
fn the_earliest_failing_sample_is_reported_whatever_the_muscle_order() {
    let mut spec = two_links();
    // Muscle 0 runs from the base origin to the shank point (0.45, 0): with a 0.45 m thigh
    // they coincide when the shank is folded back, θ_2 = θ_1 + π. Muscle 1 runs from a base
    // point on the circle of radius 0.45 to the knee J_2 = 0.45 û_1: they coincide when θ_1 = 1.
    let p = [0.45 * 1f64.cos(), 0.45 * 1f64.sin()];
    spec.muscles = vec![
        Muscle::new("folded", (0, [0.0, 0.0]), ("shank", [0.45, 0.0])),
        Muscle::new("knee", (0, p), ("shank", [0.0, 0.0])),
    ];
    let chain = Chain::new(spec).unwrap();
    // Sample 1: muscle 1 coincides; sample 2: muscle 0 coincides (one block: samples 0..4).
    let th = [0.3, 0.8, 1.0, 0.2, 0.3, 0.3 + std::f64::consts::PI, -0.5, 0.4];
    let z = [0.0; 8];
    let t = [5.0; 8];
    let inputs = Inputs::new(&th, &z, &z).muscle_forces(&t);
    let o = Options::default();
    let first = |e: Error| match e {
        Error::CoincidentAttachments { sample, muscle, .. } => (sample, muscle),
        other => panic!("{other}"),
    };
    assert_eq!(first(inverse_dynamics(&chain, &inputs, &o).unwrap_err()), (1, 1));
    let mut out = jointload::Outputs::zeros(4, 2);
    let scalar = jointload::inverse_dynamics_scalar_into(&chain, &inputs, &o, out.as_mut()).unwrap_err();
    assert_eq!(first(scalar), (1, 1));
    assert_eq!(first(jointload::contributions(&chain, &inputs, &o, None).unwrap_err()), (1, 1));
    let arms = jointload::moment_arms(&chain, &th, Parallelism::Sequential).unwrap_err();
    assert_eq!(first(arms), (1, 1));
}

/// Finite but huge inputs whose outputs overflow (θ̇ = 1e160 squares to ∞; two tensions of
/// 1e308 add to ∞) make their sample wholly NaN, as a NaN input does, in every algorithm that
/// runs on the block kernels; the other samples are untouched. Without the overflow rule the
/// sample holds a mix of infinities, NaN and finite values.
#[test]
fn a_sample_whose_outputs_overflow_is_wholly_nan() {
    let mut spec = two_links();
    spec.muscles = vec![
        Muscle::new("a", ("pelvis", [0.0, 0.05]), ("shank", [0.1, 0.02])),
        Muscle::new("b", ("pelvis", [0.0, 0.06]), ("shank", [0.12, 0.02])),
    ];
    let chain = Chain::new(spec).unwrap();
    let th = [0.3, 0.5, 0.3, 0.5, 0.3, 0.5];
    let thd = [1.0, 2.0, 1e160, 2.0, 1.0, 2.0];
    let thdd = [0.0; 6];
    let tension = [10.0, 20.0, 10.0, 20.0, 1e308, 1e308];
    let inputs = Inputs::new(&th, &thd, &thdd).muscle_forces(&tension);
    let out = chain.inverse_dynamics(&inputs, &jointload::Options::default()).unwrap();
    let rows = |v: &[f64], per: usize, s: usize| v[s * per..(s + 1) * per].to_vec();
    for (name, v, per) in [
        ("joint_torque", &out.joint_torque, 2),
        ("joint_force", &out.joint_force, 4),
        ("muscle_torque", &out.muscle_torque, 2),
        ("residual_torque", &out.residual_torque, 2),
        ("com_acceleration", &out.com_acceleration, 4),
    ] {
        assert!(rows(v, per, 0).iter().all(|x| x.is_finite()), "{name}: sample 0");
        for s in [1, 2] {
            assert!(rows(v, per, s).iter().all(|x| x.is_nan()), "{name}: sample {s}: {:?}", rows(v, per, s));
        }
    }
    let c = jointload::contributions(&chain, &inputs, &jointload::Options::default(), None).unwrap();
    let ns = c.sources.len();
    assert!(c.joint_force[..2 * 2 * ns].iter().all(|x| x.is_finite()));
    assert!(c.joint_force[2 * 2 * ns..2 * 2 * 2 * ns].iter().all(|x| x.is_nan()));
    let state = Inputs::state(&th, &thd).muscle_forces(&tension);
    let fd = jointload::forward_dynamics(&chain, &state, Parallelism::Sequential).unwrap();
    assert!(fd[..2].iter().all(|x| x.is_finite()) && fd[2..].iter().all(|x| x.is_nan()), "{fd:?}");
    let r = jointload::induced(&chain, &state, &[], None, Parallelism::Sequential).unwrap();
    let per = r.theta_ddot_contributions.len() / 3;
    assert!(r.theta_ddot_contributions[..per].iter().all(|x| x.is_finite()));
    assert!(r.theta_ddot_contributions[per..].iter().all(|x| x.is_nan()));
}

/// Huge but finite inputs whose outputs do not overflow are not taken for non-finite ones:
/// at rest without gravity every load is linear in the contact force, so a force of
/// 1.2e308 · (1, −1) (twice which overflows) gives 8e307 times the loads of 1.5 · (1, −1),
/// finite (up to 1.3e308), in inverse dynamics and in the per-source contributions.
#[test]
fn huge_inputs_whose_outputs_do_not_overflow_stay_finite() {
    let mut spec = two_links();
    spec.gravity = [0.0, 0.0];
    let chain = Chain::new(spec).unwrap();
    let (th, zero) = ([0.3, 0.5], [0.0; 2]);
    let loads = |scale: f64| {
        let force = [1.5 * scale, -1.5 * scale];
        let inputs = Inputs::new(&th, &zero, &zero).contact_forces(&force);
        let o = Options { parallelism: Parallelism::Sequential, ..Default::default() };
        let out = inverse_dynamics(&chain, &inputs, &o).unwrap();
        let c = jointload::contributions(&chain, &inputs, &o, None).unwrap();
        [out.joint_torque, out.joint_force, c.joint_torque, c.joint_force]
    };
    let (small, huge) = (loads(1.0), loads(8e307));
    for (name, (a, b)) in ["joint_torque", "joint_force", "joint_torque contributions", "joint_force contributions"]
        .iter()
        .zip(small.iter().zip(&huge))
    {
        assert!(a.iter().any(|x| x.abs() > 0.1), "{name}: {a:?}");
        for (x, y) in a.iter().zip(b) {
            assert!(y.is_finite() && (y / 8e307 - x).abs() <= 1e-14 * (1.0 + x.abs()), "{name}: {y} vs 8e307 x {x}");
        }
    }
}

/// Named joints: a joint's name and its link's name both mean the joint; names are unique
/// among the joints and cannot be another link's; they survive JSON, and a link without one
/// is written as before (no `joint` key).
#[test]
fn named_joints_resolve_and_are_checked() {
    let mut spec = two_links();
    spec.links[0] = spec.links[0].clone().with_joint("hip");
    spec.links[1] = spec.links[1].clone().with_joint("knee");
    let chain = Chain::new(spec.clone()).unwrap();
    assert_eq!(chain.joint_names(), vec!["hip", "knee"]);
    assert_eq!(chain.joint_index("joints", "knee"), Ok(2));
    assert_eq!(chain.joint_index("joints", "shank"), Ok(2));
    assert_eq!(chain.joint_index("joints", "hip"), Ok(1));
    let e = chain.joint_index("joints", "ankle").unwrap_err();
    assert_eq!(
        e.to_string(),
        "joints: expected a joint number in 1..=2, a joint name in [\"hip\", \"knee\"] or a link name in \
         [\"thigh\", \"shank\"] (link k: joint k), found \"ankle\""
    );
    let json = serde_json::to_string(&spec).unwrap();
    assert!(json.contains("\"joint\":\"knee\""), "{json}");
    let back: ChainSpec = serde_json::from_str(&json).unwrap();
    assert_eq!(back, spec);
    let plain = serde_json::to_string(&two_links()).unwrap();
    assert!(!plain.contains("joint"), "{plain}");

    let e = model_error(|s| {
        s.links[0].joint = Some("knee".into());
        s.links[1].joint = Some("knee".into());
    });
    assert_eq!(e, Error::DuplicateName { kind: "joints", name: "knee".into(), first: 0, second: 1 });
    // Joint 1 named "shank" while the shank's joint is the knee: "shank" would mean two
    // joints (the hip by its name, the knee by its link).
    let e = model_error(|s| {
        s.links[0].joint = Some("shank".into());
        s.links[1].joint = Some("knee".into());
    });
    assert_eq!(e, Error::DuplicateName { kind: "joints and links", name: "shank".into(), first: 1, second: 0 });
    // A link without a joint name: its name is its joint's, which must be unique too.
    let e = model_error(|s| s.links[1].joint = Some("thigh".into()));
    assert_eq!(e, Error::DuplicateName { kind: "joints", name: "thigh".into(), first: 0, second: 1 });
    // A joint may have its own link's name.
    let mut own = two_links();
    own.links[1].joint = Some("shank".into());
    assert!(Chain::new(own).is_ok());
}

/// A joint may not carry the base's name, which means the base wherever a body is asked for.
#[test]
fn a_joint_named_as_the_base_is_rejected() {
    let e = model_error(|s| s.links[0].joint = Some("pelvis".into()));
    assert_eq!(e, Error::DuplicateName { kind: "joints and bodies", name: "pelvis".into(), first: 0, second: 1 });
}

#[test]
fn error_kinds_read_as_the_families_the_python_package_names() {
    // The four kinds as the crate documents them (ModelError, ShapeError, InputError, and an
    // interrupted computation), in the words a log line shows.
    let shown: Vec<String> = [ErrorKind::Model, ErrorKind::Shape, ErrorKind::Input, ErrorKind::Interrupted]
        .iter()
        .map(|k| k.to_string())
        .collect();
    assert_eq!(shown, ["model error", "shape error", "input error", "interrupted"]);
}

/// Shapes are written as Python writes a tuple (`(3,)`, `(3, 2)`, `()`); an error found in
/// one sample's posture names the sample, one that holds in every posture does not.
#[test]
fn messages_write_shapes_as_python_and_name_the_sample() {
    use jointload::error::fmt_shape;
    assert_eq!([fmt_shape(&[3]), fmt_shape(&[3, 2]), fmt_shape(&[])], ["(3,)", "(3, 2)", "()"]);
    let e = Error::shape("theta", jointload::Extent::Shape(vec![4]), jointload::Extent::Shape(vec![2, 2]), "");
    assert_eq!(e.to_string(), "theta: expected shape (4,), found shape (2, 2)");
    let singular = |sample| Error::SingularMassMatrix {
        index: 1,
        link: "shank".into(),
        sample,
        reason: "no rotational inertia about its joint".into(),
    };
    assert_eq!(
        singular(Some(7)).to_string(),
        "links[1] (\"shank\"): the mass matrix is singular at sample 7: no rotational inertia about its joint"
    );
    assert_eq!(
        singular(None).to_string(),
        "links[1] (\"shank\"): the mass matrix is singular: no rotational inertia about its joint"
    );
}

/// Of two errors a batch's parts report, the one of the earlier sample wins; of two about the
/// same sample (or about none), the first.
#[test]
fn the_earliest_error_is_reported_and_the_first_of_a_tie() {
    use jointload::error::earliest;
    let at = |sample, found: &str| Error::InvalidConstraints { expected: "a set".into(), found: found.into(), sample };
    let pick = |a: Error, b: Error| earliest(Err(a), Err(b)).unwrap_err().to_string();
    assert!(pick(at(Some(5), "a"), at(Some(2), "b")).contains("found b"));
    assert!(pick(at(Some(2), "a"), at(Some(5), "b")).contains("found a"));
    assert!(pick(at(Some(3), "a"), at(Some(3), "b")).contains("found a"));
    assert!(pick(at(None, "a"), at(None, "b")).contains("found a"));
    assert!(pick(at(None, "a"), at(Some(9), "b")).contains("found b"));
    assert!(earliest(Ok(()), Err(at(None, "b"))).is_err() && earliest(Ok(()), Ok(())).is_ok());
}
