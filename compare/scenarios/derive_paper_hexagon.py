"""Derivation of the concave 6-gon of ``paper-hexagon.toml`` (paper Fig. 5–6, §VII).

The paper gives no vertices for its concave 6-gon, only m = 0.14384 kg, the moment of
inertia about the centre of mass ρ = 9.84914e-5 kg m² and the areal density
σ = 40 kg/m².  So the area must be A = m/σ = 3.596e-3 m² and the polar second moment
of area about the centroid J = ρ/σ = 2.462285e-6 m⁴.

Family (ours): a "home plate" — a 2w × w rectangle over a right isosceles triangle,
point down (a baseball home plate's proportions) — with a V-notch of depth n·w cut
into its flat top edge.  Before recentring, with x to the right and y up (CCW from
the bottom point):

    (0, −2w)   bottom point          (−w, 0)  left top corner
    (w, −w)    right shoulder        (−w, −w) left shoulder
    (w, 0)     right top corner      (0, −n w) notch bottom: the one reflex vertex

Mirror-symmetric about the body y axis; reflex exactly at the notch for 0 < n < 2.
Scaling by w multiplies A by w² and J by w⁴, so J/A² depends on n alone: the one
equation ``J/A²(n) = ρ σ / m²`` is solved for n (brentq), then ``w = sqrt(A / A(n))``
with A(n) the area at w = 1.  The result is recentred with ``Polygon.centred`` and
its x coordinates mirrored exactly.

Why this family: the lower links converge below the object (a V-shaped cradle,
63°–82° below the horizontal over the task); a shape pointing down sits in that V
and touches it at its shoulders, where a vertical flank above and a 45° bevel below
leave the link normal about 10°–18° inside the vertex's normal cone at the start and
at the goal, so the contacts stay on the same vertices (the paper reports no vertex
change).
The notch faces the palm, away from both links: only convex-hull vertices can touch.

``main()`` prints the derivation and the checks; nothing runs at import.  Run from the
repository root: ``/tmp/venv/bin/python compare/scenarios/derive_paper_hexagon.py``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from analytic import Hand, Polygon, System, ik
from analytic.errors import InverseKinematicsError

#: The paper's numbers (Fig. 5, §VII).
MASS = 0.14384  # kg
INERTIA = 9.84914e-5  # kg m², about the centre of mass (paper: "9.84914^-5")
DENSITY = 40.0  # kg/m²
MU = 0.7
C0 = (0.01, -0.14383)  # m
PSI0 = 0.0  # rad
CD = (-0.015, -0.12038)  # m

#: Our choices (open in the paper), used in paper-hexagon.toml.
PSID = -0.15  # rad
CONTACT_LENGTH_L = 0.10  # m, lower-link contact surface (massless extension of l_l)

AREA = MASS / DENSITY  # m²
POLAR = INERTIA / DENSITY  # m⁴, J about the centroid
RATIO = POLAR / AREA**2  # J/A², scale-free

#: Bracket of the notch depth n (in units of w): a visible notch, short of the point.
N_BRACKET = (0.05, 1.5)
#: ψ_d grid of the goal scan, rad.
PSID_GRID = np.round(np.arange(-0.6, 0.6001, 0.05), 2)
#: Contact length long enough that no contact is rejected for d > L, m.
LONG_L = 0.3


def raw_vertices(n: float, w: float = 1.0) -> np.ndarray:
    """(6, 2) vertices of the notched home plate before recentring, CCW, m."""
    return w * np.array(
        [(0.0, -2.0), (1.0, -1.0), (1.0, 0.0), (0.0, -n), (-1.0, 0.0), (-1.0, -1.0)]
    )


def area_and_polar(z: np.ndarray) -> tuple[float, float]:
    """Area (m²) and polar second moment about the centroid (m⁴), by the project's code."""
    poly = Polygon.centred(z, density=DENSITY)
    return poly.area, poly.polar_moment


