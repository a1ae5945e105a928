"""Derivation of the concave 6-gon of ``paper-hexagon.toml`` (paper Fig. 5–6, §VII).

The paper gives no vertices for its concave 6-gon, only m = 0.14384 kg, the moment of
inertia about the centre of mass ρ = 9.84914e-5 kg m² and the areal density
σ = 40 kg/m².  So the area must be A = m/σ = 3.596e-3 m² and the polar second moment
of area about the centroid J = ρ/σ = 2.462285e-6 m⁴.

Family (ours): a mirror-symmetric 6-gon, before scaling and rotation (x right, y up,
CCW from the bottom, in units of the top half-width w):

    0 (0, −b)   bottom vertex        3 (0, −n)   top vertex
    1 (u, −v)   right foot            4 (−1, 0)  left top corner
    2 (1, 0)    right top corner      5 (−u, −v) left foot

Four shape parameters (b, u, v, n) and the scale w.  J/A² is scale-free, so the
two moment constraints are met by solving J/A²(n) = ρσ/m² for n (brentq) and then
w = sqrt(A / A(n)); b, u, v are scanned.  The notched home plate is (b, u, v) =
(2, 1, 1).  The body orientation δ (the polygon is rotated by δ; ψ0 = 0 stays the
paper's) is scanned too.

Search (scripts outside the repository, seeded Sobol samples of (b, u, v) in
[0.3, 3] × [0.15, 2] × [−1, 2.5], 64 shapes, every root n giving a simple polygon with
1–2 reflex vertices, δ in 10° steps, ψ_d in [−0.6, 0.6] by 0.1, L = 0.13 m): keep the
(shape, δ, ψ_d) whose start and goal IK are unique and valid and whose initial mode
selection at μ = 0.7 gives exactly one mode, and that mode ⟨S,S⟩; run those to
1.5 s.  Of 1041 such runs, 870 stopped (728 a contact running off the 0.13 m link end,
113 "no consistent mode" after an impact or a slip zero, 29 contact loss), 160 ended
in vertex chattering (an edge flush with a link: the simulator has no edge contact),
and 11 reached 1.5 s.  Those that finished with an impact, or were isolated in ψ_d,
were rejected; this one finishes, without impact, for ψ_d in [0.32, 0.36]:

    (b, u, v) = (1.04, 0.48, 2.27), n solved = −0.0597, δ = 260°.

A "swallowtail" pennant: a flat top edge (the top vertex 3 lies only 0.06 w above the
chord, a 6.8° bend) over two long feet with a V-notch between them; the one reflex
vertex is the notch (vertex 0).  At δ = 260° the pennant lies on its side with the
notch pointing up-left; at the start finger 1 touches foot vertex 1 and finger 2 the
top vertex 3 (vertex names refer to the unrotated family).

Contrary to a friction-angle argument (lower links 8–27° from vertical < 35°), the
start is not the obstacle: the initial mode depends on the direction of
θ̈(0) = k_p (θ_d − θ_0), i.e. on the goal, and ⟨S,S⟩ (both contacts sliding towards
the finger tips) is consistent only when θ_d − θ_0 lies in a narrow band around
finger 1 opening while finger 2 closes.  ψ_d is what places it there.

``main()`` prints the derivation and the checks (and runs the ψ_d window, ~5 s);
nothing runs at import.  From the repository root:
``.venv/bin/python compare/scenarios/derive_paper_hexagon.py``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from analytic import Hand, Polygon, System, ik
from analytic.errors import InverseKinematicsError, TwofingerError
from analytic.planning import run_task
from analytic.system import Task
from analytic.tabulate import trajectory

#: The paper's numbers (Fig. 5, §VII).
MASS = 0.14384  # kg
INERTIA = 9.84914e-5  # kg m², about the centre of mass (paper: "9.84914^-5")
DENSITY = 40.0  # kg/m²
MU = 0.7
C0 = (0.01, -0.14383)  # m
PSI0 = 0.0  # rad
CD = (-0.015, -0.12038)  # m
KP, KV, DURATION = 100.0, 20.0, 1.5

#: Our choices (open in the paper), used in paper-hexagon.toml.
SHAPE = (1.04, 0.48, 2.27)  # (b, u, v), units of the top half-width w
DELTA = math.radians(260.0)  # body orientation: the family's shape rotated by δ
PSID = 0.34  # rad
CONTACT_LENGTH_L = 0.115  # m, lower-link contact surface (massless extension of l_l)

AREA = MASS / DENSITY  # m²
POLAR = INERTIA / DENSITY  # m⁴, J about the centroid
RATIO = POLAR / AREA**2  # J/A², scale-free

#: Bracket of the top vertex's depth n below the top chord (w units).  J/A²(n) has a
#: second root near n = −1.15 (a tall peak); this bracket selects the flat top.
N_BRACKET = (-0.5, 0.5)
#: ψ_d grid of the goal-IK scan, rad, and of the run scan around PSID.
PSID_GRID = np.round(np.arange(-0.6, 0.6001, 0.05), 2)
RUN_GRID = np.round(np.arange(0.26, 0.4001, 0.02), 2)
#: Contact length long enough that no contact is rejected for d > L (≤ 0.13 m), m.
LONG_L = 0.13


def raw_vertices(n: float, w: float = 1.0, shape=SHAPE) -> np.ndarray:
    """(6, 2) vertices of the family before recentring and rotation, CCW, m."""
    b, u, v = shape
    return w * np.array([(0.0, -b), (u, -v), (1.0, 0.0), (0.0, -n), (-1.0, 0.0), (-u, -v)])


def area_and_polar(z: np.ndarray) -> tuple[float, float]:
    """Area (m²) and polar second moment about the centroid (m⁴), by the project's code."""
    poly = Polygon.centred(z, density=DENSITY)
    return poly.area, poly.polar_moment


