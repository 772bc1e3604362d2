"""jointload.analyze against a walking trial whose motion is known in closed form
(jointload.synthetic): its exact derivatives and ground reaction give the exact joint loads
(the oracle), and the files analyze reads are written from the same curves."""

from __future__ import annotations

import math
import subprocess
import sys
from typing import Any

import numpy as np
import pytest

pytest.importorskip("scipy")

import jointload as jl  # noqa: E402
from jointload import io as jio  # noqa: E402
from jointload.synthetic import STRIDE, walking_trial  # noqa: E402

INNER = slice(5, -5)  # spline derivatives are least accurate at the ends of the record


@pytest.fixture(scope="module")
def trial():
    return walking_trial()


@pytest.fixture(scope="module")
def files(trial, tmp_path_factory):
    return trial.write(tmp_path_factory.mktemp("trial"))


def exact_analysis(trial, kinematics, grf, **kw):
    """No filter, interpolating quintic splines for the derivatives, every plate row loaded:
    what analyze computes is then the closed form up to the splines' error."""
    options = dict(plates={"1": "ground"}, cutoff=None, derivative="spline", grf_threshold=0.0)
    options.update(kw)
    return jl.analyze(trial.chain, kinematics, grf, **options)


def test_opensim_files_give_the_exact_joint_loads(trial, files):
    a = exact_analysis(trial, *files)
    ex = trial.exact
    assert a.family == "gait2392"
    np.testing.assert_allclose(a.time, trial.time, atol=1e-12)
    np.testing.assert_allclose(a.theta, trial.theta, atol=1e-12)
    np.testing.assert_allclose(a.base_acceleration[INNER], trial.base_acceleration[INNER], atol=1e-5)
    np.testing.assert_allclose(a.contact_forces, trial.contact_forces, atol=1e-9)
    # The load as applied (at the plate's origin, its moment about it) has the exact moment
    # about the hip as the load at the centre of pressure.
    def moment_about_hip(points, forces, moments):
        return points[..., 0] * forces[..., 1] - points[..., 1] * forces[..., 0] + moments

    np.testing.assert_allclose(
        moment_about_hip(a.contact_points, a.contact_forces, a.contact_moments),
        moment_about_hip(trial.contact_points, trial.contact_forces, trial.contact_moments),
        atol=1e-6,
    )
    # Joint torques up to 180 N m, joint forces up to 800 N.
    np.testing.assert_allclose(a.loads.joint_torque[INNER], ex.joint_torque[INNER], atol=0.01)
    np.testing.assert_allclose(a.loads.joint_force[INNER], ex.joint_force[INNER], atol=0.01)


def test_gait_coordinates_pose_the_limb_as_opensim_does():
    """Against OpenSim's own gait10dof18musc in a dozen poses (_opensim_poses, generated with
    OpenSim 4.6): the hip where OpenSim puts it, and the thigh, shank and foot pointing from
    joint centre to joint centre as OpenSim's do (within 1.5 deg: the model's knee centre slides
    a little with flexion, the straight-line chain's does not), for both sides."""
    from _opensim_poses import PELVIS, POSES

    for row in POSES:
        tilt, hip, knee, ankle = row["pose"]
        s = row["side"]
        chain = jl.models.lower_limb(75.0, 1.75, side="right" if s == "r" else "left",
                                     lengths={"thigh": 0.39585, "shank": 0.43})  # the model's own size
        table = {"time": np.arange(12) * 0.01, "pelvis_tilt": np.full(12, float(tilt)), "pelvis_tx": np.full(12, PELVIS[0]),
                 "pelvis_ty": np.full(12, PELVIS[1]), f"hip_flexion_{s}": np.full(12, float(hip)),
                 f"knee_angle_{s}": np.full(12, float(knee)), f"ankle_angle_{s}": np.full(12, float(ankle))}
        a = jl.analyze(chain, table, in_degrees=True, cutoff=None)
        np.testing.assert_allclose(a.base_position[0], row["hip"], atol=2e-6, err_msg=str(row))
        for i, (p, d) in enumerate((("hip", "knee"), ("knee", "ankle"), ("ankle", "mtp"))):
            v = np.subtract(row[d], row[p])
            expected = math.degrees(math.atan2(v[1], v[0]))
            got = math.degrees(a.theta[0, i])
            assert abs((got - expected + 180.0) % 360.0 - 180.0) < 1.5, (row, i, got, expected)