def ratio_of_notch(n: float) -> float:
    """J/A² of the family at notch depth n (independent of the scale w)."""
    area, polar = area_and_polar(raw_vertices(n))
    return polar / area**2


def solve_family() -> tuple[float, float]:
    """(n, w): the notch depth and half-width that give the paper's A and J."""
    grid = np.linspace(*N_BRACKET, 301)
    f = np.array([ratio_of_notch(n) for n in grid]) - RATIO
    changes = np.nonzero(np.sign(f[:-1]) != np.sign(f[1:]))[0]
    if len(changes) != 1:
        raise RuntimeError(f"expected one root of J/A²(n) = {RATIO} in {N_BRACKET}")
    k = changes[0]
    n = brentq(lambda x: ratio_of_notch(x) - RATIO, grid[k], grid[k + 1], xtol=1e-15)
    w = math.sqrt(AREA / area_and_polar(raw_vertices(n))[0])
    return n, w


def vertices() -> np.ndarray:
    """(6, 2) body-frame vertices (centroid at the origin, exactly mirror-symmetric), m."""
    n, w = solve_family()
    raw = raw_vertices(n, w)
    z = np.array(Polygon.centred(raw, density=DENSITY).vertices)
    # The centroid lies on the mirror axis: keep x exactly at ±w and 0 (no 1e-20 shift).
    z[:, 0] = raw[:, 0]
    return z


def polygon() -> Polygon:
    """The scenario's object: mass and density given, ρ from the shape."""
    return Polygon(vertices=tuple(map(tuple, vertices().tolist())), mass=MASS, density=DENSITY)


def system(contact_length_l: float = CONTACT_LENGTH_L) -> System:
    """The scenario's system (Fig. 2 hand with the given lower contact length)."""
    return System(hand=Hand(contact_length_l=contact_length_l), obj=polygon(), mu=MU)


def cone_margins(poly: Polygon, geom) -> list[float]:
    """Angle (deg) by which each link normal lies inside its contact vertex's normal cone.

    The vertex supports the link while the body-frame outward normal ϑ_i lies between
    the outward normals of the two hull edges at the vertex; the margin is the smaller
    distance to either, i.e. how far the object may turn before the vertex changes.
    """
    hull = list(poly.hull)
    out = []
    for i in range(2):
        k = geom.hyp.vertices[i]
        j = hull.index(k)
        prev, here, nxt = poly.z[hull[j - 1]], poly.z[k], poly.z[hull[(j + 1) % len(hull)]]

        def normal_angle(a, b):
            t = b - a
            return math.atan2(-t[0], t[1])

        def wrap(x):
            return (x + math.pi) % (2 * math.pi) - math.pi

        lo, hi = normal_angle(prev, here), normal_angle(here, nxt)
        out.append(math.degrees(min(wrap(geom.vartheta[i] - lo), wrap(hi - geom.vartheta[i]))))
    return out


def describe_ik(sol, poly: Polygon) -> str:
    """One line: θ, links, contact vertices, d_i and cone margins of an IK solution."""
    g = sol.geometry
    margins = cone_margins(poly, g)
    return (
        f"theta = {np.round(sol.theta, 6).tolist()} rad, links "
        f"{[k.label for k in sol.hyp.links]}, vertices {list(sol.hyp.vertices)}, "
        f"d = {np.round(g.d, 5).tolist()} m, cone margins {np.round(margins, 1).tolist()} deg"
    )


def goal_scan(contact_length_l: float) -> dict[float, object]:
    """IK at (c_d, ψ_d) over PSID_GRID: the solution, or the error text."""
    sys_ = system(contact_length_l)
    out = {}
    for psid in PSID_GRID:
        try:
            out[float(psid)] = ik.solve(sys_, CD, float(psid))
        except InverseKinematicsError as err:
            out[float(psid)] = str(err).split(":")[0]
    return out


