"""jl.models: every preset builds for a range of subjects and is valid, its joints are named,
its muscles carry F_max and span the joints they should; anatomical moments have the sign a
clinician reads (oracle: holding the shank out horizontally under gravity needs an extension
moment, m g x_C by hand)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import jointload as jl
from jointload import models

SUBJECTS = list(itertools.product([40.0, 75.0, 120.0], [1.50, 1.75, 2.00]))


@pytest.mark.parametrize(("body_mass", "height"), SUBJECTS)
def test_leg_extension_builds_for_a_range_of_subjects(body_mass: float, height: float) -> None:
    chain = models.leg_extension(body_mass, height)
    assert chain.joint_names == ("knee",)
    assert all(m.max_force is not None and m.max_force > 0 for m in chain.muscles)
    assert [chain.spanned_joints(m.name) for m in chain.muscles] == [(1,), (1,), (1,)]
    link = chain.links[0]
    assert link.mass == pytest.approx(0.061 * body_mass) and link.length == pytest.approx(0.246 * height)
    assert jl.Chain.from_json(chain.to_json()) == chain


def test_anatomical_moments_read_as_a_clinician_reads_them() -> None:
    chain = models.leg_extension(75.0, 1.75)
    link = chain.links[0]
    # The shank held out horizontally (theta = 0, full extension), at rest: the knee must
    # extend against the weight, m g x_C.
    res = chain.inverse_dynamics([[0.0]], [[0.0]], [[0.0]])
    moments = models.anatomical_moments(chain, res.joint_torque)
    assert list(moments) == ["knee extension"]
    assert moments["knee extension"][0] == pytest.approx(link.mass * 9.81 * link.com[0], rel=1e-12)
    with pytest.raises(ValueError, match=r"joint_torque: expected \(\.\.\., 1\) values"):
        models.anatomical_moments(chain, np.zeros((3, 2)))


SPANS = {
    "hamstrings": (1, 2), "biceps_femoris_short_head": (2,), "gluteus_maximus": (1,), "iliopsoas": (1,),
    "rectus_femoris": (1, 2), "vasti": (2,), "gastrocnemius": (2, 3), "soleus": (3,), "tibialis_anterior": (3,),
}


@pytest.mark.parametrize("sex", ["male", "female"])
@pytest.mark.parametrize(("body_mass", "height"), SUBJECTS)
def test_lower_limb_builds_for_a_range_of_subjects(body_mass: float, height: float, sex: str) -> None:
    for side in ("right", "left"):
        chain = models.lower_limb(body_mass, height, sex=sex, side=side)
        assert chain.joint_names == ("hip", "knee", "ankle")
        assert chain.link_names == ("thigh", "shank", "foot") and chain.base_name == "pelvis"
        assert {m.name: chain.spanned_joints(m.name) for m in chain.muscles} == SPANS
        assert all(m.max_force is not None and m.max_force > 0 for m in chain.muscles)
        assert [c.name for c in chain.contacts] == ["ground"]
        thigh, shank, _ = chain.links
        assert thigh.length == pytest.approx(0.245 * height) and shank.length == pytest.approx(0.246 * height)
        de_leva = {"male": (0.1416, 0.0433), "female": (0.1478, 0.0481)}[sex]
        assert (thigh.mass, shank.mass) == pytest.approx((de_leva[0] * body_mass, de_leva[1] * body_mass))
        # Standing still: the chain's torques are finite and the muscles can meet them.
        th = np.radians([[-90.651, -90.0, -18.675]])
        res = chain.inverse_dynamics(th, 0 * th, 0 * th)
        assert np.isfinite(res.joint_torque).all()


def posture(hip: float, knee: float, ankle: float) -> np.ndarray:
    """Absolute link angles (rad) for hip flexion, knee flexion and ankle dorsiflexion (deg)
    from the model's default pose."""
    from jointload._gait10dof18musc import GEOMETRY

    t1, t2, t3 = GEOMETRY["default_angles_deg"]
    a1 = t1 + hip
    a2 = a1 + (t2 - t1) - knee
    a3 = a2 + (t3 - t2) + ankle
    return np.radians([a1, a2, a3])