def test_link_angle_columns_and_the_base_position(trial):
    # A chain's own link names as columns: absolute angles, and <base>_tx/_ty the hip's position.
    hip = trial.hip_position
    table = {"time": trial.time, "thigh": trial.theta[:, 0], "shank": trial.theta[:, 1], "foot": trial.theta[:, 2],
             "pelvis_tx": hip[:, 0], "pelvis_ty": hip[:, 1]}
    grf = {"time": trial.grf_time, **trial.grf}
    a = exact_analysis(trial, table, grf)
    assert a.family is None and "link name" in a.provenance["columns"]
    np.testing.assert_allclose(a.base_acceleration[INNER], trial.base_acceleration[INNER], atol=1e-5)
    np.testing.assert_allclose(a.loads.joint_torque[INNER], trial.exact.joint_torque[INNER], atol=0.01)
    # The same columns under other names, through mapping=.
    renamed = {"time": trial.time, "a": table["thigh"], "b": table["shank"], "c": table["foot"], "x": hip[:, 0],
               "y": hip[:, 1]}
    b = exact_analysis(trial, renamed, grf, mapping={"thigh": "a", "shank": "b", "foot": "c", "pelvis_tx": "x",
                                                     "pelvis_ty": "y"})
    np.testing.assert_array_equal(b.loads.joint_torque, a.loads.joint_torque)
    with pytest.raises(ValueError, match="mapping: expected keys among"):
        exact_analysis(trial, renamed, grf, mapping={"femur": "a"})


def test_opensim_4_state_paths_are_read_too(trial):
    """OpenSim 4 states tables name coordinates by path (/jointset/<joint>/<coordinate>/value)."""
    plain = {"time": trial.time, **trial.coordinates}
    joint = {"pelvis_tilt": "ground_pelvis", "pelvis_tx": "ground_pelvis", "pelvis_ty": "ground_pelvis",
             "hip_flexion_r": "hip_r", "knee_angle_r": "knee_r", "ankle_angle_r": "ankle_r"}
    paths = {"time": trial.time, **{f"/jointset/{joint[k]}/{k}/value": v for k, v in trial.coordinates.items()}}
    grf = {"time": trial.grf_time, **trial.grf}
    a = jl.analyze(trial.chain, plain, grf, plates={"1": "ground"}, in_degrees=True)
    b = jl.analyze(trial.chain, paths, grf, plates={"1": "ground"}, in_degrees=True)
    np.testing.assert_array_equal(b.base_acceleration, a.base_acceleration)
    np.testing.assert_array_equal(b.loads.joint_torque, a.loads.joint_torque)
    half = {k: v for k, v in plain.items() if k != "pelvis_ty"}
    with pytest.raises(ValueError, match="expected a column 'pelvis_ty' beside the other pelvis translation"):
        jl.analyze(trial.chain, half, in_degrees=True)


def test_files_and_tables_give_identical_results(trial, files):
    from_files = jl.analyze(trial.chain, *files, plates={"1": "ground"})
    tables = {"time": trial.time, **trial.coordinates}
    from_tables = jl.analyze(trial.chain, tables, {"time": trial.grf_time, **trial.grf}, plates={"1": "ground"},
                             in_degrees=True)
    for name in ("theta", "theta_dot", "theta_ddot", "base_acceleration", "contact_forces", "contact_moments"):
        np.testing.assert_array_equal(getattr(from_files, name), getattr(from_tables, name))
    np.testing.assert_array_equal(from_files.loads.joint_force, from_tables.loads.joint_force)


def test_filtering_recovers_the_loads_from_noisy_angles(tmp_path):
    """0.3 deg of noise on every angle (0.3 mm on the pelvis): filtered at 6 Hz the torques over
    stance (away from heel strike and toe-off) stay within a few N m of the exact ones, where
    central differences of the raw angles are off by hundreds."""
    noisy = walking_trial(noise_deg=0.3, seed=1)
    ik, grf = noisy.write(tmp_path)
    stance = (noisy.time > 0.05) & (noisy.time < 0.6 * STRIDE - 0.05)
    exact = noisy.exact.joint_torque[stance]
    filtered = jl.analyze(noisy.chain, ik, grf, plates={"1": "ground"}).loads.joint_torque[stance]
    raw = jl.analyze(noisy.chain, ik, grf, plates={"1": "ground"}, cutoff=None).loads.joint_torque[stance]
    rms = np.sqrt(np.mean((filtered - exact) ** 2, axis=0))
    # Hip, knee, ankle: the exact torques span about 250, 200 and 130 N m over stance. The
    # filter's own bias (6 Hz on a motion with content near it) is most of the error.
    assert np.all(rms < [12.0, 5.0, 3.0]), rms
    assert np.max(np.abs(raw - exact)) > 100.0


