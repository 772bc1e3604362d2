"""Ready-made chains for a subject: named joints, muscles with their maximum forces, and the
source of every number.

* :func:`lower_limb` — pelvis (the base, which may translate), thigh, shank and foot of one
  side; hip, knee and ankle; the nine sagittal muscle groups of OpenSim's gait10dof18musc
  (Delp et al. 1990 geometry) as straight lines; a ``ground`` contact on the foot.
* :func:`upper_limb` — thorax (the base), upper arm and forearm + hand; shoulder and elbow;
  the six muscles of OpenSim's arm26 (Holzbaur et al. 2005 geometry) as straight lines.
* :func:`lifting` — pelvis (the base, fixed), trunk (head, neck, thorax and abdomen), both
  upper arms, forearms and hands as one arm; low back, shoulder, elbow and wrist; an equivalent
  erector spinae at the low back; a ``load`` contact in the hands, for the low back's
  compression and shear when lifting.
* :func:`leg_extension` — the seated knee extension on a bench (the demo's model): thigh as
  the base, shank + foot one link, quadriceps (patellar tendon) and two hamstrings.

Reading joint torques anatomically: jointload's joint torque is counter-clockwise positive
(the torque on link k at its proximal joint, world frame X forward and Y up). For the
sagittal presets here, the subject faces +X and is seen from the right, so a positive torque
is hip flexion, knee extension, ankle dorsiflexion, low back extension, shoulder flexion and
elbow flexion; :func:`anatomical_moments` returns the joint torques under those names (negate
for the opposite motion).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

import jointload as jl
from jointload import _arm26, _gait10dof18musc
from jointload import anthropometry as an

__all__ = [
    "ANATOMICAL",
    "MOMENT_ARM_ERRORS",
    "UPPER_LIMB_MOMENT_ARM_ERRORS",
    "anatomical_moments",
    "LIFTING_ERECTOR_SPINAE_MOMENT_ARMS",
    "NIOSH_COMPRESSION_ACTION_LIMIT",
    "leg_extension",
    "lifting",
    "lower_limb",
    "upper_limb",
]

# What a positive (counter-clockwise) joint torque means at a named joint of a sagittal chain
# facing +X, seen from the right.
ANATOMICAL: dict[str, str] = {
    "hip": "hip flexion",
    "knee": "knee extension",
    "ankle": "ankle dorsiflexion",
    "low_back": "low back extension",
    "shoulder": "shoulder flexion",
    "elbow": "elbow flexion",
}

# --- leg extension -----------------------------------------------------------------------------

# Attachment points, m. Thigh (base) points are in the world frame (origin at the knee, X
# forward, Y up: the thigh's anterior surface faces +Y, the hip is at -X); shank points are in
# the shank frame (x from the knee toward the ankle, y anterior). With them the quadriceps'
# moment arm about the knee grows from about 27 mm at 90 deg of flexion to about 54 mm at full
# extension, in the range of in-vivo MRI data (about 20 mm in deep flexion to 50 mm near
# extension), and the patellar tendon pulls the tibia anteriorly near extension and
# posteriorly in deep flexion, as reported.
PATELLA_INFERIOR_POLE = (0.020, 0.050)
TIBIAL_TUBEROSITY = (0.060, 0.035)
ISCHIAL_TUBEROSITY = (-0.410, -0.060)
SEMIMEMBRANOSUS_INSERTION = (0.025, -0.030)
BICEPS_FEMORIS_INSERTION = (0.020, -0.035)

# Rajagopal et al. (2015), IEEE Trans. Biomed. Eng. 63:2068, maximal isometric forces, N: the
# quadriceps' four heads share the patellar tendon (rectus femoris 2192, vastus lateralis
# 5149, vastus medialis 2748, vastus intermedius 1697).
QUADRICEPS_MAX = 2192.0 + 5149.0 + 2748.0 + 1697.0
BICEPS_FEMORIS_LONG_HEAD_MAX = 1313.0
SEMIMEMBRANOSUS_MAX = 2201.0


def leg_extension(body_mass: float = 75.0, height: float = 1.75) -> jl.Chain:
    """The seated leg extension: the thigh horizontal and fixed (the base), the shank and foot
    one link (Winter 2009, Table 4.1, "foot + leg": mass 0.061 of body mass, centre of mass
    0.606 of the leg length from the knee, radius of gyration 0.416; leg length 0.246 of
    stature), its joint the knee; the quadriceps through the patellar tendon and the biceps
    femoris long head and semimembranosus from the ischial tuberosity (F_max from Rajagopal et
    al. 2015); an ``ankle_weight`` contact at the malleolus. World origin at the knee; theta is
    the shank's absolute angle (knee flexion = -theta)."""
    shank = an.segment("foot + leg", body_mass, height)
    length = shank.length
    return jl.Chain(
        links=[shank.link("shank_foot", joint="knee")],
        base=jl.Base("thigh"),
        muscles=[
            jl.Muscle("quadriceps", origin=("thigh", PATELLA_INFERIOR_POLE), insertion=("shank_foot", TIBIAL_TUBEROSITY),
                      max_force=QUADRICEPS_MAX),
            jl.Muscle("biceps_femoris_long_head", origin=("thigh", ISCHIAL_TUBEROSITY),
                      insertion=("shank_foot", BICEPS_FEMORIS_INSERTION), max_force=BICEPS_FEMORIS_LONG_HEAD_MAX),
            jl.Muscle("semimembranosus", origin=("thigh", ISCHIAL_TUBEROSITY),
                      insertion=("shank_foot", SEMIMEMBRANOSUS_INSERTION), max_force=SEMIMEMBRANOSUS_MAX),
        ],
        contacts=[jl.Contact("ankle_weight", link="shank_foot", point=(length, 0.0))],
        metadata={"model": "leg_extension", "body_mass": f"{body_mass:g}", "height": f"{height:g}"},
    )


