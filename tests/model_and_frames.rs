//! The model's small helpers and the link-frame resolution, each against values written out by
//! hand from their definitions.

use jointload::frames::{resolve_joint_forces, Side};
use jointload::{polar, Base, Chain, ChainSpec, Contact, Link, Muscle, DEFAULT_GRAVITY};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

#[test]
fn polar_is_the_point_at_distance_r_and_angle() {
    // (r cos a, r sin a), at angles whose sines are known exactly.
    let cases = [
        (2.0, std::f64::consts::FRAC_PI_6, [3f64.sqrt(), 1.0]),
        (1.5, std::f64::consts::FRAC_PI_2, [0.0, 1.5]),
        (0.2, std::f64::consts::PI, [-0.2, 0.0]),
        (-1.0, std::f64::consts::FRAC_PI_4, [-(0.5f64.sqrt()), -(0.5f64.sqrt())]),
        (3.0, -std::f64::consts::FRAC_PI_3, [1.5, -1.5 * 3f64.sqrt()]),
    ];
    for (r, a, [x, y]) in cases {
        let p = polar(r, a);
        assert!((p[0] - x).abs() < 1e-14 && (p[1] - y).abs() < 1e-14, "{r} {a}: {p:?}");
    }
}

#[test]
fn a_model_without_gravity_reads_with_the_default() {
    let json = r#"{"links":[{"name":"a","length":0.5,"mass":2.0,"com":[0.25,0.0],"inertia":0.04}]}"#;
    let chain: Chain = serde_json::from_str(json).unwrap();
    assert_eq!(chain.gravity(), [0.0, -9.81]);
    assert_eq!(DEFAULT_GRAVITY, [0.0, -9.81]);
    let json =
        r#"{"links":[{"name":"a","length":0.5,"mass":2.0,"com":[0.25,0.0],"inertia":0.04}],"gravity":[1.0,-3.0]}"#;
    assert_eq!(serde_json::from_str::<Chain>(json).unwrap().gravity(), [1.0, -3.0]);
}

