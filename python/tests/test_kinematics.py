"""jl.kinematics: relative and absolute angles invert each other; OpenSim coordinates of both
gait-model families put the preset's links where the motion says (oracles: the direction a
flexed knee points the shank, the toes rising in dorsiflexion, and the foot's position from
the model's own default-pose joint centres)."""

from __future__ import annotations

import numpy as np
import pytest

import jointload as jl
from jointload import kinematics as kin


def test_relative_and_absolute_angles_invert_each_other() -> None:
    rng = np.random.default_rng(2)
    q = rng.uniform(-2, 2, (5, 4))
    theta = kin.absolute_angles(q, base=0.3)
    np.testing.assert_allclose(theta[:, 0], q[:, 0] + 0.3)
    np.testing.assert_allclose(theta[:, 3], q.sum(axis=1) + 0.3)
    np.testing.assert_allclose(kin.relative_angles(theta, base=0.3), q, atol=1e-15)


def directions(theta: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(theta), np.sin(theta)], axis=-1)


def test_gait2392_and_rajagopal_coordinates_mean_the_same_posture() -> None:
    n = 4
    hip = np.radians([0.0, 30.0, 0.0, -10.0])
    knee_flexion = np.radians([0.0, 0.0, 90.0, 45.0])
    ankle = np.radians([0.0, 0.0, 0.0, 20.0])
    gait = {"time": np.arange(n), "hip_flexion_r": hip, "knee_angle_r": -knee_flexion, "ankle_angle_r": ankle}
    raj = {"time": np.arange(n), "hip_flexion_r": hip, "knee_angle_r": knee_flexion,
           "knee_angle_r_beta": knee_flexion, "ankle_angle_r": ankle}
    a, fam_a = kin.lower_limb_angles(gait)
    b, fam_b = kin.lower_limb_angles(raj)
    assert (fam_a, fam_b) == ("gait2392", "rajagopal2015")
    np.testing.assert_allclose(a, b, atol=1e-15)
    d = directions(a)
    # All zero: the model's default pose, the thigh and shank hanging.
    np.testing.assert_allclose(np.degrees(a[0]), [-90.651, -90.0, -18.675], atol=1e-12)
    # Hip flexion 30 deg swings the thigh forward (+X).
    assert d[1, 0, 0] > 0.45
    # Knee flexed 90 deg with the thigh hanging: the shank points backward (-X).
    np.testing.assert_allclose(d[2, 1], [-1.0, 0.0], atol=0.02)
    # Dorsiflexion raises the toes: the foot turns counter-clockwise from its default.
    assert a[3, 2] - a[3, 1] > a[0, 2] - a[0, 1]


def test_foot_position_in_the_default_pose_is_the_models() -> None:
    from jointload._gait10dof18musc import GEOMETRY

    theta, _ = kin.lower_limb_angles({"hip_flexion_r": [0.0], "knee_angle_r": [0.0], "ankle_angle_r": [0.0]})
    lengths = [GEOMETRY["segments"][s]["length"] for s in ("thigh", "shank", "foot")]
    mtp = sum(l * directions(t) for l, t in zip(lengths, theta[0]))
    # The MTP joint centre relative to the hip in the model's default pose (OpenSim 4.6).
    np.testing.assert_allclose(mtp, [0.12553, -0.86977], atol=2e-4)


def test_degrees_paths_and_pelvis_tilt(tmp_path) -> None:
    table = {"time": [0.0, 0.01], "pelvis_tilt": [10.0, 10.0], "/jointset/hip_l/hip_flexion_l/value": [0.0, 20.0],
             "/jointset/knee_l/knee_angle_l/value": [0.0, -30.0], "/jointset/ankle_l/ankle_angle_l/value": [0.0, 0.0]}
    p = tmp_path / "ik.mot"
    jl.io.write_sto(p, table, in_degrees=True)
    theta, family = kin.lower_limb_angles(jl.io.read_sto(p), side="left")
    assert family == "gait2392"
    np.testing.assert_allclose(np.degrees(theta[1]), [-90.651 + 30, -90.0 + 30 - 30, -18.675], atol=1e-9)
    with pytest.raises(ValueError, match="expected a column 'knee_angle_r'"):
        kin.lower_limb_angles({"hip_flexion_r": [0.0], "ankle_angle_r": [0.0]})


def test_radians_that_look_like_degrees_warn() -> None:
    table = {"hip_flexion_r": [0.0, 30.0], "knee_angle_r": [0.0, -60.0], "ankle_angle_r": [0.0, 5.0]}
    with pytest.warns(UserWarning, match="taken as radians look like degrees"):
        kin.lower_limb_angles(table)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        kin.lower_limb_angles(table, in_degrees=True)