# --- lower limb -----------------------------------------------------------------------------


def _scaled_muscles(geometry: list[dict], bodies: dict[str, tuple[str, float]]) -> list[jl.Muscle]:
    """A generated model's straight-line muscles on the chain: each end's body renamed and its
    point scaled as ``bodies`` says (model body -> (chain body, the segment's length ratio))."""

    def at(end: dict) -> tuple[str, tuple[float, float]]:
        name, k = bodies[end["body"]]
        return name, (end["point"][0] * k, end["point"][1] * k)

    return [
        jl.Muscle(m["group"], origin=at(m["origin"]), insertion=at(m["insertion"]), max_force=m["max_force"])
        for m in geometry
    ]


def _limb_options(side: str, lengths: dict[str, float] | None, keys: tuple[str, str]) -> dict[str, float]:
    """Check a limb preset's ``side`` and ``lengths``; the measured lengths given."""
    if side not in ("right", "left"):
        raise ValueError(f"side: expected 'right' or 'left', found {side!r}")
    given = dict(lengths or {})
    unknown = sorted(set(given) - set(keys))
    if unknown:
        raise ValueError(f"lengths: expected the keys {keys[0]!r} and {keys[1]!r}, found {unknown}")
    return given


def _metadata(model: str, body_mass: float, height: float, sex: str, side: str) -> dict[str, str]:
    """What a preset records in ``Chain.metadata``: which preset, for whom, which side."""
    return {"model": model, "body_mass": f"{body_mass:g}", "height": f"{height:g}", "sex": sex, "side": side}


def _moment_arm_errors(table: list[tuple[str, str, float, float, float]]) -> dict[tuple[str, str], float]:
    out: dict[tuple[str, str], float] = {}
    for group, joint, _angle, model, line in table:
        out[(group, joint)] = max(out.get((group, joint), 0.0), abs(line - model))
    return out


# The largest |straight line - OpenSim| moment arm (mm) of each muscle group at each joint it
# spans, over the angles of jointload._gait10dof18musc.MOMENT_ARMS.
MOMENT_ARM_ERRORS: dict[tuple[str, str], float] = _moment_arm_errors(_gait10dof18musc.MOMENT_ARMS)