def test_rajagopal_family_and_the_left_side(trial):
    s = {"time": trial.time, **trial.coordinates}
    gait2392 = jl.analyze(trial.chain, s, plates={"1": "ground"}, in_degrees=True, cutoff=None)
    # Rajagopal 2015: knee flexion positive, and knee_angle_r_beta columns.
    raj = dict(s, knee_angle_r=-s["knee_angle_r"], knee_angle_r_beta=-s["knee_angle_r"])
    r = jl.analyze(trial.chain, raj, plates={"1": "ground"}, in_degrees=True, cutoff=None)
    assert r.family == "rajagopal2015" and gait2392.family == "gait2392"
    np.testing.assert_array_equal(r.theta, gait2392.theta)
    # OpenSim's generalised forces: the knee's sign follows the family's knee axis.
    knee = gait2392.loads.joint_torque[:, 1]
    np.testing.assert_array_equal(gait2392.columns()[0]["knee_angle_r_moment"], knee)
    np.testing.assert_array_equal(r.columns()[0]["knee_angle_r_moment"], -knee)
    np.testing.assert_array_equal(r.columns()[0]["hip_flexion_r_moment"], gait2392.loads.joint_torque[:, 0])
    # The left limb reads the _l columns.
    left_chain = jl.models.lower_limb(75.0, 1.75, side="left")
    left = {k.replace("_r", "_l") if k.endswith("_r") else k: v for k, v in s.items()}
    lft = jl.analyze(left_chain, left, in_degrees=True, cutoff=None)
    np.testing.assert_array_equal(lft.theta, gait2392.theta)
    assert "ankle_angle_l_moment" in lft.columns()[0]
    with pytest.raises(ValueError, match="kinematics: expected a column 'hip_flexion_l'"):
        jl.analyze(left_chain, s, in_degrees=True, cutoff=None)


def test_plates_are_routed_and_summed(trial, files):
    ik, grf = files
    with pytest.raises(ValueError, match=r"plates: expected which of the file's plates \['1', '2'\]"):
        jl.analyze(trial.chain, ik, grf)
    by_prefix = jl.analyze(trial.chain, ik, grf, plates={"1_ground_force_": "ground"})
    by_key = jl.analyze(trial.chain, ik, grf, plates={"1": "ground"})
    np.testing.assert_array_equal(by_prefix.contact_forces, by_key.contact_forces)
    with pytest.raises(ValueError, match="plates: expected a plate among '1', '2'"):
        jl.analyze(trial.chain, ik, grf, plates={"3": "ground"})
    with pytest.raises(ValueError, match=r"plates: expected contacts among \['ground'\], found 'floor'"):
        jl.analyze(trial.chain, ik, grf, plates={"1": "floor"})
    # Two plates on one contact add up (force, and moment about the plates' origin).
    both = jl.analyze(trial.chain, ik, grf, plates={"1": "ground", "2": "ground"})
    second = jl.analyze(trial.chain, ik, grf, plates={"2": "ground"})
    np.testing.assert_allclose(both.contact_forces, by_key.contact_forces + second.contact_forces, atol=1e-9)
    np.testing.assert_allclose(both.contact_moments, by_key.contact_moments + second.contact_moments, atol=1e-9)


def test_a_plate_given_as_its_origin_and_whole_moment_is_the_same_load(trial, files):
    """A plate's load as a force at the centre of pressure with its free moment, or at the
    plate's origin with the whole moment about it: the same load, the same joint loads."""
    ik, grf = files
    table = {"time": trial.grf_time, **trial.grf}
    moved = dict(table)
    fx, fy = table["1_ground_force_vx"], table["1_ground_force_vy"]
    moved["1_ground_torque_z"] = table["1_ground_force_px"] * fy - table["1_ground_force_py"] * fx
    moved["1_ground_force_px"] = np.zeros_like(fx)
    moved["1_ground_force_py"] = np.zeros_like(fx)
    a = exact_analysis(trial, ik, moved)
    np.testing.assert_allclose(a.loads.joint_torque[INNER], trial.exact.joint_torque[INNER], atol=0.01)
    np.testing.assert_allclose(a.loads.joint_force[INNER], trial.exact.joint_force[INNER], atol=0.01)


