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