def lower_limb(
    body_mass: float,
    height: float,
    sex: str = "male",
    side: str = "right",
    *,
    lengths: dict[str, float] | None = None,
) -> jl.Chain:
    """One lower limb in the sagittal plane, for a subject of ``body_mass`` (kg) and ``height``
    (m).

    * Bodies: ``pelvis`` (the base; give ``base_acceleration=`` for gait), ``thigh``,
      ``shank``, ``foot``; joints ``hip``, ``knee``, ``ankle``. The subject faces +X; link
      frames as everywhere in jointload (x from a joint toward the next: the foot's toward the
      metatarsophalangeal joint).
    * Segment lengths: Winter (2009), after Drillis and Contini: thigh 0.245 H, shank 0.246 H;
      the foot (ankle to metatarsophalangeal joint) the model's, scaled with the shank.
      Masses, centres of mass and radii of gyration: de Leva (1996, Table 4, by ``sex``) for
      the thigh and shank; Winter (2009, Table 4.1) for the foot (de Leva's foot runs from the
      heel, not from the ankle).
    * Muscles: the nine sagittal groups of OpenSim's gait10dof18musc model (Delp et al. 1990,
      IEEE Trans. Biomed. Eng. 37:757; the model in the opensim-models repository), each one
      straight line projected onto the sagittal plane: its first to its last path point, or
      (hamstrings, biceps femoris short head, gluteus maximus, iliopsoas, tibialis anterior)
      the part of its path that crosses the joint, whichever is closer to the model's moment
      arms; via points and wrapping dropped, the points scaled with their segment's length;
      F_max the model's. ``MOMENT_ARM_ERRORS`` gives the largest difference from the model.
    * A ``ground`` contact on the foot at the ankle: give the ground reaction with
      ``contact_forces=`` and its centre of pressure with ``contact_points=``
      (``contact_point_frame="world"``), or a free moment with ``contact_moments=``.

    ``side`` is "right" or "left": the sagittal projection is the same for both (a left limb
    seen from the left faces +X too), and the chain records it (``chain.metadata``, with the
    preset's name and the subject), so that :func:`jointload.analyze` reads that side's
    coordinates (``hip_flexion_l``, …) from a motion file. ``lengths``: measured ``{"thigh": m, "shank": m}``
    (hip to knee centre, knee centre to ankle) instead of the stature fractions.

    Moment arms against the model's (OpenSim 4.6, mm, at hip flexion 0/30/60 deg, knee
    flexion 0/45/90 deg, ankle dorsiflexion -20/0/20 deg): ``MOMENT_ARM_ERRORS`` gives the
    largest difference per muscle and joint, the README the whole table. The knee is the least
    reliable: the knee flexors in deep flexion (biceps femoris short head 19 mm, hamstrings
    17 mm at 90 deg), the extensors near extension (vasti and rectus femoris 13 mm) and the
    gastrocnemius (13 mm), where the model wraps paths and moves the knee centre."""
    GEOMETRY = _gait10dof18musc.GEOMETRY
    an.rows("de_leva", sex)  # checks sex
    given = _limb_options(side, lengths, ("thigh", "shank"))
    thigh = an.segment("thigh", body_mass, length=given.get("thigh", 0.245 * height), table="de_leva", sex=sex)
    shank = an.segment("shank", body_mass, length=given.get("shank", 0.246 * height), table="de_leva", sex=sex)
    model = GEOMETRY["segments"]
    k_thigh = thigh.length / model["thigh"]["length"]
    k_shank = shank.length / model["shank"]["length"]
    foot = an.segment("foot", body_mass, length=model["foot"]["length"] * k_shank)
    links = [thigh.link("thigh", joint="hip"), shank.link("shank", joint="knee"), foot.link("foot", joint="ankle")]
    bodies = {"pelvis": ("pelvis", k_thigh), "thigh": ("thigh", k_thigh), "shank": ("shank", k_shank),
              "foot": ("foot", k_shank)}
    return jl.Chain(
        links=links,
        base=jl.Base("pelvis"),
        muscles=_scaled_muscles(GEOMETRY["muscles"], bodies),
        contacts=[jl.Contact("ground", link="foot", point=(0.0, 0.0))],
        gravity=(0.0, -9.81),
        metadata=_metadata("lower_limb", body_mass, height, sex, side),
    )


# --- upper limb -----------------------------------------------------------------------------

# The largest |straight line - OpenSim| moment arm (mm) of each arm26 muscle at each joint it
# spans, over the angles of jointload._arm26.MOMENT_ARMS.
UPPER_LIMB_MOMENT_ARM_ERRORS: dict[tuple[str, str], float] = _moment_arm_errors(_arm26.MOMENT_ARMS)