def test_moving_the_labs_origin_changes_nothing(trial):
    """The pelvis and the centres of pressure in a frame 1 m back and 0.5 m down: the same
    joint loads (filtered as usual)."""
    s = {"time": trial.time, **trial.coordinates}
    g = {"time": trial.grf_time, **trial.grf}
    moved_s = dict(s, pelvis_tx=s["pelvis_tx"] + 1.0, pelvis_ty=s["pelvis_ty"] + 0.5)
    moved_g = dict(g)
    for p in ("1", "2"):
        moved_g[f"{p}_ground_force_px"] = g[f"{p}_ground_force_px"] + 1.0
        moved_g[f"{p}_ground_force_py"] = g[f"{p}_ground_force_py"] + 0.5
    a = jl.analyze(trial.chain, s, g, plates={"1": "ground"}, in_degrees=True)
    b = jl.analyze(trial.chain, moved_s, moved_g, plates={"1": "ground"}, in_degrees=True)
    np.testing.assert_allclose(b.loads.joint_torque, a.loads.joint_torque, atol=1e-6)
    np.testing.assert_allclose(b.loads.joint_force, a.loads.joint_force, atol=1e-6)


def test_side_named_plates_route_by_the_presets_side(trial):
    grf = {"time": trial.grf_time}
    for k, v in trial.grf.items():
        grf[k.replace("1_ground_force_", "ground_force_r_").replace("2_ground_force_", "ground_force_l_")
            .replace("1_ground_torque_", "ground_torque_r_").replace("2_ground_torque_", "ground_torque_l_")] = v
    s = {"time": trial.time, **trial.coordinates}
    a = jl.analyze(trial.chain, s, grf, in_degrees=True)
    b = jl.analyze(trial.chain, s, {"time": trial.grf_time, **trial.grf}, plates={"1": "ground"}, in_degrees=True)
    assert a.provenance["plates"] == {"r": "ground"}
    np.testing.assert_array_equal(a.contact_forces, b.contact_forces)


def test_an_unloaded_plate_does_not_load_the_foot(trial):
    """Under an unloaded plate the centre of pressure is junk (300 m here): a newton of noise
    on the force there would be hundreds of N m unless such rows count as unloaded."""
    clean = {"time": trial.grf_time, **trial.grf}
    noisy = dict(clean)
    rng = np.random.default_rng(3)
    unloaded = clean["1_ground_force_vy"] == 0.0
    noisy["1_ground_force_vy"] = np.where(unloaded, np.abs(rng.normal(0.0, 2.0, unloaded.size)), clean["1_ground_force_vy"])
    noisy["1_ground_force_vx"] = np.where(unloaded, rng.normal(0.0, 2.0, unloaded.size), clean["1_ground_force_vx"])
    s = {"time": trial.time, **trial.coordinates}
    ref = jl.analyze(trial.chain, s, clean, plates={"1": "ground"}, in_degrees=True)
    guarded = jl.analyze(trial.chain, s, noisy, plates={"1": "ground"}, in_degrees=True)
    np.testing.assert_array_equal(guarded.loads.joint_torque, ref.loads.joint_torque)
    unguarded = jl.analyze(trial.chain, s, noisy, plates={"1": "ground"}, in_degrees=True, grf_threshold=0.0)
    assert np.max(np.abs(unguarded.loads.joint_torque - ref.loads.joint_torque)) > 50.0


def test_time_guards_name_the_row(trial):
    s = {"time": trial.time.copy(), **trial.coordinates}
    s["time"][40] = s["time"][39]
    with pytest.raises(ValueError, match="expected increasing time, found .* at row 41"):
        jl.analyze(trial.chain, s, in_degrees=True)
    gap = {k: np.delete(v, [60, 61, 62]) for k, v in {"time": trial.time, **trial.coordinates}.items()}
    with pytest.raises(ValueError, match=r"found a gap of 0\.04 s before row 61"):
        jl.analyze(trial.chain, gap, in_degrees=True)


def test_degrees_taken_as_radians_warn(trial):
    table = {"time": trial.time, "thigh": np.degrees(trial.theta[:, 0]), "shank": np.degrees(trial.theta[:, 1]),
             "foot": np.degrees(trial.theta[:, 2])}
    with pytest.warns(UserWarning, match="look like degrees"):
        jl.analyze(trial.chain, table)
    a = jl.analyze(trial.chain, table, in_degrees=True, cutoff=None)
    np.testing.assert_allclose(a.theta, trial.theta, atol=1e-12)


