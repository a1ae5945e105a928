"""Sweep specifications (compare/run/sweep_spec.py): axes by dotted scenario field, the
members they make, and field-named errors for bad specs."""

from __future__ import annotations

import numpy as np
import pytest

from analytic.errors import ParameterError
from compare.run import sweep_spec


def _spec(**kw):
    return sweep_spec.from_data({"base": "paper-disk", **kw}, "<test>")


def test_grid_and_list_axes_cross_and_set_their_fields():
    spec = _spec(
        modes=["kinematic", "replay"],
        axes={"physics.mu": {"grid": [0.1, 0.5, 5]}, "task.kp": {"list": [16.0, 36.0]}},
    )
    members = spec.members()
    assert len(members) == 2 * 5 * 2
    assert [m.index for m in members] == list(range(20))
    assert {m.mode for m in members[:10]} == {"kinematic"}
    np.testing.assert_allclose(
        sorted({m.values["physics.mu"] for m in members}), [0.1, 0.2, 0.3, 0.4, 0.5]
    )
    scn = spec.scenario(members[3])  # mu = 0.2, kp = 36
    assert scn.system.mu == members[3].values["physics.mu"] == pytest.approx(0.2)
    assert scn.task.kp == members[3].values["task.kp"] == 36.0
    assert len({m.id for m in members}) == len(members)


def test_a_log_grid_is_geometric():
    (axis,) = _spec(axes={"task.kp": {"grid": [9.0, 144.0, 5], "log": True}}).axes
    np.testing.assert_allclose(axis.values, [9.0, 18.0, 36.0, 72.0, 144.0])


def test_random_axes_are_seeded_joint_draws_within_their_bounds():
    """The same spec and seed give the same members; another seed other draws; the
    draws stay within [low, high] and cross with the grid."""
    kw = dict(axes={"physics.mu": {"grid": [0.2, 0.4, 2]}, "task.psid": {"random": [-0.3, 0.0]}})
    a, b = _spec(samples=4, seed=1, **kw), _spec(samples=4, seed=1, **kw)
    c = _spec(samples=4, seed=2, **kw)
    ma, mb, mc = a.members(), b.members(), c.members()
    assert len(ma) == 8 and [m.values for m in ma] == [m.values for m in mb]
    assert [m.id for m in ma] == [m.id for m in mb]
    assert [m.values for m in ma] != [m.values for m in mc]
    psid = [m.values["task.psid"] for m in ma]
    assert all(-0.3 <= p <= 0.0 for p in psid) and len(set(psid)) == 4  # 4 draws per grid point


def test_a_vector_field_takes_a_list_of_vectors():
    spec = _spec(axes={"task.cd": {"list": [[0.025, -0.1], [0.02, -0.11]]}})
    scn = spec.scenario(spec.members()[1])
    assert tuple(scn.task.cd) == (0.02, -0.11)


def test_a_vector_component_axis_sets_one_component_of_the_base_vector():
    """ "task.cd[0]" × "task.cd[1]": a grid over the goal's plane, the other component
    the base's; an index past the vector, or a component of a scalar, is an error
    naming the field."""
    spec = _spec(axes={"task.cd[0]": {"grid": [0.0, 0.03, 3]}, "task.cd[1]": {"list": [-0.11]}})
    cds = [tuple(spec.scenario(m).task.cd) for m in spec.members()]
    assert cds == [(0.0, -0.11), (0.015, -0.11), (0.03, -0.11)]
    (one,) = _spec(axes={"task.c0[1]": {"list": [-0.125]}}).members()
    assert tuple(_spec().scenario(one).task.c0) == (-0.02, -0.125)  # c0[0]: the base's
    for field, match in (
        ("task.cd[2]", r"task\.cd has 2 components"),
        ("task.kp[0]", r"task\.kp is not a vector field"),
        ("task.cd[x]", r'a vector\'s component as "table\.key\[i\]"'),
    ):
        with pytest.raises(ParameterError, match=match):
            _spec(axes={field: {"list": [0.0]}})


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(axes={"physics.mux": {"list": [0.1]}}), r"\[physics\]: unknown key\(s\) mux"),
        (dict(axes={"physics.mu": {"list": [50.0]}}), r"axis 'physics.mu' = 50.0.*mu"),
        (dict(axes={"mu": {"list": [0.1]}}), "table.key"),
        (dict(axes={"physics.mu": {"grid": [0.1, 0.5]}}), r"\[start, stop, count\]"),
        (dict(axes={"physics.mu": {"grid": [0.1, 0.5, 0]}}), "count must be an integer ≥ 1"),
        (dict(axes={"physics.mu": {"random": [0.5, 0.1]}}, samples=3), "low < high"),
        (dict(axes={"physics.mu": {"random": [0.1, 0.5]}}), "samples"),
        (dict(samples=3), "no(ne)?"),
        (dict(axes={"physics.mu": {"grid": [0.0, 0.5, 3], "log": True}}), "positive"),
        (dict(axes={"physics.mu": {"list": [0.1], "grid": [0.1, 0.2, 2]}}), "exactly one"),
        (dict(modes=["nope"]), "comparison mode must be one of"),
        (dict(speed=1), r"unknown key\(s\) speed"),
    ],
)
def test_bad_specs_name_the_field_and_the_range(kw, match):
    with pytest.raises(ParameterError, match=match):
        _spec(**kw)


def test_an_unknown_base_is_the_scenarios_own_error():
    with pytest.raises(ParameterError, match="no-such-scenario"):
        sweep_spec.from_data({"base": "no-such-scenario"})


def test_a_spec_file_loads_with_its_base_beside_it(tmp_path):
    """A spec file's base may be a scenario file next to it (a relative path)."""
    from compare.run import scenario

    (tmp_path / "mine.toml").write_text(scenario.resolve("paper-disk").read_text())
    (tmp_path / "s.toml").write_text(
        'base = "mine.toml"\n[axes]\n"physics.mu" = { list = [0.3, 0.4] }\n'
    )
    spec = sweep_spec.load(tmp_path / "s.toml")
    assert [spec.scenario(m).system.mu for m in spec.members()] == [0.3, 0.4]