def upper_limb(
    body_mass: float,
    height: float,
    sex: str = "male",
    side: str = "right",
    *,
    lengths: dict[str, float] | None = None,
) -> jl.Chain:
    """One arm in the sagittal plane, for a subject of ``body_mass`` (kg) and ``height`` (m).

    * Bodies: ``thorax`` (the base, fixed; its origin the shoulder centre), ``upper_arm`` and
      ``forearm_hand`` (one rigid body, as in arm26, the elbow to the wrist); joints
      ``shoulder`` and ``elbow``. The subject faces +X; the arm hangs at theta = -pi/2.
    * Segment lengths: Winter (2009), after Drillis and Contini: upper arm 0.186 H, forearm
      0.146 H (or measured: ``lengths={"upper_arm": m, "forearm": m}``). Upper arm mass,
      centre of mass and radius of gyration from de Leva (1996, Table 4, by ``sex``); forearm +
      hand from Winter (2009, Table 4.1, "forearm + hand": 0.022 of body mass, centre of mass
      0.682 of the forearm length from the elbow, radius of gyration 0.468).
    * Muscles: the six of OpenSim's arm26 model (Holzbaur, Murray and Delp 2005, Ann. Biomed.
      Eng. 33:829; the opensim-models repository): ``triceps_long``, ``triceps_lateral``,
      ``triceps_medial``, ``biceps_long``, ``biceps_short``, ``brachialis``, each the part of its
      path that crosses its joints as one straight line, scaled with its segment; F_max the
      model's. At the shoulder the long triceps extends; the biceps heads flex with the arm
      hanging, and in the model the short head extends at 45 and 90 deg of flexion.
    * A ``hand`` contact at the wrist, for a load held in the hand.

    Moment arms against the model's: ``UPPER_LIMB_MOMENT_ARM_ERRORS``, and the README's table.
    The model wraps the triceps over the elbow (straight lines lose about 10-18 mm of its
    moment arm at 120 deg of flexion) and the long biceps over the humeral head (its straight
    line has the wrong sign at the shoulder with the arm hanging); the brachialis line passes
    almost through the elbow at full extension (the wrong sign there, 18 mm off). Where those
    matter, give the model's moment arms (``moment_arms=``). ``side``: as for
    :func:`lower_limb`."""
    GEOMETRY = _arm26.GEOMETRY
    given = _limb_options(side, lengths, ("upper_arm", "forearm"))
    upper = an.segment("upper arm", body_mass, length=given.get("upper_arm", 0.186 * height), table="de_leva", sex=sex)
    fore = an.segment("forearm + hand", body_mass, length=given.get("forearm", 0.146 * height))
    model = GEOMETRY["segments"]
    k_upper = upper.length / model["upper_arm"]["length"]
    k_fore = fore.length / model["forearm"]["length"]
    bodies = {"base": ("thorax", k_upper), "upper_arm": ("upper_arm", k_upper), "forearm": ("forearm_hand", k_fore)}
    return jl.Chain(
        links=[upper.link("upper_arm", joint="shoulder"), fore.link("forearm_hand", joint="elbow")],
        base=jl.Base("thorax"),
        muscles=_scaled_muscles(GEOMETRY["muscles"], bodies),
        contacts=[jl.Contact("hand", link="forearm_hand", point=(fore.length, 0.0))],
        gravity=(0.0, -9.81),
        metadata=_metadata("upper_limb", body_mass, height, sex, side),
    )


# --- lifting --------------------------------------------------------------------------------

# Winter (2009), Fig. 4.1 (after Drillis and Contini): heights above the floor, as fractions of
# stature, of the glenohumeral joint and of the greater trochanter; Table 4.1's trunk rows run
# between the two.
SHOULDER_HEIGHT = 0.818
TROCHANTER_HEIGHT = 0.530

# The low-back joint of OpenSim's gait10dof18musc ("back", pelvis to torso; its low-back joint
# after Anderson and Pandy 1999), in the pelvis frame (x forward, y up), m: the same model file
# as jointload._gait10dof18musc, 0.1476 m above its hip centre.
_BACK_IN_PELVIS = (-0.1007, 0.0815)

# The compression at L5/S1 the revised NIOSH lifting equation is built on (Waters, Putz-Anderson,
# Garg and Fine 1993, Ergonomics 36:749-776: 3.4 kN, the 1981 Work Practices Guide's action
# limit), N.
NIOSH_COMPRESSION_ACTION_LIMIT = 3400.0

# The erector spinae line's moment arm about the low back (mm) at 0, 30, 60 and 90 deg of trunk
# flexion, with the default 50 mm: the line runs from 50 mm behind the joint on the pelvis to a
# point 50 mm behind and 50 mm above it on the trunk (test_models checks these against the
# chain and against the geometry by hand).
LIFTING_ERECTOR_SPINAE_MOMENT_ARMS: dict[float, float] = {0.0: 50.0, 30.0: 45.4, 60.0: 35.4, 90.0: 22.4}