def test_lower_limb_moment_arms_against_the_published_model() -> None:
    """At the model's own size, jointload's moment arms of the preset equal the straight
    lines' computed separately from the model's points (to 0.05 mm), and differ from
    OpenSim's by no more than the documented MOMENT_ARM_ERRORS."""
    from jointload._gait10dof18musc import GEOMETRY, MOMENT_ARMS

    model = GEOMETRY["segments"]
    chain = models.lower_limb(75.0, 1.8, lengths={"thigh": model["thigh"]["length"], "shank": model["shank"]["length"]})
    names = [m.name for m in chain.muscles]
    joints = {"hip": 0, "knee": 1, "ankle": 2}
    checked = 0
    for group, joint, angle, opensim, line in MOMENT_ARMS:
        pose = {"hip": (angle, 0, 0), "knee": (0, angle, 0), "ankle": (0, 0, angle)}[joint]
        arms = chain.moment_arms(posture(*pose)[None, :])[0]  # (n, M), m
        r = 1000.0 * arms[joints[joint], names.index(group)]
        assert r == pytest.approx(line, abs=0.05), (group, joint, angle)
        assert abs(r - opensim) <= models.MOMENT_ARM_ERRORS[(group, joint)] + 0.05, (group, joint, angle)
        checked += 1
    assert checked == len(MOMENT_ARMS) == 36


def test_readme_moment_arm_table_is_the_data() -> None:
    from pathlib import Path

    from jointload import _arm26, _gait10dof18musc

    MOMENT_ARMS = _gait10dof18musc.MOMENT_ARMS + _arm26.MOMENT_ARMS

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
    rows = {}
    for line in readme.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 5 and cells[1] in ("hip", "knee", "ankle", "shoulder", "elbow") and "/" in cells[2]:
            rows[(cells[0].strip("*").replace(" ", "_"), cells[1])] = (cells[3], cells[4])
    want: dict[tuple[str, str], list[tuple[float, float, float]]] = {}
    for group, joint, angle, model, line in MOMENT_ARMS:
        want.setdefault((group, joint), []).append((angle, model, line))
    assert set(rows) == set(want)
    for key, values in want.items():
        values.sort()
        assert rows[key] == (" / ".join(f"{m:.1f}" for _, m, _ in values), " / ".join(f"{x:.1f}" for _, _, x in values))


ARM_SPANS = {
    "triceps_long": (1, 2), "triceps_lateral": (2,), "triceps_medial": (2,), "biceps_long": (1, 2),
    "biceps_short": (1, 2), "brachialis": (2,),
}


@pytest.mark.parametrize("sex", ["male", "female"])
@pytest.mark.parametrize(("body_mass", "height"), SUBJECTS)
def test_upper_limb_builds_for_a_range_of_subjects(body_mass: float, height: float, sex: str) -> None:
    chain = models.upper_limb(body_mass, height, sex=sex)
    assert chain.joint_names == ("shoulder", "elbow") and chain.base_name == "thorax"
    assert {m.name: chain.spanned_joints(m.name) for m in chain.muscles} == ARM_SPANS
    assert all(m.max_force is not None and m.max_force > 0 for m in chain.muscles)
    upper, fore = chain.links
    assert upper.length == pytest.approx(0.186 * height) and fore.length == pytest.approx(0.146 * height)
    assert fore.mass == pytest.approx(0.022 * body_mass)
    assert upper.mass == pytest.approx({"male": 0.0271, "female": 0.0255}[sex] * body_mass)


def test_upper_limb_moment_arms_against_the_published_model() -> None:
    from jointload._arm26 import GEOMETRY, MOMENT_ARMS

    seg = GEOMETRY["segments"]
    chain = models.upper_limb(75.0, 1.8, lengths={"upper_arm": seg["upper_arm"]["length"], "forearm": seg["forearm"]["length"]})
    names = [m.name for m in chain.muscles]
    t1, t2 = GEOMETRY["default_angles_deg"]
    for group, joint, angle, opensim, line in MOMENT_ARMS:
        shoulder, elbow = (angle, 0.0) if joint == "shoulder" else (0.0, angle)
        a1 = t1 + shoulder
        theta = np.radians([[a1, a1 + (t2 - t1) + elbow]])
        r = 1000.0 * chain.moment_arms(theta)[0][{"shoulder": 0, "elbow": 1}[joint], names.index(group)]
        assert r == pytest.approx(line, abs=0.05), (group, joint, angle)
        assert abs(r - opensim) <= models.UPPER_LIMB_MOMENT_ARM_ERRORS[(group, joint)] + 0.05, (group, joint, angle)
    assert len(MOMENT_ARMS) == 27


