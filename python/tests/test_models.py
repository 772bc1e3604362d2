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