def toml_vertices() -> str:
    """The vertices as a TOML array, 17 significant digits."""
    rows = ", ".join(f"[{x!r}, {y!r}]" for x, y in vertices().tolist())
    return f"vertices = [{rows}]"


def main() -> None:
    n, w = solve_family()
    poly = polygon()
    print(f"Paper: m = {MASS:.5f} kg, rho = {INERTIA:.6g} kg m^2, sigma = {DENSITY:g} kg/m^2")
    print(
        f"  => A = m/sigma = {AREA:.6e} m^2, J = rho/sigma = {POLAR:.6e} m^4, J/A^2 = {RATIO:.9f}"
    )
    print(f"Family: notched home plate; solved n = {n:.12f} (notch depth / w), w = {w:.12f} m")
    print(f"  width {2 * w * 1e3:.3f} mm, height {2 * w * 1e3:.3f} mm, notch {n * w * 1e3:.3f} mm")
    print(f"  notch flank angle {math.degrees(math.atan(n)):.2f} deg below the top line")
    print("Vertices (body frame, m, CCW):")
    names = ["bottom point", "right shoulder", "right top", "notch", "left top", "left shoulder"]
    for k, (v, name) in enumerate(zip(poly.z, names, strict=True)):
        print(f"  {k}: ({v[0]:+.12f}, {v[1]:+.12f})  {name}")
    print(f"  hull vertices {sorted(poly.hull.tolist())}; reflex: {set(range(6)) - set(poly.hull)}")
    print(
        f"Polygon(mass, density): m = {poly.m:.10g} kg, area = {poly.area:.10e} m^2, "
        f"rho = {poly.rho:.10e} kg m^2 (rel. error {poly.rho / INERTIA - 1:+.2e})"
    )
    print(toml_vertices())

    long_sys = system(LONG_L)
    start_long = ik.solve(long_sys, C0, PSI0)
    goal_long = ik.solve(long_sys, CD, PSID)
    need = max(start_long.geometry.d.max(), goal_long.geometry.d.max())
    print(
        f"Contact length needed (IK with L = {LONG_L}): start d = "
        f"{np.round(start_long.geometry.d, 5).tolist()}, goal (psi_d = {PSID}) d = "
        f"{np.round(goal_long.geometry.d, 5).tolist()} -> L >= {need:.5f} m; "
        f"chosen L = {CONTACT_LENGTH_L} m"
    )
    try:
        ik.solve(system(Hand().l_l), C0, PSI0)
        print("  the bare 0.065 m lower link suffices at the start")
    except InverseKinematicsError as err:
        print(f"  with L = 0.065 m the start fails: {str(err)[:110]}...")

    sys_ = system()
    start = ik.solve(sys_, C0, PSI0)
    print(f"Start (c0 = {C0}, psi0 = {PSI0}): {describe_ik(start, poly)}")
    print(f"Goal (cd = {CD}, psi_d = {PSID}): {describe_ik(ik.solve(sys_, CD, PSID), poly)}")
    try:
        flipped = ik.solve(system(LONG_L), C0, math.pi)
        print(f"Notch-down alternative (psi0 = pi, L = {LONG_L}): {describe_ik(flipped, poly)}")
    except InverseKinematicsError as err:
        print(f"Notch-down alternative (psi0 = pi): {str(err)[:100]}")

    print(f"Goal IK over psi_d (L = {CONTACT_LENGTH_L} m):")
    same = []
    for psid, sol in goal_scan(CONTACT_LENGTH_L).items():
        if isinstance(sol, str):
            print(f"  psi_d = {psid:+.2f}: {sol}")
            continue
        print(f"  psi_d = {psid:+.2f}: {describe_ik(sol, poly)}")
        if tuple(sol.hyp.vertices) == tuple(start.hyp.vertices):
            same.append(psid)
    if same:
        print(f"  goal contacts on the start vertices for psi_d in [{min(same)}, {max(same)}]")


if __name__ == "__main__":
    main()
