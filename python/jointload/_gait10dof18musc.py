"""Straight-line sagittal geometry of the right lower limb of OpenSim's gait10dof18musc model
(Delp et al. 1990, IEEE Trans. Biomed. Eng. 37:757, geometry; the opensim-org/opensim-models
repository, Models/Gait10dof18musc/gait10dof18musc.osim at 0e6c823d). Generated data, not
hand-edited: every muscle path point and joint offset evaluated with OpenSim 4.6 in the default
pose (all coordinates 0), projected onto the sagittal plane (OpenSim's Z dropped) and expressed
in jointload's frames (pelvis points relative to the hip centre in the world frame; link points in
the link frame, x from the joint toward the next one, y anterior for the thigh and shank).

Each muscle is one straight line: either its first to its last path point ("ends") or the part
of its path that crosses the joint(s), from its last point on the origin body to its first on the
insertion body ("crossing"), whichever reproduces the model's moment arms better over
MOMENT_ARMS (the wrapping path of iliopsoas and gluteus maximus over the pelvis, and tibialis
anterior's retinaculum, are only seen by the crossing part). MOMENT_ARMS holds, per muscle,
joint and angle (hip flexion 0/30/60 deg, knee flexion 0/45/90 deg, ankle dorsiflexion
-20/0/20 deg, the other coordinates 0), OpenSim's moment arm (Muscle.computeMomentArm, mm) and
the straight line's in the same posture, at the model's own size. The model's knee translates
with flexion (about 20 mm over 0-90 deg); the straight-line chain keeps the knee centre fixed."""

from __future__ import annotations

from typing import Any

GEOMETRY: dict[str, Any] = {
    # Absolute link angles (deg) of thigh, shank and foot in the model's default pose.
    "default_angles_deg": [-90.651, -90.0, -18.675],
    # The hip centre in the pelvis frame (hip_r's parent offset frame, read with OpenSim 4.6
    # from the same file; x forward, y up, the model's z of 0.0835 dropped), m: where J_1 sits
    # relative to the pelvis origin that pelvis_tx and pelvis_ty place.
    "hip_in_pelvis": [-0.0707, -0.0661],
    "segments": {"thigh": {"length": 0.39585}, "shank": {"length": 0.43}, "foot": {"length": 0.13726}},
    "muscles": [
        {"group": "hamstrings", "osim": "hamstrings_r", "max_force": 2700.0, "line": "crossing", "origin": {"body": "pelvis", "point": [-0.05526, -0.03647]}, "insertion": {"body": "shank", "point": [0.036, -0.0301]}, "spans": [1, 2]},
        {"group": "biceps_femoris_short_head", "osim": "bifemsh_r", "max_force": 804.0, "line": "crossing", "origin": {"body": "thigh", "point": [0.21103, 0.0074]}, "insertion": {"body": "shank", "point": [0.036, -0.0301]}, "spans": [2]},
        {"group": "gluteus_maximus", "osim": "glut_max_r", "max_force": 1944.0, "line": "crossing", "origin": {"body": "pelvis", "point": [-0.0669, 0.0141]}, "insertion": {"body": "thigh", "point": [0.05348, -0.04199]}, "spans": [1]},
        {"group": "iliopsoas", "osim": "iliopsoas_r", "max_force": 2342.0, "line": "crossing", "origin": {"body": "pelvis", "point": [0.0419, -0.0144]}, "insertion": {"body": "thigh", "point": [0.05068, 0.00218]}, "spans": [1]},
        {"group": "rectus_femoris", "osim": "rect_fem_r", "max_force": 1169.0, "line": "ends", "origin": {"body": "pelvis", "point": [0.0412, 0.035]}, "insertion": {"body": "shank", "point": [-0.02098, 0.06176]}, "spans": [1, 2]},
        {"group": "vasti", "osim": "vasti_r", "max_force": 5000.0, "line": "ends", "origin": {"body": "thigh", "point": [0.19206, 0.03119]}, "insertion": {"body": "shank", "point": [-0.02529, 0.05546]}, "spans": [2]},
        {"group": "gastrocnemius", "osim": "gastroc_r", "max_force": 2500.0, "line": "ends", "origin": {"body": "thigh", "point": [0.39309, -0.01453]}, "insertion": {"body": "foot", "point": [-0.0427, -0.02599]}, "spans": [2, 3]},
        {"group": "soleus", "osim": "soleus_r", "max_force": 5137.0, "line": "ends", "origin": {"body": "shank", "point": [0.1533, -0.0024]}, "insertion": {"body": "foot", "point": [-0.0427, -0.02599]}, "spans": [3]},
        {"group": "tibialis_anterior", "osim": "tib_ant_r", "max_force": 3000.0, "line": "crossing", "origin": {"body": "shank", "point": [0.3951, 0.0329]}, "insertion": {"body": "foot", "point": [0.07199, -0.00116]}, "spans": [3]},
    ],
}

