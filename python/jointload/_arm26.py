"""Straight-line sagittal geometry of OpenSim's arm26 model (Holzbaur, Murray and Delp 2005,
Ann. Biomed. Eng. 33:829, as adapted in the opensim-org/opensim-models repository,
Models/Arm26/arm26.osim at 3419cca1). Generated data, not hand-edited: every path point and
joint offset evaluated with OpenSim 4.6 in the default pose (arm hanging, elbow extended),
projected onto the sagittal plane (OpenSim's Z dropped; less than 1 % on the moment arms) and
expressed in jointload's frames (thorax points relative to the shoulder centre in the world
frame; link points in the link frame). The forearm and hand are one body in arm26, which has
no wrist joint; the forearm link runs from the elbow to the radial styloid.

Each muscle is the part of its path that crosses the joint(s): from its last point on the
origin body to its first on the insertion body (never farther from the model than its
first-to-last line). MOMENT_ARMS holds, per muscle, joint and angle (shoulder flexion 0/45/90
deg with the elbow extended; elbow flexion 0/60/120 deg with the arm hanging), OpenSim's moment
arm (Muscle.computeMomentArm, mm) and the straight line's in the same posture, at the model's
own size. The model wraps the triceps over the elbow and the long biceps over the humeral
head; straight lines miss both (see the errors)."""

from __future__ import annotations

from typing import Any

GEOMETRY: dict[str, Any] = {
    # Absolute link angles (deg) of the upper arm and forearm in the model's default pose.
    "default_angles_deg": [-88.7966, -90.2675],
    "segments": {"upper_arm": {"length": 0.29046}, "forearm": {"length": 0.23559}},
    "muscles": [
        {"group": "triceps_long", "osim": "TRIlong", "max_force": 798.52, "origin": {"body": "base", "point": [-0.0361, -0.00673]}, "insertion": {"body": "forearm", "point": [-0.01036, -0.02195]}, "spans": [1, 2]},
        {"group": "triceps_lateral", "osim": "TRIlat", "max_force": 624.3, "origin": {"body": "upper_arm", "point": [0.26714, -0.02305]}, "insertion": {"body": "forearm", "point": [-0.01036, -0.02195]}, "spans": [2]},
        {"group": "triceps_medial", "osim": "TRImed", "max_force": 624.3, "origin": {"body": "upper_arm", "point": [0.26714, -0.02305]}, "insertion": {"body": "forearm", "point": [-0.01036, -0.02195]}, "spans": [2]},
        {"group": "biceps_long", "osim": "BIClong", "max_force": 624.3, "origin": {"body": "base", "point": [-0.0114, 0.02091]}, "insertion": {"body": "forearm", "point": [0.04835, 0.00774]}, "spans": [1, 2]},
        {"group": "biceps_short", "osim": "BICshort", "max_force": 435.56, "origin": {"body": "base", "point": [0.01047, -0.03304]}, "insertion": {"body": "forearm", "point": [0.04835, 0.00774]}, "spans": [1, 2]},
        {"group": "brachialis", "osim": "BRA", "max_force": 987.26, "origin": {"body": "upper_arm", "point": [0.174, 0.00315]}, "insertion": {"body": "forearm", "point": [0.02391, -0.00309]}, "spans": [2]},
    ],
}

# (group, joint, angle in degrees of flexion, OpenSim mm, straight line mm)
MOMENT_ARMS: list[tuple[str, str, float, float, float]] = [
    ('triceps_long', 'shoulder', 0.0, -37.46, -36.5),
    ('triceps_long', 'shoulder', 45.0, -30.04, -29.25),
    ('triceps_long', 'shoulder', 90.0, -17.22, -7.76),
    ('triceps_long', 'elbow', 0.0, -20.1, -21.07),
    ('triceps_long', 'elbow', 60.0, -21.22, -20.98),
    ('triceps_long', 'elbow', 120.0, -19.69, -1.56),
    ('triceps_lateral', 'elbow', 0.0, -20.1, -20.34),
    ('triceps_lateral', 'elbow', 60.0, -21.22, -21.24),
    ('triceps_lateral', 'elbow', 120.0, -19.7, -9.84),
    ('triceps_medial', 'elbow', 0.0, -20.1, -20.34),
    ('triceps_medial', 'elbow', 60.0, -21.22, -21.24),
    ('triceps_medial', 'elbow', 120.0, -19.7, -9.84),
    ('biceps_long', 'shoulder', 0.0, 21.57, -9.92),
    ('biceps_long', 'shoulder', 45.0, 14.6, 7.16),
    ('biceps_long', 'shoulder', 90.0, -4.79, 20.67),
    ('biceps_long', 'elbow', 0.0, 9.38, 4.14),
    ('biceps_long', 'elbow', 60.0, 40.54, 41.51),
    ('biceps_long', 'elbow', 120.0, 45.64, 43.39),
    ('biceps_short', 'shoulder', 0.0, 7.43, 10.13),
    ('biceps_short', 'shoulder', 45.0, -28.84, -18.83),
    ('biceps_short', 'shoulder', 90.0, -32.06, -34.18),
    ('biceps_short', 'elbow', 0.0, 9.38, 7.02),
    ('biceps_short', 'elbow', 60.0, 40.54, 42.53),
    ('biceps_short', 'elbow', 120.0, 45.64, 42.25),
    ('brachialis', 'elbow', 0.0, 15.27, -2.54),
    ('brachialis', 'elbow', 60.0, 16.71, 16.87),
    ('brachialis', 'elbow', 120.0, 23.55, 23.67),
]