def ratio_of_top(n: float) -> float:
    """J/A² of the family at top-vertex depth n (independent of the scale w)."""
    area, polar = area_and_polar(raw_vertices(n))
    return polar / area**2


def reflex_vertices(z: np.ndarray) -> list[int]:
    """Indices of the reflex (interior angle > π) vertices of a CCW polygon."""
    out = []
    for k in range(len(z)):
        a, p, c = z[k - 1], z[k], z[(k + 1) % len(z)]
        if (p[0] - a[0]) * (c[1] - p[1]) - (p[1] - a[1]) * (c[0] - p[0]) < 0:
            out.append(k)
    return out


def solve_family() -> tuple[float, float]:
    """(n, w): the top-vertex depth and half-width that give the paper's A and J."""
    grid = np.linspace(*N_BRACKET, 201)
    f = np.array([ratio_of_top(n) for n in grid]) - RATIO
    changes = np.nonzero(np.sign(f[:-1]) != np.sign(f[1:]))[0]
    if len(changes) != 1:
        raise RuntimeError(f"expected one root of J/A²(n) = {RATIO} in {N_BRACKET}")
    k = changes[0]
    n = brentq(lambda x: ratio_of_top(x) - RATIO, grid[k], grid[k + 1], xtol=1e-15)
    w = math.sqrt(AREA / area_and_polar(raw_vertices(n))[0])
    return n, w


def vertices() -> np.ndarray:
    """(6, 2) body-frame vertices: centroid at the origin, rotated by DELTA, m."""
    n, w = solve_family()
    raw = raw_vertices(n, w)
    z = np.array(Polygon.centred(raw, density=DENSITY).vertices)
    z[:, 0] = raw[:, 0]  # the centroid lies on the mirror axis: keep x exact
    c, s = math.cos(DELTA), math.sin(DELTA)
    return z @ np.array([[c, -s], [s, c]]).T


def polygon() -> Polygon:
    """The scenario's object: mass and density given, ρ from the shape."""
    return Polygon(vertices=tuple(map(tuple, vertices().tolist())), mass=MASS, density=DENSITY)


def system(contact_length_l: float = CONTACT_LENGTH_L) -> System:
    """The scenario's system (Fig. 2 hand with the given lower contact length)."""
    return System(hand=Hand(contact_length_l=contact_length_l), obj=polygon(), mu=MU)


def task(psid: float = PSID) -> Task:
    return Task(c0=C0, psi0=PSI0, cd=CD, psid=psid, kp=KP, kv=KV, duration=DURATION)


def link_angle_deg(hand: Hand, sol) -> list[float]:
    """Each contact link's inclination from the vertical, deg (> 0: converging below)."""
    out = []
    for i, link in enumerate(sol.hyp.links):
        th = sol.theta[i]
        phi = hand.alpha + th if link == 0 else hand.alpha + hand.beta + (1 + hand.epsilon) * th
        out.append(math.degrees(phi) - 90.0)
    return out