def test_holding_a_load_needs_elbow_flexion() -> None:
    """Forearm horizontal, upper arm hanging, 5 kg in the hand: the elbow flexion moment is the
    weight's and the forearm's moments about the elbow, by hand."""
    chain = models.upper_limb(70.0, 1.75)
    fore = chain.links[1]
    theta = np.array([[-np.pi / 2, 0.0]])
    load = np.array([[[0.0, -5.0 * 9.81]]])
    res = chain.inverse_dynamics(theta, 0 * theta, 0 * theta, contact_forces=load)
    elbow = models.anatomical_moments(chain, res.joint_torque)["elbow flexion"][0]
    assert elbow == pytest.approx(9.81 * (5.0 * fore.length + fore.mass * fore.com[0]), rel=1e-12)


def test_bad_preset_options_say_what_was_expected() -> None:
    with pytest.raises(ValueError, match="side: expected 'right' or 'left', found 'middle'"):
        models.lower_limb(70.0, 1.7, side="middle")
    with pytest.raises(ValueError, match=r"lengths: expected the keys 'upper_arm' and 'forearm', found \['femur'\]"):
        models.upper_limb(70.0, 1.7, lengths={"femur": 0.4})
    with pytest.raises(ValueError, match="expected table 'winter' or 'de_leva' and sex 'male' or 'female'"):
        models.lower_limb(70.0, 1.7, sex="other")


# --- lifting -------------------------------------------------------------------------------------


@pytest.mark.parametrize("sex", ["male", "female"])
@pytest.mark.parametrize(("body_mass", "height"), SUBJECTS)
def test_lifting_builds_for_a_range_of_subjects(body_mass: float, height: float, sex: str) -> None:
    import pickle

    chain = models.lifting(body_mass, height, sex=sex)
    assert chain.joint_names == ("low_back", "shoulder", "elbow", "wrist") and chain.base_name == "pelvis"
    assert chain.link_names == ("trunk", "upper_arm", "forearm", "hand")
    assert {m.name: chain.spanned_joints(m.name) for m in chain.muscles} == {"erector_spinae": (1,)}
    assert [c.name for c in chain.contacts] == ["load"]
    trunk, upper, fore, hand = chain.links
    # Winter (2009) Table 4.1: trunk + head + neck (0.578) less the pelvis (0.142); both arms:
    # de Leva (1996) upper arm and forearm by sex, Winter's hand (0.006), twice.
    assert trunk.mass == pytest.approx((0.578 - 0.142) * body_mass, rel=1e-12)
    de_leva = {"male": (0.0271, 0.0162), "female": (0.0255, 0.0138)}[sex]
    assert upper.mass == pytest.approx(2 * de_leva[0] * body_mass) and fore.mass == pytest.approx(2 * de_leva[1] * body_mass)
    assert hand.mass == pytest.approx(2 * 0.006 * body_mass)
    assert hand.inertia == pytest.approx(2 * 0.006 * body_mass * (0.297 * 0.108 * height) ** 2, rel=1e-12)
    assert (upper.length, fore.length, hand.length) == pytest.approx((0.186 * height, 0.146 * height, 0.108 * height))
    assert chain.metadata["model"] == "lifting" and chain.muscles[0].max_force is None
    assert jl.Chain.from_json(chain.to_json()) == chain and pickle.loads(pickle.dumps(chain)) == chain
    strong = models.lifting(body_mass, height, sex=sex, erector_spinae_max_force=5000.0)
    assert strong.muscles[0].max_force == 5000.0


def _upright_lifting(body_mass: float, height: float) -> tuple[jl.Chain, float, float, float]:
    """The lifting chain with the trochanter-to-shoulder length, the low back's height above the
    trochanter, and Winter's pelvis centre of mass above the trochanter, recomputed here from
    the stature fractions and the OpenSim offsets."""
    chain = models.lifting(body_mass, height)
    length = (0.818 - 0.530) * height
    low_back = (0.0815 + 0.0661) * 0.245 * height / 0.39585
    return chain, length, low_back, (1.0 - 0.105) * low_back