def test_bad_arguments_are_named(trial, files, tmp_path):
    ik, grf = files
    with pytest.raises(FileNotFoundError, match="kinematics: expected a motion file, found no file"):
        jl.analyze(trial.chain, str(tmp_path / "missing.mot"))
    with pytest.raises(ValueError, match="cutoff: expected a frequency in"):
        jl.analyze(trial.chain, ik, cutoff=80.0)
    with pytest.raises(ValueError, match="muscles: expected None or 'static_optimization'"):
        jl.analyze(trial.chain, ik, muscles="so")  # type: ignore[arg-type]
    chain = jl.Chain([jl.Link("upper", 0.3, 2.0, (0.1, 0.0), 0.01)])
    with pytest.raises(ValueError, match=r"expected a column per link \['upper'\]"):
        jl.analyze(chain, ik)
    far = {"time": trial.grf_time + 10.0, **trial.grf}
    with pytest.raises(ValueError, match="grf: expected a record covering some of the motion's samples"):
        jl.analyze(trial.chain, ik, far, plates={"1": "ground"})
    with pytest.raises(ValueError, match="mapping: expected None, a dict of columns, 'gait2392' or 'rajagopal2015'"):
        jl.analyze(trial.chain, ik, mapping="gait2354")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"mapping='gait2392' names OpenSim coordinates"):
        jl.analyze(chain, ik, mapping="gait2392")
    with pytest.raises(ValueError, match="grf: expected a chain with a contact to put the force plates on"):
        jl.analyze(jl.Chain([jl.Link("thigh", 0.4, 7.0, (0.2, 0.0), 0.1), jl.Link("shank", 0.4, 3.0, (0.2, 0.0), 0.05),
                             jl.Link("foot", 0.14, 1.0, (0.05, 0.0), 0.004)]),
                   {"time": trial.time, "thigh": trial.theta[:, 0], "shank": trial.theta[:, 1], "foot": trial.theta[:, 2]},
                   grf)
    with pytest.raises(ValueError, match=r"expected at least 11 samples for derivative='savgol', found 8"):
        jl.analyze(trial.chain, {k: v[:8] for k, v in {"time": trial.time, **trial.coordinates}.items()},
                   in_degrees=True, cutoff=None, derivative="savgol")
    with pytest.raises(ValueError, match="formulation: 'proximal' takes the joint forces from the base's side"):
        jl.analyze(trial.chain, ik, grf, plates={"1": "ground"}, formulation="proximal")


def test_non_finite_values_are_errors_naming_where(trial):
    s = {"time": trial.time, **trial.coordinates}
    g = {"time": trial.grf_time, **trial.grf}
    bad = dict(s, pelvis_tx=s["pelvis_tx"].copy())
    bad["pelvis_tx"][7] = np.nan
    with pytest.raises(ValueError, match="expected finite pelvis_tx, pelvis_ty and pelvis_tilt"):
        jl.analyze(trial.chain, bad, in_degrees=True)
    # A NaN vertical force in stance is not an unloaded plate.
    nan_force = dict(g, **{"1_ground_force_vy": g["1_ground_force_vy"].copy()})
    nan_force["1_ground_force_vy"][500] = np.nan
    with pytest.raises(ValueError, match=r"plate '1': expected a finite force, found NaN or infinity at row 501 "
                                         r"\(time 0\.3 s\)"):
        jl.analyze(trial.chain, s, nan_force, plates={"1": "ground"}, in_degrees=True)
    nan_cop = dict(g, **{"1_ground_force_px": g["1_ground_force_px"].copy()})
    nan_cop["1_ground_force_px"][400] = np.nan  # loaded
    nan_cop["1_ground_force_px"][1200] = np.nan  # unloaded: ignored with its zero force
    with pytest.raises(ValueError, match=r"expected a finite centre of pressure and torque while loaded, found NaN or "
                                         r"infinity at row 401"):
        jl.analyze(trial.chain, s, nan_cop, plates={"1": "ground"}, in_degrees=True)
    nan_cop["1_ground_force_px"][400] = 1.0
    jl.analyze(trial.chain, s, nan_cop, plates={"1": "ground"}, in_degrees=True)


def test_a_knee_of_the_other_familys_sign_warns(trial):
    s = {"time": trial.time, **trial.coordinates}
    flexion_positive = dict(s, knee_angle_r=-s["knee_angle_r"])  # Rajagopal's sign, no _beta column
    with pytest.warns(UserWarning, match="knee_angle_r reaches [0-9]+ deg, flexion positive as in rajagopal2015's files"):
        jl.analyze(trial.chain, flexion_positive, in_degrees=True)
    raj = jl.analyze(trial.chain, flexion_positive, in_degrees=True, mapping="rajagopal2015")
    np.testing.assert_array_equal(raj.theta, jl.analyze(trial.chain, s, in_degrees=True).theta)
    with pytest.warns(UserWarning, match="knee_angle_r reaches -[0-9]+ deg, flexion negative as in gait2392's files"):
        jl.analyze(trial.chain, s, in_degrees=True, mapping="rajagopal2015")