# (group, joint, angle in degrees of flexion / dorsiflexion, OpenSim mm, straight line mm)
MOMENT_ARMS: list[tuple[str, str, float, float, float]] = [
    ('hamstrings', 'hip', 0.0, -56.75, -57.09),
    ('hamstrings', 'hip', 30.0, -65.87, -66.2),
    ('hamstrings', 'hip', 60.0, -57.3, -57.55),
    ('hamstrings', 'knee', 0.0, -27.52, -31.94),
    ('hamstrings', 'knee', 45.0, -33.85, -46.78),
    ('hamstrings', 'knee', 90.0, -17.38, -34.62),
    ('biceps_femoris_short_head', 'knee', 0.0, -20.36, -23.27),
    ('biceps_femoris_short_head', 'knee', 45.0, -33.75, -43.61),
    ('biceps_femoris_short_head', 'knee', 90.0, -23.63, -43.03),
    ('gluteus_maximus', 'hip', 0.0, -55.65, -58.1),
    ('gluteus_maximus', 'hip', 30.0, -45.83, -46.88),
    ('gluteus_maximus', 'hip', 60.0, -31.97, -32.47),
    ('iliopsoas', 'hip', 0.0, 38.53, 38.74),
    ('iliopsoas', 'hip', 30.0, 43.12, 43.78),
    ('iliopsoas', 'hip', 60.0, 43.68, 36.14),
    ('rectus_femoris', 'hip', 0.0, 42.52, 42.54),
    ('rectus_femoris', 'hip', 30.0, 53.25, 53.28),
    ('rectus_femoris', 'hip', 60.0, 50.55, 50.58),
    ('rectus_femoris', 'knee', 0.0, 49.72, 62.53),
    ('rectus_femoris', 'knee', 45.0, 45.45, 57.68),
    ('rectus_femoris', 'knee', 90.0, 26.93, 24.05),
    ('vasti', 'knee', 0.0, 48.72, 58.14),
    ('vasti', 'knee', 45.0, 41.46, 54.56),
    ('vasti', 'knee', 90.0, 27.7, 27.04),
    ('gastrocnemius', 'knee', 0.0, -21.42, -14.68),
    ('gastrocnemius', 'knee', 45.0, -18.1, -11.59),
    ('gastrocnemius', 'knee', 90.0, -14.09, -1.35),
    ('gastrocnemius', 'ankle', -20.0, -49.74, -49.93),
    ('gastrocnemius', 'ankle', 0.0, -48.01, -47.79),
    ('gastrocnemius', 'ankle', 20.0, -40.98, -40.4),
    ('soleus', 'ankle', -20.0, -49.93, -49.94),
    ('soleus', 'ankle', 0.0, -46.4, -46.41),
    ('soleus', 'ankle', 20.0, -38.23, -38.24),
    ('tibialis_anterior', 'ankle', -20.0, 41.01, 41.08),
    ('tibialis_anterior', 'ankle', 0.0, 45.97, 46.08),
    ('tibialis_anterior', 'ankle', 20.0, 47.73, 47.93),
]