def _both_arms(segment: an.Segment, name: str, joint: str) -> jl.Link:
    """A segment of both arms as one link (a lift with both hands, symmetric about the sagittal
    plane): twice the mass and the moment of inertia, the same centre of mass."""
    one = segment.link(name, joint=joint)
    return jl.Link(name, one.length, 2.0 * one.mass, one.com, 2.0 * one.inertia, joint=joint)


def lifting(
    body_mass: float,
    height: float,
    sex: str = "male",
    *,
    erector_spinae_moment_arm: float = 0.05,
    erector_spinae_max_force: float | None = None,
) -> jl.Chain:
    """The upper body lifting a load with both hands, in the sagittal plane, for the low back's
    compression and shear; a subject of ``body_mass`` (kg) and ``height`` (m).

    * Bodies: ``pelvis`` (the base, fixed; world origin at the low back, X forward, Y up),
      ``trunk`` (head, neck, thorax and abdomen), ``upper_arm``, ``forearm`` and ``hand`` (both
      arms as one: twice one arm's mass and moment of inertia); joints ``low_back``,
      ``shoulder``, ``elbow``, ``wrist``. Upright, theta_1 = pi/2 (trunk flexion phi:
      theta_1 = pi/2 - phi); arms hanging, theta = -pi/2.
    * The low back: where OpenSim's gait10dof18musc puts its low-back joint, 0.1476 m above the
      hip centre at the model's size (scaled with the thigh, as :func:`lower_limb` scales the
      pelvis), taken as the boundary between Winter's abdomen (T12-L1 to L4-L5) and pelvis
      (L4-L5 to the greater trochanter) segments. Ergonomic limits are quoted at L5/S1, the next
      disc down: the moment there differs from this joint's by the upper body's and the load's
      weight times the horizontal offset between the two levels (about 30 mm at 60 deg of trunk
      flexion, some 10 % of the moment), and the L5/S1 disc is inclined differently, so its
      shear is not this joint's. All trunk flexion is taken at this one joint, over a pelvis
      that stays upright.
    * Trunk: Winter (2009, Table 4.1) "trunk + head + neck" (greater trochanter to glenohumeral
      joint: 0.578 of body mass, centre of mass 0.66 of the length from the trochanter, radius
      of gyration 0.503) less the "pelvis" row below the low back (0.142 of body mass, centre of
      mass 0.105 of its length from L4-L5; a point mass, the table giving it no radius): 0.436
      of body mass, the head, neck, thorax and abdomen. Its length: the shoulder
      (glenohumeral joint, 0.818 H) above the trochanter (0.530 H; Winter 2009, after Drillis
      and Contini), less the low back's height above the hip.
    * Arms: upper arm 0.186 H and forearm 0.146 H (Winter, after Drillis and Contini) with de
      Leva's (1996, by ``sex``) masses, centres of mass and radii of gyration; the hand from
      Winter (2009, Table 4.1, 0.108 H).
    * ``erector_spinae``: one equivalent back extensor, a line from ``erector_spinae_moment_arm``
      (default 50 mm, the single-equivalent-muscle moment arm of the classic static lifting
      models, e.g. Chaffin, Andersson and Martin, Occupational Biomechanics) behind the low back
      on the pelvis to a point as far behind and above it on the trunk: upright, its moment arm
      is exactly that and its pull is parallel to the trunk. Its line is anchored on the pelvis,
      so with flexion the moment arm falls (``LIFTING_ERECTOR_SPINAE_MOMENT_ARMS``: 50, 45, 35,
      22 mm at 0, 30, 60, 90 deg). Imaging finds the erector spinae's moment arm at L5/S1
      falling with flexion too (Jorgensen et al. 2002, Proc. HFES 46:1061), but by less than
      this line's: give the moment arms of your choice with
      ``static_optimization(..., moment_arms=)`` (a constant 50 mm is the classic models').
      The pull also turns less than the trunk (5, 15, 27 deg off its axis at 30, 60, 90 deg),
      so it pulls the trunk forward along its y axis and adds to the anterior shear (at 60 deg,
      about three times what the weights add). That is this geometry's doing: the lumbar
      extensors' own fibres pull the vertebrae backward in an upright posture and lose that
      with flexion (McGill, Hughson and Parks 2000, Clin. Biomech. 15:777), and the classic
      models' extensor pulls along the trunk, adding no shear. Read the shear with that in
      mind. No trunk flexors: a flexion moment at the low
      back needs a reserve. ``erector_spinae_max_force``: F_max (N), none by default, as the
      published estimates of the back extensors' strength differ several-fold with the muscle
      stress assumed; give ``max_forces=`` to :meth:`jointload.Chain.static_optimization`
      otherwise. With one extensor its force is the low-back moment over the moment arm, as
      long as F_max is at least that (a smaller F_max makes the sample infeasible).
    * A ``load`` contact in the hands, at the hand's centre of mass: give the load's weight (and
      inertia) with ``contact_forces=``.

    Compression and shear at the low back: ``res.joint_force_in_link_frame()[..., 0, :]``, the
    pelvis's force on the trunk in the trunk's frame: compression along the trunk toward its
    body, shear along the trunk's y axis (posterior): positive shear holds the trunk back
    against sliding forward (the ergonomic "anterior shear"). Compare the compression with
    ``NIOSH_COMPRESSION_ACTION_LIMIT`` (3400 N). :func:`anatomical_moments` names the low back,
    shoulder and elbow; the wrist's torque has no anatomical name there (read it as
    counter-clockwise positive)."""
    an.rows("de_leva", sex)  # checks sex
    if not (isinstance(erector_spinae_moment_arm, (int, float)) and 0.0 < erector_spinae_moment_arm < 0.5):
        raise ValueError(
            f"erector_spinae_moment_arm: expected a distance in (0, 0.5) m, found {erector_spinae_moment_arm!r}"
        )
    hand = an.segment("hand", body_mass, height)  # checks body_mass and height
    upper = an.segment("upper arm", body_mass, length=0.186 * height, table="de_leva", sex=sex)
    fore = an.segment("forearm", body_mass, length=0.146 * height, table="de_leva", sex=sex)

    winter = an.rows("winter")
    above, pelvis = winter["trunk + head + neck"], winter["pelvis"]
    assert above.gyration is not None
    trochanter_to_shoulder = (SHOULDER_HEIGHT - TROCHANTER_HEIGHT) * height
    k = 0.245 * height / _gait10dof18musc.GEOMETRY["segments"]["thigh"]["length"]
    low_back = (_BACK_IN_PELVIS[1] - _gait10dof18musc.GEOMETRY["hip_in_pelvis"][1]) * k
    # Distances along the trunk from the trochanter; the upper body is the whole less the
    # pelvis, its centre of mass and moment of inertia by the parallel-axis theorem.
    m_all, c_all = above.mass * body_mass, above.com * trochanter_to_shoulder
    i_all = m_all * (above.gyration * trochanter_to_shoulder) ** 2
    m_pelvis, c_pelvis = pelvis.mass * body_mass, (1.0 - pelvis.com) * low_back
    m_trunk = m_all - m_pelvis
    c_trunk = (m_all * c_all - m_pelvis * c_pelvis) / m_trunk
    i_trunk = i_all - m_trunk * (c_trunk - c_all) ** 2 - m_pelvis * (c_pelvis - c_all) ** 2
    trunk = jl.Link("trunk", trochanter_to_shoulder - low_back, m_trunk, (c_trunk - low_back, 0.0), i_trunk,
                    joint="low_back")

    d = float(erector_spinae_moment_arm)
    return jl.Chain(
        links=[trunk, _both_arms(upper, "upper_arm", "shoulder"), _both_arms(fore, "forearm", "elbow"),
               _both_arms(hand, "hand", "wrist")],
        base=jl.Base("pelvis"),
        muscles=[jl.Muscle("erector_spinae", origin=("pelvis", (-d, 0.0)), insertion=("trunk", (d, d)),
                           max_force=erector_spinae_max_force)],
        contacts=[jl.Contact("load", link="hand", point=(hand.com_from_joint, 0.0))],
        gravity=(0.0, -9.81),
        metadata=_metadata("lifting", body_mass, height, sex, "both"),
    )


def anatomical_moments(chain: jl.Chain, joint_torque: ArrayLike) -> dict[str, NDArray[np.float64]]:
    """The joint torques (..., n) of a sagittal preset under their anatomical names, positive
    as :data:`ANATOMICAL` says ("knee extension": the knee torque, positive when extending).
    Joints without an anatomical name are left out."""
    tau = np.asarray(joint_torque, dtype=np.float64)
    if tau.shape[-1:] != (chain.n_links,):
        raise ValueError(f"joint_torque: expected (..., {chain.n_links}) values, found shape {tau.shape}")
    return {ANATOMICAL[j]: tau[..., k] for k, j in enumerate(chain.joint_names) if j in ANATOMICAL}