def test_a_shorter_force_record_keeps_the_common_window(trial, files):
    ik, _ = files
    keep = (trial.grf_time >= 0.0) & (trial.grf_time <= 1.0)
    grf = {"time": trial.grf_time[keep], **{k: v[keep] for k, v in trial.grf.items()}}
    a = jl.analyze(trial.chain, ik, grf, plates={"1": "ground"})
    assert a.time[0] >= 0.0 - 1e-12 and a.time[-1] <= 1.0 + 1e-12
    assert a.provenance["time_window_s"] == (pytest.approx(0.0, abs=1e-12), pytest.approx(1.0))


def test_static_optimization_gives_the_joint_forces_of_its_muscles(trial, files):
    a = jl.analyze(trial.chain, *files, plates={"1": "ground"}, muscles="static_optimization")
    so = a.static_optimization
    assert so is not None and np.all(so.status == "optimal")
    again = trial.chain.inverse_dynamics(
        a.theta, a.theta_dot, a.theta_ddot, muscle_forces=so.muscle_forces, contact_forces=a.contact_forces,
        contact_points=a.contact_points, contact_point_frame="world", contact_moments=a.contact_moments,
        base_acceleration=a.base_acceleration,
    )
    np.testing.assert_array_equal(a.loads.joint_force, again.joint_force)
    # The muscles meet the joint torques.
    np.testing.assert_allclose(a.loads.muscle_torque, a.loads.joint_torque, atol=1e-6)
    cols, units = a.columns()
    np.testing.assert_array_equal(cols["vasti_force"], so.muscle_forces[:, list(trial.chain.muscle_names).index("vasti")])
    assert units["vasti_force"] == "N"


def test_exports_round_trip(trial, files, tmp_path):
    a = jl.analyze(trial.chain, *files, plates={"1": "ground"})
    cols, units = a.columns()
    k = list(trial.chain.joint_names).index("knee")
    np.testing.assert_array_equal(cols["knee_torque"], a.loads.joint_torque[:, k])
    np.testing.assert_array_equal(cols["knee_on_shank_in_ground_fy"], -a.loads.joint_force[:, k, 1])
    np.testing.assert_array_equal(cols["knee_compression"], a.loads.joint_force_in_link_frame()[:, k, 0])
    a.to_sto(tmp_path / "loads.sto")
    back = jio.read_sto(tmp_path / "loads.sto")
    assert list(back.columns) == list(cols)
    for name, values in cols.items():
        np.testing.assert_array_equal(np.asarray(back[name]), values)
    assert back.attrs["header"]["jointload_cutoff_hz"] == "6.0"
    a.to_csv(tmp_path / "loads.csv")
    csv = jio.read_csv(tmp_path / "loads.csv")
    np.testing.assert_array_equal(np.asarray(csv["ankle_shear"]), cols["ankle_shear"])
    pd = pytest.importorskip("pandas")
    frame = a.to_dataframe()
    assert isinstance(frame, pd.DataFrame) and frame.index.name == "time"
    assert frame.attrs["units"]["knee_torque"] == "N m"
    np.testing.assert_array_equal(frame["hip_shear"].to_numpy(), cols["hip_shear"])


def test_to_xarray(trial, files):
    xr = pytest.importorskip("xarray")
    a = jl.analyze(trial.chain, *files, plates={"1": "ground"}, muscles="static_optimization")
    ds = a.to_xarray()
    assert isinstance(ds, xr.Dataset)
    assert list(ds["joint"].values) == ["hip", "knee", "ankle"]
    assert ds["joint_torque"].attrs["units"] == "N m"
    np.testing.assert_array_equal(ds["joint_force_in_link_frame"].sel(joint="knee", component="shear").values,
                                  a.loads.joint_force_in_link_frame()[:, 1, 1])
    np.testing.assert_array_equal(ds["muscle_forces"].sel(muscle="soleus").values,
                                  a.static_optimization.muscle_forces[:, list(trial.chain.muscle_names).index("soleus")])


def test_plot_writes_a_png(trial, files, tmp_path):
    pytest.importorskip("matplotlib")
    a = jl.analyze(trial.chain, *files, plates={"1": "ground"})
    fig = a.plot(tmp_path / "loads.png")
    assert (tmp_path / "loads.png").stat().st_size > 10_000
    assert fig.axes[1].get_xlabel() == "time (s)"
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == ["hip", "knee", "ankle"]
    with pytest.raises(ValueError, match="joint: expected one of"):
        a.plot(joint="elbow")


