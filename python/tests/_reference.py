"""An independent Newton-Euler solver for planar chains, from first principles.

Not the paper's closed forms and not jointload's algorithm: rigid-body kinematics link by link
in an inertial frame (the base translating with a given acceleration), then Newton's and
Euler's laws for each body with every force where it acts:

* gravity m g at each centre of mass (the base's too);
* each contact force at its point, each free moment as a couple;
* each muscle as a pair of equal and opposite forces of magnitude T along the line between its
  attachments, each pulling its body toward the other attachment;
* at joint k, the force G_k that body k-1 exerts on link k at J_k (bone on bone: no moment
  about J_k), and the torque actuator tau_k (on link k, and -tau_k on body k-1).

Backward recursion over links n..1 (Euler about each centre of mass):
    m_k a_Ck = F_k + G_k - G_(k+1)
    I_k thdd_k = sum (P - C_k) x F + couples + (J_k - C_k) x G_k - (J_(k+1) - C_k) x G_(k+1) + tau_k - tau_(k+1)
The force on body k-1 by link k is then -G_k. With the muscles among the forces, tau is what
actuators must add to the muscles (residual torque) and -G_k the joint (bone-on-bone) force;
without them, tau is the total required joint torque and -G_k the intersegmental force.

The proximal data set: Newton on bodies 0..k-1 (the base with its mass, weight and contact
forces, accelerating with the base),
    sum_(b<k) m_b a_b = sum_(b<k) F_b + Phi_(k-1,k)
gives the joint force from the base side; with those joint forces, Euler's law for each link
about its joint J_k, k = n..1,
    tau_k = tau_(k+1) + I_k thdd_k + (C_k - J_k) x m_k a_Ck - sum (P - J_k) x F - couples
            - (J_(k+1) - J_k) x Phi_(k,k+1)
gives the proximal joint torques.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from _chains import Spec


def cross(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def perp(a: np.ndarray) -> np.ndarray:
    """k x a."""
    return np.array([-a[1], a[0]])


@dataclass
class Loads:
    """Per-sample oracle outputs, with the same meaning and layout as jointload's."""

    joint_torque: np.ndarray  # (n,)
    joint_force: np.ndarray  # (n, 2) force on body k-1 by link k
    spanning_muscle_force: np.ndarray  # (n, 2)
    intersegmental_force: np.ndarray  # (n, 2)
    muscle_torque: np.ndarray  # (n,)
    residual_torque: np.ndarray  # (n,)
    force_residual: np.ndarray  # (2,)
    com_acceleration: np.ndarray  # (n, 2), relative to the base