@pytest.mark.parametrize(("body_mass", "height"), SUBJECTS)
def test_lifting_trunk_and_pelvis_make_winters_trunk_head_and_neck(body_mass: float, height: float) -> None:
    """Oracle: Winter's own rows. The trunk link put back together with Winter's pelvis (a point
    mass) is the "trunk + head + neck" row: 0.578 of body mass, centre of mass 0.66 of the
    trochanter-to-shoulder length, radius of gyration 0.503 of it; with both arms hanging it is
    close to the HAT row (centre of mass 0.626; de Leva's arms, not Winter's, so to 2 %)."""
    chain, length, low_back, pelvis_com = _upright_lifting(body_mass, height)
    trunk = chain.links[0]
    assert trunk.length == pytest.approx(length - low_back, rel=1e-12)
    m_pelvis = 0.142 * body_mass
    y_trunk = low_back + trunk.com[0]
    mass = trunk.mass + m_pelvis
    com = (trunk.mass * y_trunk + m_pelvis * pelvis_com) / mass
    inertia = trunk.inertia + trunk.mass * (y_trunk - com) ** 2 + m_pelvis * (pelvis_com - com) ** 2
    assert mass == pytest.approx(0.578 * body_mass, rel=1e-12)
    assert com == pytest.approx(0.66 * length, rel=1e-12)
    assert inertia == pytest.approx(0.578 * body_mass * (0.503 * length) ** 2, rel=1e-12)
    # Arms hanging from the shoulder: each segment's centre of mass below it.
    upper, fore, hand = chain.links[1:]
    drops = [upper.com[0], upper.length + fore.com[0], upper.length + fore.length + hand.com[0]]
    arms = [(link.mass, length - drop) for link, drop in zip((upper, fore, hand), drops)]
    hat_mass = mass + sum(m for m, _ in arms)
    hat_com = (mass * com + sum(m * y for m, y in arms)) / hat_mass
    assert hat_mass == pytest.approx(0.678 * body_mass, rel=0.01)
    assert hat_com == pytest.approx(0.626 * length, rel=0.02)


def test_lifting_erector_spinae_moment_arms() -> None:
    """Oracle: the line's distance from the low back by hand (|P1 x P2| / |P2 - P1|, P1 on the
    pelvis, P2 the trunk point turned with the trunk), and the table in the docs."""
    d = 0.05
    chain = models.lifting(75.0, 1.75)
    flexion = np.array(sorted(models.LIFTING_ERECTOR_SPINAE_MOMENT_ARMS))
    theta = np.column_stack([np.pi / 2 - np.radians(flexion)] + [np.full(flexion.size, -np.pi / 2)] * 3)
    r = chain.moment_arms(theta)[:, 0, 0]
    for phi, got, table in zip(np.radians(flexion), r, models.LIFTING_ERECTOR_SPINAE_MOMENT_ARMS.values()):
        a = np.pi / 2 - phi
        p1 = np.array([-d, 0.0])
        p2 = d * np.array([np.cos(a), np.sin(a)]) + d * np.array([-np.sin(a), np.cos(a)])
        by_hand = abs(p1[0] * p2[1] - p1[1] * p2[0]) / np.linalg.norm(p2 - p1)
        assert got == pytest.approx(by_hand, rel=1e-12)
        assert 1000.0 * got == pytest.approx(table, abs=0.05)
    assert r[0] == pytest.approx(d, rel=1e-12)
    wide = models.lifting(75.0, 1.75, erector_spinae_moment_arm=0.065)
    assert wide.moment_arms(theta[:1])[0, 0, 0] == pytest.approx(0.065, rel=1e-12)


