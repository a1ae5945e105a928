"""Shared fixtures: one system per example of every registered shape, and seeded samplers
of valid states."""

from __future__ import annotations

import numpy as np
import pytest

from analytic import Hand, Hypothesis, Link, Polygon, System
from analytic.errors import SingularConfigurationError
from analytic.geometry import check_validity, contact_geometry
from analytic.shapes import SHAPES

#: Hand of the paper's Fig. 2 with lower-link contact surfaces long enough for its
#: disk scenario (contacts at d ≈ 0.084 and 0.095 m, docs/errata.md).
HAND = Hand(contact_length_l=0.13)

#: Friction per example (new examples take DEFAULT_MU): a spread of sticking margins.
MU = {"disk": 0.2, "ellipse": 0.3, "pentagon": 0.5, "concave_hexagon": 0.7}
DEFAULT_MU = 0.5

#: One system per example of every registered shape (``analytic.shapes.SHAPES``, each
#: class's ``examples()``), at 40 kg/m²: a new shape reaches every property test.
SYSTEMS = {
    name: System(hand=HAND, obj=build(density=40.0), mu=MU.get(name, DEFAULT_MU))
    for cls in SHAPES.values()
    for name, build in cls.examples().items()
}
CONVEX_PENTAGON = SYSTEMS["pentagon"].obj
CONCAVE_HEXAGON = SYSTEMS["concave_hexagon"].obj


@pytest.fixture(params=sorted(SYSTEMS))
def system(request) -> System:
    return SYSTEMS[request.param]


def sample_states(system: System, n: int, seed: int, near_singular: bool = False):
    """``n`` seeded valid (geometry, ζ̇) pairs under the lower–lower hypothesis.

    θ is drawn around the paper's start (θ ≈ (0.5, 0.73)); ψ uniformly; c follows
    from eq. (7); polygons take the supporting vertices.  States whose contacts fall
    off the contact surfaces or whose links cross the object are rejected.  With
    ``near_singular``, θ is drawn so that the links are within a few degrees of
    parallel (|l̂_1·m̂_2| ∈ [1e-3, 0.05]) — the contacts are then far out and
    validity is not required.
    """
    rng = np.random.default_rng(seed)
    hand = system.hand
    out = []
    tries = 0
    while len(out) < n:
        tries += 1
        if tries > 200 * n:
            raise RuntimeError(f"could not sample {n} valid states for {system.obj}")
        psi = rng.uniform(-np.pi, np.pi)
        theta1 = rng.uniform(0.2, 1.2)
        if near_singular:
            # Lower links parallel when φ_1 + φ_2 = π, i.e. θ_1 + θ_2 = (π − 2(α+β))/(1+ε).
            base = (np.pi - 2 * (hand.alpha + hand.beta)) / (1 + hand.epsilon) - theta1
            theta2 = base + rng.choice([-1, 1]) * rng.uniform(1e-3, 0.05) / (1 + hand.epsilon)
        else:
            theta2 = rng.uniform(0.2, 1.2)
        zeta = np.array([theta1, theta2, psi])
        hyp = Hypothesis((Link.LOWER, Link.LOWER))
        try:
            geom = contact_geometry(system, zeta, hyp)
        except SingularConfigurationError:
            continue
        if isinstance(system.obj, Polygon):
            hyp = Hypothesis(hyp.links, tuple(int(k) for k in geom.sup.s))
            geom = contact_geometry(system, zeta, hyp)
        if not near_singular and not check_validity(system, geom).ok:
            continue
        dzeta = rng.normal(size=3) * np.array([1.0, 1.0, 2.0])
        out.append((geom, dzeta))
    return out


def pytest_collection_modifyitems(items):
    """An agreement test runs whole comparisons against their baselines (1–40 s each):
    it is slow too, so the quick loop (``-m "not slow"``) leaves it to the full suite."""
    for item in items:
        if item.get_closest_marker("agreement") and not item.get_closest_marker("slow"):
            item.add_marker(pytest.mark.slow)