# --- the command line --------------------------------------------------------------------------


def run(*args: str, cwd: str | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "jointload", "analyze", *args], capture_output=True, text=True,
                          timeout=120, cwd=cwd)


def test_command_line_writes_what_the_api_computes(trial, files, tmp_path):
    ik, grf = files
    out = tmp_path / "loads.sto"
    done = run("--model", "lower_limb", "--kinematics", ik, "--grf", grf, "--plate", "1=ground", "-o", str(out))
    assert done.returncode == 0, done.stderr
    assert "knee: torque" in done.stdout and str(out) in done.stdout
    api = jl.analyze(jl.models.lower_limb(75.0, 1.75), ik, grf, plates={"1": "ground"})
    back = jio.read_sto(out)
    for name, values in api.columns()[0].items():
        np.testing.assert_array_equal(np.asarray(back[name]), values)
    # A saved model gives the same; CSV by suffix.
    model = tmp_path / "model.json"
    model.write_text(trial.chain.to_json())
    done = run("--model", str(model), "--kinematics", ik, "--grf", grf, "--plate", "1=ground", "-o",
               str(tmp_path / "loads.csv"))
    assert done.returncode == 0, done.stderr
    np.testing.assert_array_equal(np.asarray(jio.read_csv(tmp_path / "loads.csv")["knee_shear"]),
                                  np.asarray(back["knee_shear"]))


@pytest.mark.parametrize(
    "args, message",
    [
        (["--kinematics", "{missing}"], "kinematics: expected a motion file, found no file"),
        (["--kinematics", "{bad_column}"], "expected a column 'knee_angle_r'"),
        (["--kinematics", "{ik}", "--cutoff", "six"], "cut-off: expected a number of Hz, found 'six'"),
        (["--kinematics", "{ik}", "--cutoff", "-3"], "cut-off: expected a finite number > 0 Hz"),
        (["--kinematics", "{ik}", "-o", "{nowhere}"], "-o: expected a path in an existing folder"),
        (["--kinematics", "{ik}", "-o", "{tmp}/loads.txt"], "-o: expected a .sto, .mot or .csv path"),
        (["--kinematics", "{ik}", "--model", "lower_leg"], "--model: expected a model JSON file or one of"),
        (["--kinematics", "{ik}", "--grf", "{grf}", "--plate", "1"], "--plate: expected PLATE=CONTACT"),
        (["--kinematics", "{ik}", "--grf", "{grf}", "--plate", "7=ground"], "plates: expected a plate among"),
        (["--kinematics", "{ik}", "--grf", "{grf}"], "plates: expected which of the file's plates"),
        (["--kinematics", "{truncated}"], "expected 7 values, found 3 (a truncated line?)"),
        (["--kinematics", "{ik}", "--model", "{bad_json}"], "json: invalid type: integer `3`, expected a sequence"),
        (["--kinematics", "{ik}", "--plot", "{tmp}/loads.txt"], "--plot: expected a .png, .pdf, .svg path"),
        (["--kinematics", "{ik}", "--plate", "1=ground"], "--plate: expected with --grf"),
        (["--kinematics", "{ik}", "--threads", "0"], "--threads: expected a whole number >= 1, found 0"),
        (["--kinematics", "{binary}"], "expected a text file (UTF-8)"),
        (["--kinematics", "{tmp}"], "kinematics: expected a motion file, found no file"),
    ],
)
def test_command_line_mistakes_exit_2_with_one_line(files, tmp_path, args, message):
    ik, grf = files
    bad_column = tmp_path / "bad.mot"
    table = jio.read_sto(ik)
    jio.write_sto(bad_column, {k: np.asarray(table[k]) for k in table.columns if k != "knee_angle_r"}, in_degrees=True)
    truncated = tmp_path / "truncated.mot"
    text = open(ik).read().rstrip("\n").split("\n")
    truncated.write_text("\n".join(text[:-1] + ["\t".join(text[-1].split("\t")[:3])]) + "\n")
    bad_json = tmp_path / "bad.json"
    bad_json.write_text("{\"links\": 3}")
    binary = tmp_path / "binary.mot"
    binary.write_bytes(bytes(range(256)) * 4)
    fill = dict(missing=str(tmp_path / "missing.mot"), bad_column=str(bad_column), ik=ik, grf=grf,
                nowhere=str(tmp_path / "no" / "such" / "loads.sto"), tmp=str(tmp_path), truncated=str(truncated),
                bad_json=str(bad_json), binary=str(binary))
    full = [a.format(**fill) for a in args]
    if "--model" not in full:
        full = ["--model", "lower_limb", *full]
    if "-o" not in full:
        full += ["-o", str(tmp_path / "out.sto")]
    done = run(*full)
    assert done.returncode == 2, (done.stdout, done.stderr)
    last = done.stderr.strip().splitlines()[-1]
    assert message in last, done.stderr
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "out.sto").exists()