@pytest.mark.parametrize("flexion_deg", [20.0, 45.0, 70.0])
def test_lifting_low_back_compression_and_shear_by_hand(flexion_deg: float) -> None:
    """A static stoop hold, upper arms hanging, forearms and hands held forward level, 15 kg in
    the hands. Oracle: Newton on the upper body
    by hand. The low-back moment is the weights' moments about the joint; the one extensor
    carries it alone (F = M / r, r by hand); the pelvis's force on the trunk balances the
    weights and the muscle's pull, resolved along the trunk (compression) and its y axis
    (shear). Static optimisation then inverse dynamics with its forces must give the same."""
    g, load_mass = 9.81, 15.0
    chain = models.lifting(75.0, 1.75)
    trunk, upper, fore, hand = chain.links
    a = np.pi / 2 - np.radians(flexion_deg)
    u, w = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
    shoulder = trunk.length * u
    down, forward = np.array([0.0, -1.0]), np.array([1.0, 0.0])
    elbow = shoulder + upper.length * down
    points = [
        (trunk.mass, trunk.com[0] * u),
        (upper.mass, shoulder + upper.com[0] * down),
        (fore.mass, elbow + fore.com[0] * forward),
        (hand.mass + load_mass, elbow + (fore.length + hand.com[0]) * forward),
    ]
    weight = sum(m for m, _ in points) * g
    moment = sum(-m * g * p[0] for m, p in points)  # r x (0, -m g): x-lever, clockwise negative
    p1, p2 = np.array([-0.05, 0.0]), 0.05 * u + 0.05 * w
    pull = (p1 - p2) / np.linalg.norm(p1 - p2)
    arm = p2[0] * pull[1] - p2[1] * pull[0]  # the unit pull's torque about the joint
    tension = -moment / arm
    on_trunk = -(np.array([0.0, -weight]) + tension * pull)

    theta = np.array([[a, -np.pi / 2, 0.0, 0.0]])
    loads = np.array([[[0.0, -load_mass * g]]])
    so = chain.static_optimization(theta, 0 * theta, 0 * theta, contact_forces=loads, joints=["low_back"],
                                   max_forces=[20000.0])
    assert so.status[0] == "optimal"
    assert so.muscle_forces[0, 0] == pytest.approx(tension, rel=1e-9)
    res = chain.inverse_dynamics(theta, 0 * theta, 0 * theta, contact_forces=loads, muscle_forces=so.muscle_forces,
                                 contributions=True)
    compression, shear = res.joint_force_in_link_frame()[0, 0]
    assert compression == pytest.approx(on_trunk @ u, rel=1e-9)
    assert shear == pytest.approx(on_trunk @ w, rel=1e-9)
    # The muscle's own part: the joint holds the trunk against its pull, -T pull; the pull turns
    # less than the trunk, so along the trunk's y axis it adds (positive, anterior) shear.
    muscle = res.joint_force_contributions_in_link_frame()[0, 0, res.sources.index("muscle:erector_spinae")]
    assert muscle == pytest.approx([-tension * pull @ u, -tension * pull @ w], rel=1e-9)
    assert muscle[1] > 0.0
    assert models.anatomical_moments(chain, res.joint_torque)["low back extension"][0] == pytest.approx(-moment, rel=1e-9)
    assert -moment > 0.0 and compression > 0.0


def test_lifting_options_say_what_was_expected() -> None:
    with pytest.raises(ValueError, match=r"erector_spinae_moment_arm: expected a distance in \(0, 0.5\) m, found 0"):
        models.lifting(70.0, 1.7, erector_spinae_moment_arm=0)
    with pytest.raises(ValueError, match="sex 'male' or 'female'"):
        models.lifting(70.0, 1.7, sex="x")
    with pytest.raises(ValueError, match="body_mass: expected a mass > 0 kg"):
        models.lifting(-1.0, 1.7)


def test_readme_lifting_numbers_are_the_models() -> None:
    """The README's worked lifting case is what the model gives (rounded as printed there)."""
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    chain = models.lifting(75.0, 1.75)
    theta = np.array([[np.pi / 2 - np.radians(60.0), -np.pi / 2, 0.0, 0.0]])
    loads = np.array([[[0.0, -15.0 * 9.81]]])
    kw = dict(contact_forces=loads, joints=["low_back"], max_forces=[20000.0])
    so = chain.static_optimization(theta, 0 * theta, 0 * theta, **kw)
    classic = chain.static_optimization(theta, 0 * theta, 0 * theta, moment_arms=np.full((1, 4, 1), 0.05), **kw)
    res = chain.inverse_dynamics(theta, 0 * theta, 0 * theta, contact_forces=loads, muscle_forces=so.muscle_forces)
    compression, shear = res.joint_force_in_link_frame()[0, 0]
    text = (f"{res.joint_torque[0, 0]:.0f} N·m of low-back extension, an erector spinae force of\n"
            f"  {so.muscle_forces[0, 0] / 1000:.1f} kN, {compression / 1000:.1f} kN of compression and "
            f"{shear / 1000:.1f} kN of shear (with a constant 50 mm moment arm,\n"
            f"  `moment_arms=`, the muscle force is {classic.muscle_forces[0, 0] / 1000:.1f} kN)")
    assert text in readme