/// A model file's errors say what a point and a body should be, and count a point's numbers.
#[test]
fn a_model_file_is_told_what_a_point_and_a_body_should_be() {
    let with_com =
        |com: &str| format!(r#"{{"links":[{{"name":"a","length":0.5,"mass":2.0,"com":{com},"inertia":0.04}}]}}"#);
    let err = |json: String| serde_json::from_str::<Chain>(&json).unwrap_err().to_string();
    assert_eq!(serde_json::from_str::<Chain>(&with_com("[0.25, -0.5]")).unwrap().spec().links[0].com, [0.25, -0.5]);
    for (com, found) in [
        ("[]", "0 numbers"),
        ("[0.25]", "1 number at"),
        ("[0.1, 0.2, 0.3]", "3 numbers"),
        ("[1, 2, 3, 4, 5]", "5 numbers"),
    ] {
        let e = err(with_com(com));
        assert!(e.contains(&format!("expected a point [x, y] of 2 numbers, found {found}")), "{com}: {e}");
    }
    let e = err(with_com(r#""x""#));
    assert!(e.contains(r#"invalid type: string "x", expected a point [x, y] of 2 numbers"#), "{e}");
    let contact = |body: &str| {
        format!(
            r#"{{"links":[{{"name":"a","length":0.5,"mass":2.0,"com":[0.25,0.0],"inertia":0.04}}],
                "contacts":[{{"name":"c","link":{body},"point":[0.1,0.0]}}]}}"#
        )
    };
    assert_eq!(serde_json::from_str::<Chain>(&contact("1")).unwrap().spec().contacts[0].link, 1.into());
    assert_eq!(serde_json::from_str::<Chain>(&contact(r#""a""#)).unwrap().spec().contacts[0].link, "a".into());
    for body in ["1.5", "true", "[1]"] {
        let e = err(contact(body));
        assert!(
            e.contains("expected a body name (a string) or a body index (a whole number >= 0, 0 the base)"),
            "{body}: {e}"
        );
    }
    let e = err(contact("-1"));
    assert!(e.contains("expected a body name or a body index >= 0 (0 the base), found -1"), "{e}");
}

fn leg() -> Chain {
    Chain::new(ChainSpec {
        links: vec![
            Link::new("thigh", 0.45, 7.0, [0.2, 0.0], 0.1),
            Link::new("shank", 0.4, 3.0, [0.18, 0.0], 0.04).with_joint("knee"),
            Link::new("foot", 0.15, 1.0, [0.05, 0.0], 0.004),
        ],
        base: Base::new("pelvis", 0.0, [0.0, 0.0]),
        muscles: vec![
            Muscle::new("vasti", ("thigh", [0.2, 0.03]), ("shank", [0.05, 0.03])),
            Muscle::new("soleus", ("shank", [0.1, -0.02]), ("foot", [-0.04, -0.02])),
        ],
        contacts: vec![Contact::new("ground", "foot", [0.0, 0.0]), Contact::new("seat", "pelvis", [0.0, 0.0])],
        ..Default::default()
    })
    .unwrap()
}

#[test]
fn bodies_muscles_and_contacts_are_found_by_name() {
    let c = leg();
    assert_eq!(c.body_names(), ["pelvis", "thigh", "shank", "foot"]);
    assert_eq!(c.body_name(0), Some("pelvis"));
    assert_eq!(c.body_name(3), Some("foot"));
    assert_eq!(c.body_name(4), None);
    assert_eq!(c.body_index("pelvis"), Some(0));
    assert_eq!(c.body_index("shank"), Some(2));
    assert_eq!(c.body_index("knee"), None); // a joint's name, not a body's
    assert_eq!(c.body_index("femur"), None);
    assert_eq!(c.muscle_index("vasti"), Some(0));
    assert_eq!(c.muscle_index("soleus"), Some(1));
    assert_eq!(c.muscle_index("thigh"), None);
    assert_eq!(c.contact_index("seat"), Some(1));
    assert_eq!(c.contact_index("vasti"), None);
    assert_eq!(c.joint_names(), ["thigh", "knee", "foot"]);
    assert_eq!(c.joint_index("joints", "knee").unwrap(), 2);
    assert_eq!(c.joint_index("joints", "shank").unwrap(), 2);
    assert!(c.joint_index("joints", "pelvis").is_err());
}

#[test]
fn joint_forces_resolve_on_either_side_as_defined() {
    // Two samples of a three-link chain; one joint force per joint (world frame, the force on
    // body k-1 by link k). Distal: F = -Phi on link k, in link k's frame (angle theta_k);
    // compression F.u, shear F.w. Proximal: F = Phi on body k-1, in its frame (theta_(k-1),
    // the base's 0); compression -F.u, shear F.w. u = (cos a, sin a), w = (-sin a, cos a).
    let c = leg();
    let theta = [0.3, 1.1, -0.4, -2.0, 0.7, 2.5];
    let phi = [3.0, -5.0, -1.5, 2.0, 4.0, 0.5, 0.25, -7.0, 6.0, 1.0, -2.5, -3.5];
    let resolve = |side, angle: Option<&[f64]>| {
        let mut out = vec![0.0; 12];
        resolve_joint_forces(&c, &theta, &[1, 2, 3], 1, &phi, side, angle, &mut out).unwrap();
        out
    };
    let by_hand = |side: Side, delta: [f64; 3]| {
        let mut out = vec![0.0; 12];
        for s in 0..2 {
            for k in 1..=3 {
                let at = 2 * (s * 3 + k - 1);
                let (fx, fy) = (phi[at], phi[at + 1]);
                let (a, f, sign) = match side {
                    Side::Distal => (theta[s * 3 + k - 1], [-fx, -fy], 1.0),
                    Side::Proximal => (if k == 1 { 0.0 } else { theta[s * 3 + k - 2] }, [fx, fy], -1.0),
                };
                let a = a + delta[k - 1];
                out[at] = sign * (f[0] * a.cos() + f[1] * a.sin());
                out[at + 1] = -f[0] * a.sin() + f[1] * a.cos();
            }
        }
        out
    };
    for side in [Side::Distal, Side::Proximal] {
        for (got, want) in resolve(side, None).iter().zip(by_hand(side, [0.0; 3])) {
            assert!(close(*got, want), "{side:?}: {got} vs {want}");
        }
        let delta = [0.1, -0.2, 0.35];
        for (got, want) in resolve(side, Some(&delta)).iter().zip(by_hand(side, delta)) {
            assert!(close(*got, want), "{side:?} with frame angles: {got} vs {want}");
        }
    }
    // Joint 1 on the proximal side is the base's frame: compression -Phi_x, shear Phi_y.
    let p = resolve(Side::Proximal, None);
    assert!(close(p[0], -3.0) && close(p[1], -5.0));
}

#[test]
fn joints_outside_the_chain_are_refused_by_the_link_frame_resolution() {
    let c = leg();
    let theta = [0.3, 1.1, -0.4];
    let phi = [1.0, 2.0];
    for bad in [0usize, 4] {
        let mut out = vec![0.0; 2];
        let e = resolve_joint_forces(&c, &theta, &[bad], 1, &phi, Side::Distal, None, &mut out).unwrap_err();
        assert!(e.to_string().contains("joints: expected joint numbers in 1..=3"), "{bad}: {e}");
    }
    // Joint 3, the last, is one of them.
    let mut out = vec![0.0; 2];
    resolve_joint_forces(&c, &theta, &[3], 1, &phi, Side::Distal, None, &mut out).unwrap();
}
