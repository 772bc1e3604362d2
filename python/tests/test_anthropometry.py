"""jl.anthropometry against the published tables: a few rows digit for digit, the whole-body
mass fractions summing as the sources say, the parallel-axis identity of Winter's radii, and
the Links in jointload's frame."""

from __future__ import annotations

import math

import pytest

import jointload as jl
from jointload import anthropometry as an


def test_published_values_digit_for_digit() -> None:
    # Winter (2009), Table 4.1.
    w = an.rows("winter")
    assert (w["thigh"].mass, w["thigh"].com, w["thigh"].gyration) == (0.100, 0.433, 0.323)
    assert (w["foot + leg"].mass, w["foot + leg"].com, w["foot + leg"].gyration) == (0.061, 0.606, 0.416)
    assert (w["forearm"].mass, w["forearm"].com, w["forearm"].gyration) == (0.016, 0.430, 0.303)
    assert w["leg"].length_per_height == 0.246 and w["upper arm"].length_per_height == 0.186
    # de Leva (1996), Table 4, printed in % (stored as fractions: compared to 1e-12 %).
    m, f = an.rows("de_leva", "male"), an.rows("de_leva", "female")

    def percent(r: an.Row) -> tuple[float, float, float]:
        assert r.gyration is not None
        return (r.mass * 100, r.com * 100, r.gyration * 100)

    for row, printed in ((m["thigh"], (14.16, 40.95, 32.9)), (f["thigh"], (14.78, 36.12, 36.4)),
                         (m["shank"], (4.33, 44.59, 24.9)), (f["hand"], (0.56, 74.74, 45.4))):
        assert percent(row) == pytest.approx(printed, abs=1e-12)
    assert m["thigh"].length_per_height == 0.2425 and m["trunk"].length_per_height == 0.3055


def test_whole_body_mass_fractions_sum_as_the_sources_say() -> None:
    w = an.rows("winter")
    limbs = ["hand", "forearm", "upper arm", "foot", "leg", "thigh"]
    total = 2 * sum(w[s].mass for s in limbs) + w["head + neck"].mass + sum(w[s].mass for s in ("thorax", "abdomen", "pelvis"))
    assert total == pytest.approx(1.0, abs=1e-12)
    # Combined rows are their parts: trunk + head + neck = thorax + abdomen + pelvis + head + neck.
    assert w["trunk + head + neck"].mass == pytest.approx(sum(w[s].mass for s in ("thorax", "abdomen", "pelvis", "head + neck")))
    assert w["total leg"].mass == pytest.approx(w["thigh"].mass + w["leg"].mass + w["foot"].mass, abs=1e-12)
    for sex, expected in (("male", 1.0), ("female", 0.9999)):
        d = an.rows("de_leva", sex)
        limbs = ["upper arm", "forearm", "hand", "thigh", "shank", "foot"]
        total = d["head"].mass + d["trunk"].mass + 2 * sum(d[s].mass for s in limbs)
        assert total == pytest.approx(expected, abs=1e-9), sex
        # The trunk is its three parts.
        parts = sum(d[s].mass for s in ("upper trunk", "middle trunk", "lower trunk"))
        assert parts == pytest.approx(d["trunk"].mass, abs=1e-12)


# Winter's radii about the proximal end, as the table prints them (Rg prox).
WINTER_RG_PROXIMAL = {
    "hand": 0.587, "forearm": 0.526, "upper arm": 0.542, "forearm + hand": 0.827, "foot": 0.690,
    "leg": 0.528, "thigh": 0.540, "foot + leg": 0.735, "total leg": 0.560, "head + neck": 1.116,
    "HAT": 0.798, "trunk + head + neck": 0.830,
}


@pytest.mark.parametrize("name", sorted(WINTER_RG_PROXIMAL))
def test_winter_radii_satisfy_the_parallel_axis_identity(name: str) -> None:
    row = an.rows("winter")[name]
    assert row.gyration is not None
    tolerance = 0.008 if name == "total leg" else 0.004  # the total-leg row is itself off by ~0.007
    assert math.hypot(row.gyration, row.com) == pytest.approx(WINTER_RG_PROXIMAL[name], abs=tolerance)


def test_segments_and_links_in_jointloads_frame() -> None:
    s = an.segment("leg", 75.0, 1.75)
    assert s.length == pytest.approx(0.246 * 1.75) and s.mass == pytest.approx(0.0465 * 75.0)
    link = s.link("shank", joint="knee")
    assert link.com == pytest.approx((0.433 * s.length, 0.0))
    assert link.inertia == pytest.approx(s.mass * (0.302 * s.length) ** 2)
    assert link.joint == "knee" and link.length == s.length
    # de Leva's trunk turns about the hips (its last landmark): COM (1 - 0.4486) L from them.
    trunk = an.segment("trunk", 80.0, 1.80, table="de_leva", sex="male")
    assert trunk.link().com[0] == pytest.approx((1 - 0.4486) * 0.3055 * 1.80)
    # A measured length overrides the stature fraction.
    assert an.segment("thigh", 60.0, length=0.37, table="de_leva", sex="female").length == 0.37
    # A chain built of them is valid.
    jl.Chain(links=[an.segment("thigh", 75.0, 1.75).link(joint="hip"), link])


def test_bad_requests_say_what_was_expected() -> None:
    with pytest.raises(ValueError, match="expected a segment of 'winter'"):
        an.segment("tail", 75.0, 1.75)
    with pytest.raises(ValueError, match="expected length="):
        an.segment("foot", 75.0, 1.75)  # Winter's foot row has no stature fraction
    with pytest.raises(ValueError, match="expected length="):
        an.segment("thigh", 60.0, 1.65, table="de_leva", sex="female")
    with pytest.raises(ValueError, match="body_mass: expected a mass > 0"):
        an.segment("thigh", -1.0, 1.75)
    with pytest.raises(ValueError, match="neither end of the segment is a joint centre"):
        an.segment("foot", 75.0, 1.75, table="de_leva").link()
    with pytest.raises(ValueError, match="no radius of gyration"):
        an.segment("thorax", 75.0, length=0.3).link()
    with pytest.raises(ValueError, match="expected table 'winter' or 'de_leva'"):
        an.rows("dempster")