def test_help_ends_with_examples():
    done = subprocess.run([sys.executable, "-m", "jointload", "analyze", "--help"], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0
    assert "examples:" in done.stdout and "--plate 1=ground" in done.stdout


def test_io_force_plates_by_number_and_by_side():
    n = 4
    table = {"time": np.arange(n) * 0.01}
    for prefix in ("ground_force_", "1_ground_force_", "ground_force_l_"):
        for a in "xyz":
            table[f"{prefix}v{a}"] = np.full(n, 1.0)
            table[f"{prefix}p{a}"] = np.full(n, 2.0)
    table["1_ground_torque_z"] = np.full(n, 3.0)
    table["ground_torque_l_z"] = np.full(n, 4.0)
    plates = jio.force_plates(table)
    assert sorted(plates) == ["", "1", "l"]
    assert plates["1"].torque[0, 2] == 3.0 and plates["l"].torque[0, 2] == 4.0 and plates[""].torque[0, 2] == 0.0
    assert plates["l"].columns["force"] == ("ground_force_l_vx", "ground_force_l_vy", "ground_force_l_vz")
    del table["1_ground_force_vy"]
    with pytest.raises(ValueError, match="plate '1': expected a column '1_ground_force_vy'"):
        jio.force_plates(table)
    assert math.isclose(float(plates[""].point[0, 0]), 2.0)


# --- the worked example ------------------------------------------------------------------------

ROOT = __import__("pathlib").Path(__file__).resolve().parents[2]


def worked_example_numbers(folder) -> dict[str, str]:
    """The README's worked-example table, recomputed: the example script's files through the
    command line's analysis, and the exact trial through the same static optimisation."""
    done = subprocess.run([sys.executable, str(ROOT / "examples" / "gait_trial.py"), str(folder)], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    tr = walking_trial(noise_deg=0.3, seed=1)
    a = jl.analyze(jl.models.lower_limb(75.0, 1.75), folder / "ik.mot", folder / "grf.mot", plates={"1": "ground"},
                   muscles="static_optimization")
    common: dict[str, Any] = dict(contact_forces=tr.contact_forces, contact_points=tr.contact_points, contact_point_frame="world",
                  contact_moments=tr.contact_moments, base_acceleration=tr.base_acceleration)
    so = tr.chain.static_optimization(tr.theta, tr.theta_dot, tr.theta_ddot, **common)
    ex = tr.chain.inverse_dynamics(tr.theta, tr.theta_dot, tr.theta_ddot, muscle_forces=so.muscle_forces, **common)
    bw = 75.0 * 9.81
    stance = (a.time >= 0.0) & (a.time <= 0.66)
    t = a.time[stance]
    cells = []
    for loads in (a.loads, ex):
        knee = loads.joint_force_in_link_frame()[stance, 1]
        comp, shear, tau = knee[:, 0], knee[:, 1], loads.joint_torque[stance, 1]
        i, j = int(np.argmax(comp)), int(np.argmax(shear))
        cells.append({
            "peak": (f"{comp[i]:.0f} N", f"{comp[i] / bw:.2f}", f"{t[i]:.2f} s"),
            "first": f"{comp[t < 0.3].max():.0f} N",
            "shear": f"{shear[j]:.0f} N at {t[j]:.2f} s",
            "torque": f"{tau.min():.1f} to {tau.max():.1f} N·m".replace("-", "−"),
        })
    files, exact = cells
    return {
        "peak compression": f"| peak compression | {files['peak'][0]} ({files['peak'][1]} body weights) at "
        f"{files['peak'][2]} | {exact['peak'][0]} ({exact['peak'][1]}) at {exact['peak'][2]} |",
        "first": f"| first compression peak (< 0.3 s) | {files['first']} | {exact['first']} |",
        "shear": f"| peak shear on the tibia (anterior) | {files['shear']} | {exact['shear']} |",
        "torque": f"| knee torque | {files['torque']} | {exact['torque']} |",
    }


def test_the_readmes_worked_example_table_is_what_the_example_gives(tmp_path):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    for key, line in worked_example_numbers(tmp_path).items():
        assert line in readme, f"{key}: the README should say\n{line}"
