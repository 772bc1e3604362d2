//! The output registry against the shapes and dimension names the documentation gives each
//! output (the Python docstrings and the README: `joint_force` is `(..., n, 2)`, a labelled
//! array names its dimensions `joint` and `xy`, and so on). The Python package and the
//! labelled-array layer read their shapes and names from the registry, so a wrong entry
//! would mislabel every result.

use jointload::outputs::{Dims, Output, REGISTRY};

#[test]
fn every_output_has_its_documented_shape_and_dimension_names() {
    // Sizes that are all different, so that a swapped axis shows.
    let dims = Dims { links: 3, muscles: 5, selected_joints: 2, sources: 7, constraints: 1 };
    let want: &[(&str, &[&str], &[usize])] = &[
        ("joint_torque", &["joint"], &[3]),
        ("joint_force", &["joint", "xy"], &[3, 2]),
        ("spanning_muscle_force", &["joint", "xy"], &[3, 2]),
        ("intersegmental_force", &["joint", "xy"], &[3, 2]),
        ("muscle_torque", &["joint"], &[3]),
        ("residual_torque", &["joint"], &[3]),
        ("force_residual", &["xy"], &[2]),
        ("com_acceleration", &["link", "xy"], &[3, 2]),
        ("joint_torque_contributions", &["joint", "source"], &[2, 7]),
        ("joint_force_contributions", &["joint", "source", "xy"], &[2, 7, 2]),
        ("muscle_torque_contributions", &["joint", "muscle"], &[2, 5]),
        ("mass_matrix", &["link", "link"], &[3, 3]),
        ("moment_arms", &["joint", "muscle"], &[3, 5]),
        ("theta_ddot", &["link"], &[3]),
        ("theta_ddot_contributions", &["link", "source"], &[3, 7]),
        ("induced_joint_force", &["joint", "xy"], &[2, 2]),
        ("constraint_force", &["constraint", "xy"], &[1, 2]),
        ("constraint_force_contributions", &["constraint", "source", "xy"], &[1, 7, 2]),
        ("muscle_forces", &["muscle"], &[5]),
        ("activation", &["muscle"], &[5]),
        ("reserve_torque", &["joint"], &[3]),
        ("objective", &[], &[]),
        ("iterations", &[], &[]),
        ("status", &[], &[]),
    ];
    assert_eq!(REGISTRY.len(), want.len(), "an output without its documented shape here");
    for (i, (spec, &(name, axes, tail))) in REGISTRY.iter().zip(want).enumerate() {
        // The registry is indexed by the enum's discriminant.
        assert_eq!(spec.output as usize, i, "{name}");
        assert_eq!(spec.name, name);
        let o = Output::from_name(name).unwrap();
        assert_eq!(o.name(), name);
        assert_eq!(spec.axes.iter().map(|a| a.name()).collect::<Vec<_>>(), axes, "{name}");
        assert_eq!(o.tail(&dims), tail, "{name}");
        assert_eq!(o.per_sample(&dims), tail.iter().product::<usize>(), "{name}");
        assert_eq!(o.shape(&[4, 6], &dims), [&[4, 6][..], tail].concat(), "{name}");
    }
    assert_eq!(Output::from_name("torque"), None);
    assert_eq!(Output::MomentArms.layout(), "samples x links x muscles");
    assert_eq!(Output::JointForce.layout(), "samples x links x 2");
    assert_eq!(Output::JointForceContributions.layout(), "samples x joints x sources x 2");
}

/// Buffers given with `set` are written, cleared ones (`set(.., None)`) are not, and `take`
/// hands back the caller's own buffer and leaves its slot empty; what is written is the
/// inverse dynamics the returning call gives.
#[test]
fn buffers_set_clear_and_take_the_slots_an_algorithm_writes() {
    use jointload::outputs::Buffers;
    use jointload::{inverse_dynamics, inverse_dynamics_into, Chain, ChainSpec, Inputs, Link, Options};
    let chain = Chain::new(ChainSpec {
        links: vec![Link::new("a", 0.5, 2.0, [0.25, 0.0], 0.04), Link::new("b", 0.4, 1.0, [0.2, 0.01], 0.02)],
        ..Default::default()
    })
    .unwrap();
    let (th, thd, thdd) =
        ([0.3, -0.2, 1.0, 0.4, -0.5, 2.0], [0.1, 0.7, -0.3, 0.2, 0.0, 1.1], [1.0, -2.0, 0.5, 0.3, 2.0, 0.0]);
    let inputs = Inputs::new(&th, &thd, &thdd);
    let want = inverse_dynamics(&chain, &inputs, &Options::default()).unwrap();
    let (mut tau, mut force, mut spare) = (vec![-7.0; 6], vec![-7.0; 12], vec![-7.0; 12]);
    let mut out = Buffers::new();
    assert!(!out.has(Output::JointTorque));
    out.set(Output::JointTorque, Some(&mut tau));
    out.set(Output::JointForce, Some(&mut force));
    out.set(Output::SpanningMuscleForce, Some(&mut spare));
    assert!(out.has(Output::JointTorque) && out.has(Output::JointForce) && out.has(Output::SpanningMuscleForce));
    out.set(Output::SpanningMuscleForce, None);
    assert!(!out.has(Output::SpanningMuscleForce));
    let taken = out.take(Output::JointForce).expect("the joint-force buffer was given");
    assert_eq!(taken.len(), 12);
    assert!(!out.has(Output::JointForce) && out.take(Output::JointForce).is_none());
    out.set(Output::JointForce, Some(taken));
    inverse_dynamics_into(&chain, &inputs, &Options::default(), out).unwrap();
    assert_eq!(tau, want.joint_torque);
    assert_eq!(force, want.joint_force);
    assert_eq!(spare, vec![-7.0; 12], "a cleared slot is not written");
}
