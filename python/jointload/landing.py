"""Single-leg landing: what each muscle does to the knee, spanning it or not.

A thigh-shank-foot leg on a fixed hip (the pelvis is the base), the forefoot held on the
ground, four muscle groups: soleus (shank to calcaneus, spans the ankle only), gastrocnemius
(femoral condyles to calcaneus: knee and ankle), vasti (through the patellar tendon: knee) and
hamstrings (ischial tuberosity to the proximal tibia: hip and knee). The posture is the
lowest point of a landing: hip flexed 35 deg, knee flexed 55 deg, heel raised, every angular
velocity 0.

The induced analysis (``Chain.induced`` with the ground contact constrained) gives each
muscle's share of the tibiofemoral load: its own pull where it spans the knee, plus the
inertial forces of the accelerations it produces and its share of the ground reaction it
induces. The inverse-dynamics contributions of the same motion (the accelerations and the
ground reaction the analysis found, given as data) give each muscle its own pull only, and an
exact 0 to the soleus at the knee. ``python -m jointload landing`` prints both side by side.

Model data (published magnitudes, with their sources):

* Segments: Winter, D. A. (2009), *Biomechanics and Motor Control of Human Movement*, 4th ed.,
  Table 4.1 (Dempster's data): thigh mass 0.100 of body mass, centre of mass 0.433 of its
  length from the hip, radius of gyration 0.323 of its length about the centre of mass; leg
  (shank) 0.0465, 0.433, 0.302; foot (lateral malleolus to the head of metatarsal II) 0.0145,
  0.50, 0.475. Thigh and shank lengths 0.245 and 0.246 of stature (Winter, after Drillis and
  Contini). The foot segment's length is not in that table; it is taken here as 0.6 of the
  foot length (0.152 of stature), a demonstration value.
* Muscle paths: straight lines between demonstration attachment points (the patellar tendon
  from a point fixed on the thigh at the inferior pole of the patella, as in the leg-extension
  demo). Tensions are demonstration values of landing magnitude, not measurements; the
  vasti's is chosen so that the accelerations are small (the knee, at rest at the lowest
  point, just begins to extend).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

import jointload as jl

# Winter (2009), Table 4.1: mass fraction, centre of mass from the proximal end and radius of
# gyration about it, fractions of the segment length; segment lengths per stature.
THIGH = (0.100, 0.433, 0.323)
SHANK = (0.0465, 0.433, 0.302)
FOOT = (0.0145, 0.50, 0.475)
THIGH_PER_STATURE = 0.245
SHANK_PER_STATURE = 0.246
FOOT_LENGTH_PER_STATURE = 0.152
#: Demonstration value: the malleolus-to-metatarsal-head segment as a fraction of foot length.
FOOT_SEGMENT_PER_FOOT_LENGTH = 0.6

#: Demonstration tensions at the lowest point of the landing, N: the vasti's is set so that the
#: knee, at rest there, has just begun to extend (small accelerations).
TENSIONS = {"soleus": 2500.0, "gastrocnemius": 1200.0, "vasti": 6300.0, "hamstrings": 500.0}

#: The posture: absolute link angles from the world X axis (forward), rad. Hip flexion 35 deg
#: (thigh 55 deg below the horizontal), knee flexion 55 deg, foot 25 deg below the horizontal.
THETA = (math.radians(-55.0), math.radians(-110.0), math.radians(-25.0))


def landing_chain(body_mass: float = 75.0, stature: float = 1.75) -> jl.Chain:
    """The leg: hip at the origin (X forward, Y up), pelvis as the fixed base."""

    def link(name: str, data: tuple[float, float, float], length: float) -> jl.Link:
        mass, com, gyration = data
        m = mass * body_mass
        return jl.Link(name, length=length, mass=m, com=(com * length, 0.0), inertia=m * (gyration * length) ** 2)

    thigh = THIGH_PER_STATURE * stature
    shank = SHANK_PER_STATURE * stature
    foot = FOOT_SEGMENT_PER_FOOT_LENGTH * FOOT_LENGTH_PER_STATURE * stature
    # Points in link frames: x along the link from its proximal joint, y = k x x (anterior on
    # thigh and shank, dorsal on the foot); pelvis points in the world frame.
    calcaneus = (-0.05, -0.03)
    return jl.Chain(
        links=[link("thigh", THIGH, thigh), link("shank", SHANK, shank), link("foot", FOOT, foot)],
        base=jl.Base("pelvis"),
        muscles=[
            jl.Muscle("soleus", origin=("shank", (0.12, -0.02)), insertion=("foot", calcaneus)),
            jl.Muscle("gastrocnemius", origin=("thigh", (thigh - 0.02, -0.025)), insertion=("foot", calcaneus)),
            jl.Muscle("vasti", origin=("thigh", (thigh + 0.02, 0.05)), insertion=("shank", (0.06, 0.035))),
            jl.Muscle("hamstrings", origin=("pelvis", (-0.07, -0.05)), insertion=("shank", (0.025, -0.03))),
        ],
        contacts=[jl.Contact("ground", link="foot", point=(foot, -0.02))],
    )


@dataclass(frozen=True)
class Landing:
    """The two decompositions of the knee load (N, on the tibia in the shank frame)."""

    chain: jl.Chain
    induced: jl.Induced
    inverse: jl.InverseDynamics
    #: Per muscle: induced (compression, shear) and inverse-dynamics (compression, shear).
    muscles: dict[str, tuple[float, float, float, float]]
    #: The knee's total (compression, shear): the same from both decompositions.
    total: tuple[float, float]
    #: The accelerations the loads produce (rad/s^2) and the ground reaction (N, world frame).
    theta_ddot: NDArray[np.float64]
    ground_reaction: NDArray[np.float64]


def analyse(body_mass: float = 75.0, stature: float = 1.75) -> Landing:
    """Both decompositions of the tibiofemoral load at the lowest point of the landing."""
    chain = landing_chain(body_mass, stature)
    theta = np.array([THETA])
    theta_dot = np.zeros_like(theta)
    tensions = np.array([[TENSIONS[m] for m in chain.muscle_names]])
    induced = chain.induced(theta, theta_dot, muscle_forces=tensions, constraints=["ground"], joints=["shank"])
    # The same motion as data: the accelerations found and the ground reaction as a contact force.
    inverse = chain.inverse_dynamics(
        theta,
        theta_dot,
        induced.theta_ddot,
        muscle_forces=tensions,
        contact_forces=induced.constraint_force,
        contributions=True,
        joints=["shank"],
    )
    parts_induced = induced.joint_force_contributions_in_link_frame(on="distal")[0, 0]
    parts_inverse = inverse.joint_force_contributions_in_link_frame(on="distal")[0, 0]
    muscles = {}
    assert inverse.sources is not None  # computed with contributions=True
    for m in chain.muscle_names:
        i = induced.sources.index(f"muscle:{m}")
        j = inverse.sources.index(f"muscle:{m}")
        muscles[m] = (
            float(parts_induced[i, 0]),
            float(parts_induced[i, 1]),
            float(parts_inverse[j, 0]),
            float(parts_inverse[j, 1]),
        )
    total = induced.joint_force_in_link_frame(on="distal")[0, 0]
    return Landing(
        chain=chain,
        induced=induced,
        inverse=inverse,
        muscles=muscles,
        total=(float(total[0]), float(total[1])),
        theta_ddot=induced.theta_ddot[0],
        ground_reaction=induced.constraint_force[0, 0],
    )


def report(body_mass: float = 75.0, stature: float = 1.75) -> str:
    """The table of each muscle's share of the tibiofemoral compression and shear."""
    r = analyse(body_mass, stature)
    spans = {m: 2 in r.chain.spanned_joints(m) for m in r.chain.muscle_names}
    lines = [
        f"Single-leg landing, lowest point ({body_mass:g} kg, {stature:g} m): hip flexion 35 deg, "
        "knee flexion 55 deg, forefoot held on the ground.",
        f"Accelerations produced: {', '.join(f'{a:+.1f}' for a in r.theta_ddot)} rad/s^2 (thigh, shank, foot); "
        f"ground reaction ({r.ground_reaction[0]:+.0f}, {r.ground_reaction[1]:+.0f}) N.",
        "",
        "Tibiofemoral load on the tibia (shank frame): compression > 0 pushes the tibia onto the femur,",
        "shear > 0 is anterior (the femur pushing the tibia forward).",
        "",
        f"{'muscle':<15}{'tension':>9}{'spans knee':>12}   {'induced (N)':^23}   {'inverse dynamics (N)':^23}",
        f"{'':<15}{'(N)':>9}{'':>12}   {'compression':>11} {'shear':>11}   {'compression':>11} {'shear':>11}",
    ]
    for m, (ic, ish, dc, dsh) in r.muscles.items():
        lines.append(
            f"{m:<15}{TENSIONS[m]:>9.0f}{'yes' if spans[m] else 'no':>12}   "
            f"{ic:>11.1f} {ish:>11.1f}   {dc:>11.1f} {dsh:>11.1f}"
        )
    rest_i = (r.total[0] - sum(v[0] for v in r.muscles.values()), r.total[1] - sum(v[1] for v in r.muscles.values()))
    rest_d = (r.total[0] - sum(v[2] for v in r.muscles.values()), r.total[1] - sum(v[3] for v in r.muscles.values()))
    lines += [
        f"{'everything else':<15}{'':>9}{'':>12}   {rest_i[0]:>11.1f} {rest_i[1]:>11.1f}   {rest_d[0]:>11.1f} {rest_d[1]:>11.1f}",
        f"{'total':<15}{'':>9}{'':>12}   {r.total[0]:>11.1f} {r.total[1]:>11.1f}   {r.total[0]:>11.1f} {r.total[1]:>11.1f}",
        "",
        "Induced: each muscle's pull where it spans the knee, plus the inertial forces of the accelerations",
        "it produces and its share of the ground reaction. Inverse dynamics: its pull only; the weights, the",
        "ground reaction and the accelerations are sources of their own ('everything else').",
    ]
    return "\n".join(lines)
