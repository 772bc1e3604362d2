"""Named joints: `Link(..., joint=...)` names a link's proximal joint; every `joints=` argument
accepts it beside the joint number and the link name, results and plots show it, and it
survives pickle and JSON. Oracles: the same call with the joint number; the chain's JSON."""

from __future__ import annotations

import json
import pickle

import numpy as np
import pytest

import jointload as jl


def leg(named: bool = True) -> jl.Chain:
    j = (lambda name: {"joint": name}) if named else (lambda name: {})
    return jl.Chain(
        links=[
            jl.Link("thigh", 0.45, 7.0, (0.2, 0.0), 0.1, **j("hip")),
            jl.Link("shank", 0.42, 3.2, (0.18, 0.0), 0.04, **j("knee")),
            jl.Link("foot", 0.2, 1.0, (0.08, 0.0), 0.004, **j("ankle")),
        ],
        base=jl.Base("pelvis", 10.0),
        muscles=[
            jl.Muscle("vasti", ("thigh", (0.25, 0.04)), ("shank", (0.06, 0.035)), max_force=6000.0),
            jl.Muscle("hamstrings", ("pelvis", (-0.05, -0.06)), ("shank", (0.03, -0.03)), max_force=3000.0),
            jl.Muscle("soleus", ("shank", (0.1, -0.03)), ("foot", (-0.05, 0.0)), max_force=3500.0),
            jl.Muscle("tibialis", ("shank", (0.1, 0.03)), ("foot", (0.1, 0.02)), max_force=1500.0),
        ],
        gravity=(0.0, -9.81),
    )


def motion(n: int = 7):
    rng = np.random.default_rng(5)
    theta = np.array([-1.4, -1.9, -0.2]) + 0.2 * rng.standard_normal((n, 3))
    return theta, rng.standard_normal((n, 3)), rng.standard_normal((n, 3))


def test_joint_names_mean_the_joint_everywhere() -> None:
    chain = leg()
    assert chain.joint_names == ("hip", "knee", "ankle")
    assert leg(named=False).joint_names == ("thigh", "shank", "foot")
    th, thd, thdd = motion()
    by_name = chain.inverse_dynamics(th, thd, thdd, contributions=True, joints=["knee", "ankle"])
    by_number = chain.inverse_dynamics(th, thd, thdd, contributions=True, joints=[2, 3])
    by_link = chain.inverse_dynamics(th, thd, thdd, contributions=True, joints=["shank", "foot"])
    assert by_name.joints == by_number.joints == by_link.joints == (2, 3)
    np.testing.assert_array_equal(by_name.joint_force_contributions, by_number.joint_force_contributions)
    np.testing.assert_array_equal(
        by_name.contributions_table("knee", "shear").to_numpy(), by_number.contributions_table(2, "shear").to_numpy()
    )
    assert by_name.joint_names == chain.joint_names
    so = chain.static_optimization(th, 0 * thd, 0 * thdd, reserves=50.0, joints="knee")
    so2 = chain.static_optimization(th, 0 * thd, 0 * thdd, reserves=50.0, joints=2)
    np.testing.assert_array_equal(so.muscle_forces, so2.muscle_forces)


def test_unknown_joint_names_list_the_names() -> None:
    chain = leg()
    th, thd, thdd = motion()
    with pytest.raises(jl.InputError, match=r'a joint name in \["hip", "knee", "ankle"\].*found "elbow"'):
        chain.inverse_dynamics(th, thd, thdd, contributions=True, joints="elbow")


def test_clashing_joint_names_are_model_errors() -> None:
    links = [jl.Link("thigh", 0.45, 7.0, (0.2, 0.0), 0.1, joint="knee"), jl.Link("shank", 0.4, 3.0, (0.2, 0.0), 0.04, joint="knee")]
    with pytest.raises(jl.ModelError, match='joints: expected unique names, found "knee"'):
        jl.Chain(links=links)


def test_joint_names_round_trip() -> None:
    chain = leg()
    for copy in (pickle.loads(pickle.dumps(chain)), jl.Chain.from_json(chain.to_json())):
        assert copy == chain and copy.joint_names == chain.joint_names
    link = chain.links[1]
    assert pickle.loads(pickle.dumps(link)) == link and link.joint == "knee"
    assert eval(repr(link), {"Link": jl.Link}) == link  # noqa: S307
    assert [lk.get("joint") for lk in json.loads(chain.to_json())["links"]] == ["hip", "knee", "ankle"]
    assert all("joint" not in lk for lk in json.loads(leg(named=False).to_json())["links"])


def test_plot_titles_name_the_joint(tmp_path) -> None:
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    from jointload.plot import plot_contributions

    th, thd, thdd = motion()
    res = leg().inverse_dynamics(th, thd, thdd, contributions=True)
    ax = plot_contributions(res, "knee", "shear")
    assert "the knee (joint 2" in ax.get_title()
    ax = plot_contributions(leg(named=False).inverse_dynamics(th, thd, thdd, contributions=True), "shank", "shear")
    assert "at joint 2" in ax.get_title()


def test_plot_x_axis_says_what_the_caller_says(tmp_path) -> None:
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    from jointload.plot import plot_contributions

    th, thd, thdd = motion()
    res = leg().inverse_dynamics(th, thd, thdd, contributions=True)
    cycle = np.linspace(0.0, 100.0, len(th))
    assert plot_contributions(res, "knee", "shear", time=cycle, xlabel="% of the cycle").get_xlabel() == "% of the cycle"
    assert plot_contributions(res, "knee", "shear", time=cycle).get_xlabel() == "time (s)"
    assert plot_contributions(res, "knee", "shear").get_xlabel() == "sample"