def describe_ik(sol, hand: Hand) -> str:
    """One line: θ, links, contact vertices, d_i and link angles of an IK solution."""
    g = sol.geometry
    return (
        f"theta = {np.round(sol.theta, 6).tolist()} rad, links "
        f"{[k.label for k in sol.hyp.links]}, vertices {list(sol.hyp.vertices)}, "
        f"d = {np.round(g.d, 5).tolist()} m, links "
        f"{np.round(link_angle_deg(hand, sol), 1).tolist()} deg from vertical"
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


def run_summary(psid: float, contact_length_l: float = CONTACT_LENGTH_L) -> str:
    """Status, end time and events of the θ-driven run to (c_d, ψ_d)."""
    try:
        _, res = run_task(system(contact_length_l), task(psid))
    except TwofingerError as err:
        return f"no run: {type(err).__name__}: {str(err).splitlines()[0][:90]}"
    init = ",".join(m.value for m in res.modes[0].modes)
    ev = "; ".join(f"{e.t:.4f} s {e.kind} c{e.contact + 1}" for e in res.events)
    return f"<{init}> {res.status} at {res.t[-1]:.3f} s, psi(T) = {res.y[4, -1]:+.4f}; {ev}"


def toml_vertices() -> str:
    """The vertices as a TOML array, 17 significant digits."""
    rows = ", ".join(f"[{x!r}, {y!r}]" for x, y in vertices().tolist())
    return f"vertices = [{rows}]"


def print_shape(n: float, w: float, poly: Polygon) -> None:
    """The paper's numbers, the solved family, the vertices and the resulting polygon."""
    print(f"Paper: m = {MASS:.5f} kg, rho = {INERTIA:.6g} kg m^2, sigma = {DENSITY:g} kg/m^2")
    print(
        f"  => A = m/sigma = {AREA:.6e} m^2, J = rho/sigma = {POLAR:.6e} m^4, J/A^2 = {RATIO:.9f}"
    )
    b, u, v = SHAPE
    print(f"Family: swallowtail 6-gon (b, u, v) = {SHAPE}; solved n = {n:.12f}, w = {w:.12f} m")
    print(
        f"  top edge {2 * w * 1e3:.2f} mm, feet {2 * u * w * 1e3:.2f} mm apart and "
        f"{v * w * 1e3:.2f} mm below it, notch {b * w * 1e3:.2f} mm below it; "
        f"rotated by delta = {math.degrees(DELTA):.0f} deg"
    )
    print("Vertices (body frame, m, CCW):")
    names = ["notch", "right foot", "right top corner", "top", "left top corner", "left foot"]
    for k, (p, name) in enumerate(zip(poly.z, names, strict=True)):
        print(f"  {k}: ({p[0]:+.12f}, {p[1]:+.12f})  {name}")
    print(f"  hull {sorted(poly.hull.tolist())}; reflex {reflex_vertices(poly.z)}")
    print(
        f"Polygon(mass, density): m = {poly.m:.10g} kg, area = {poly.area:.10e} m^2, "
        f"rho = {poly.rho:.10e} kg m^2 (rel. error {poly.rho / INERTIA - 1:+.2e})"
    )
    print(toml_vertices())


def print_contact_length() -> None:
    """Start and goal IK with long links, and how far the run reaches along them."""
    long_sys = system(LONG_L)
    start = ik.solve(long_sys, C0, PSI0)
    goal = ik.solve(long_sys, CD, PSID)
    print(f"Start (L = {LONG_L}): {describe_ik(start, long_sys.hand)}")
    print(f"Goal (psi_d = {PSID}, L = {LONG_L}): {describe_ik(goal, long_sys.hand)}")
    print(f"  theta_d - theta_0 = {np.round(goal.theta - start.theta, 4).tolist()} rad")
    _, res = run_task(long_sys, task())
    cols = trajectory(long_sys, res)
    print(
        f"Contact length: the run at L = {LONG_L} reaches d1 <= {cols['d1'].max():.5f} m, "
        f"d2 <= {cols['d2'].max():.5f} m; chosen L = {CONTACT_LENGTH_L} m (5 mm grid)"
    )
    for L in (0.11, CONTACT_LENGTH_L):
        print(f"  L = {L}: {run_summary(PSID, L)}")


def print_psid_scans() -> None:
    """The goal IK over PSID_GRID and the runs over RUN_GRID, at the chosen contact length."""
    sys_ = system()
    print(f"Goal IK over psi_d (L = {CONTACT_LENGTH_L} m):")
    ok = []
    for psid, sol in goal_scan(CONTACT_LENGTH_L).items():
        if isinstance(sol, str):
            print(f"  psi_d = {psid:+.2f}: {sol}")
        else:
            ok.append(psid)
            print(f"  psi_d = {psid:+.2f}: {describe_ik(sol, sys_.hand)}")
    print(f"  unique valid goal IK for psi_d in {ok}")
    print(f"Runs over psi_d (L = {CONTACT_LENGTH_L} m):")
    for psid in RUN_GRID:
        print(f"  psi_d = {psid:+.2f}: {run_summary(float(psid))}")


def main() -> None:
    n, w = solve_family()
    print_shape(n, w, polygon())
    print_contact_length()
    print_psid_scans()


if __name__ == "__main__":
    main()
