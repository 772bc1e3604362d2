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
    for (spec, &(name, axes, tail)) in REGISTRY.iter().zip(want) {
        assert_eq!(spec.name, name);
        let o = Output::from_name(name).unwrap();
        assert_eq!(o.name(), name);
        assert_eq!(spec.axes.iter().map(|a| a.name()).collect::<Vec<_>>(), axes, "{name}");
        assert_eq!(o.tail(&dims), tail, "{name}");
        assert_eq!(o.per_sample(&dims), tail.iter().product::<usize>(), "{name}");
        assert_eq!(o.shape(&[4, 6], &dims), [&[4, 6][..], tail].concat(), "{name}");
    }
    assert_eq!(Output::from_name("torque"), None);
}