class Sample:
    """One sample's kinematics and applied forces."""

    def __init__(
        self,
        spec: Spec,
        theta: np.ndarray,
        theta_dot: np.ndarray,
        theta_ddot: np.ndarray,
        tensions: np.ndarray,
        contact_forces: np.ndarray,
        contact_points: np.ndarray | None,
        point_frame: str,
        contact_moments: np.ndarray,
        base_acceleration: np.ndarray,
    ) -> None:
        n = spec.n
        self.spec = spec
        self.theta = theta
        self.theta_ddot = theta_ddot
        # Kinematics in the inertial frame. Body b = 1..n; index 0 unused for links.
        self.u = [np.array([1.0, 0.0])] + [np.array([np.cos(t), np.sin(t)]) for t in theta]
        self.w = [perp(u) for u in self.u]
        self.joint = [np.zeros(2)] * (n + 2)  # J_k at index k; J_1 = 0
        a_joint = [np.zeros(2)] * (n + 2)
        self.a_com = [np.asarray(base_acceleration, float)]  # the base translates: a_C0 = a_base
        a_joint[1] = np.asarray(base_acceleration, float)
        for k in range(1, n + 1):
            self.joint[k + 1] = self.joint[k] + spec.lengths[k - 1] * self.u[k]
        for k in range(1, n + 1):
            # Acceleration of a point P of rigid link k: a_Jk + thdd k x r - thd^2 r, r = P - J_k.
            def acc(r: np.ndarray, k: int = k) -> np.ndarray:
                return a_joint[k] + theta_ddot[k - 1] * perp(r) - theta_dot[k - 1] ** 2 * r

            r_c = self.world(k, spec.coms[k - 1]) - self.joint[k]
            self.a_com.append(acc(r_c))
            a_joint[k + 1] = acc(self.joint[k + 1] - self.joint[k])
        self.base_acceleration = np.asarray(base_acceleration, float)

        # Applied forces per body (force, world point) and couples per body.
        g = np.asarray(spec.gravity, float)
        masses = [spec.base_mass] + list(spec.masses)
        com0 = np.asarray(spec.base_com, float)
        self.weights = [(masses[0] * g, com0)] + [
            (masses[k] * g, self.world(k, spec.coms[k - 1])) for k in range(1, n + 1)
        ]
        self.masses = masses
        self.contacts: list[list[tuple[np.ndarray, np.ndarray]]] = [[] for _ in range(n + 1)]
        self.couples = [0.0] * (n + 1)
        for c, (body, default) in enumerate(spec.contacts):
            if contact_points is None:
                p = self.world(body, default)
            elif point_frame == "link":
                p = self.world(body, contact_points[c])
            else:
                p = np.asarray(contact_points[c], float)
            self.contacts[body].append((np.asarray(contact_forces[c], float), p))
            self.couples[body] += float(contact_moments[c])
        self.muscle_ends: list[list[tuple[np.ndarray, np.ndarray]]] = [[] for _ in range(n + 1)]
        for j, (a, pa, b, pb) in enumerate(spec.muscles):
            tension = float(tensions[j])
            if tension == 0.0:
                continue
            xa, xb = self.world(a, pa), self.world(b, pb)
            d = (xb - xa) / np.linalg.norm(xb - xa)
            self.muscle_ends[a].append((tension * d, xa))  # on a, toward b
            self.muscle_ends[b].append((-tension * d, xb))  # on b, toward a

    def world(self, body: int, p) -> np.ndarray:
        p = np.asarray(p, float)
        if body == 0:
            return p
        return self.joint[body] + p[0] * self.u[body] + p[1] * self.w[body]

    def forces(self, body: int, muscles: bool) -> list[tuple[np.ndarray, np.ndarray]]:
        f = [self.weights[body]] + self.contacts[body]
        return f + self.muscle_ends[body] if muscles else f

    def distal(self, muscles: bool) -> tuple[np.ndarray, np.ndarray]:
        """(tau (n,), G (n, 2)) from the backward recursion about each centre of mass."""
        n = self.spec.n
        big_g = [np.zeros(2) for _ in range(n + 2)]
        tau = [0.0] * (n + 2)
        for k in range(n, 0, -1):
            m = self.masses[k]
            c = self.weights[k][1]
            fs = self.forces(k, muscles)
            big_g[k] = m * self.a_com[k] - sum(f for f, _ in fs) + big_g[k + 1]
            moment = sum(cross(p - c, f) for f, p in fs) + self.couples[k]
            moment += cross(self.joint[k] - c, big_g[k]) - cross(self.joint[k + 1] - c, big_g[k + 1])
            tau[k] = self.spec.inertias[k - 1] * self.theta_ddot[k - 1] - moment + tau[k + 1]
        return np.array(tau[1 : n + 1]), np.array(big_g[1 : n + 1])

    def proximal(self, muscles: bool) -> tuple[np.ndarray, np.ndarray]:
        """(tau (n,), Phi (n, 2)) from Newton on bodies 0..k-1, then Euler about each joint."""
        n = self.spec.n
        phi = [np.zeros(2) for _ in range(n + 2)]  # phi[k] = Phi_(k-1,k); phi[n+1] = 0
        for k in range(1, n + 1):
            phi[k] = sum(
                (self.masses[b] * self.a_com[b] - sum(f for f, _ in self.forces(b, muscles)) for b in range(k)),
                np.zeros(2),
            )
        tau = [0.0] * (n + 2)
        for k in range(n, 0, -1):
            jk = self.joint[k]
            c = self.weights[k][1]
            own = self.spec.inertias[k - 1] * self.theta_ddot[k - 1] + cross(c - jk, self.masses[k] * self.a_com[k])
            own -= sum(cross(p - jk, f) for f, p in self.forces(k, muscles)) + self.couples[k]
            tau[k] = tau[k + 1] + own - cross(self.joint[k + 1] - jk, phi[k + 1])
        return np.array(tau[1 : n + 1]), np.array(phi[1 : n + 1])

    def muscle_terms(self) -> tuple[np.ndarray, np.ndarray]:
        """(moment about J_k, resultant) of the muscle forces acting on links k..n."""
        n = self.spec.n
        torque = np.zeros(n)
        force = np.zeros((n, 2))
        for k in range(1, n + 1):
            for b in range(k, n + 1):
                for f, p in self.muscle_ends[b]:
                    torque[k - 1] += cross(p - self.joint[k], f)
                    force[k - 1] += f
        return torque, force

    def force_residual(self) -> np.ndarray:
        """E = sum of external forces minus sum of m a over every body (muscles cancel)."""
        n = self.spec.n
        e = np.zeros(2)
        for b in range(n + 1):
            e += sum(f for f, _ in self.forces(b, False)) - self.masses[b] * self.a_com[b]
        return e

    def loads(self, formulation: str) -> Loads:
        muscle_torque, spanning = self.muscle_terms()
        if formulation == "distal":
            tau_req, g_no_muscles = self.distal(False)
            tau_res, g_muscles = self.distal(True)
            joint_force, intersegmental = -g_muscles, -g_no_muscles
        else:
            tau_req, intersegmental = self.proximal(False)
            tau_res, joint_force = self.proximal(True)
        return Loads(
            joint_torque=tau_req,
            joint_force=joint_force,
            spanning_muscle_force=spanning,
            intersegmental_force=intersegmental,
            muscle_torque=muscle_torque,
            residual_torque=tau_res,
            force_residual=self.force_residual(),
            com_acceleration=np.array(self.a_com[1:]) - self.base_acceleration,
        )


def batch_loads(
    spec: Spec,
    theta,
    theta_dot,
    theta_ddot,
    muscle_forces,
    contact_forces,
    contact_moments,
    base_acceleration,
    contact_points=None,
    point_frame: str = "link",
    formulation: str = "distal",
) -> dict[str, np.ndarray]:
    """The oracle over a flat batch: {output name: (N, ...) array}."""
    out: dict[str, list] = {}
    for s in range(len(theta)):
        sample = Sample(
            spec,
            theta[s],
            theta_dot[s],
            theta_ddot[s],
            muscle_forces[s],
            contact_forces[s],
            None if contact_points is None else contact_points[s],
            point_frame,
            contact_moments[s],
            base_acceleration[s],
        )
        for name, value in vars(sample.loads(formulation)).items():
            out.setdefault(name, []).append(value)
    return {k: np.array(v) for k, v in out.items()}
