"""Named tolerance tiers of the analytic model, each with the source of its error.

Tests and guards use these names, never bare literals, so a tolerance is changed in
one place and its reason travels with it.
"""

#: Identities between two closed forms of the same quantity, evaluated in float64
#: (e.g. eq. (7) against a linear solve).  Error source: rounding, amplified by the
#: condition number of the 2x2 systems, which stays below ~1e3 away from singular
#: configurations.  Relative.
MACHINE = 1e-12

#: Two independent derivations solved as different linear systems (closed forms of
#: eqs. (23), (37)/(41) against the Newton–Euler solve).  Error source: rounding in
#: systems up to 10x10 with condition numbers up to ~1e5.  Relative.
INDEPENDENT_SOLVE = 1e-9

#: Analytic derivative against a central finite difference with step ``FD_STEP``.
#: Error source: truncation O(h² f''') ≈ 1e-12 plus rounding O(eps f / h) ≈ 2e-10 in
#: units of the function's scale; 1e-7 leaves room for a factor-100 amplification
#: near singular configurations (tests scale it by the local condition number).
#: Relative to the derivative's norm plus the function's scale.
FINITE_DIFFERENCE = 1e-7

#: Step of the central finite differences, in the units of the variable (rad).
FD_STEP = 1e-5

#: |l̂_1 · m̂_2| below this makes eq. (7) singular (links within ~0.06° of parallel;
#: the condition number of the solve is 1/|l̂_1 · m̂_2|).  Dimensionless.
SINGULAR_LINKS = 1e-3

#: Slack on geometric validity checks (a contact at the end of its contact surface,
#: a vertex that is exactly supporting), in metres.  Error source: the root-finding
#: tolerance of the contact location, ~1e-12 m, with a margin.
GEOMETRY = 1e-9

#: A polygon's neighbouring vertex counts as reaching the link (its vertex guard
#: fires) only this far past the contact vertex's support line, in metres.  Error
#: source: right after a vertex change or a tip the old vertex lies on the line to
#: rounding (~1e-17 m, of either sign); a witness that starts on zero would let the
#: integrator's root finder return the segment's start for a crossing that comes
#: later (the vertex lifts and returns within one step), so the witness is offset
#: by a length far below any contact's scale and 1000× below GEOMETRY.
VERTEX_SLACK = 1e-12

#: Root-finding tolerance of inverse kinematics on θ_i, in rad.
IK_XTOL = 1e-13

#: A 2×2 matrix (A of (21), L of (22)) or a scalar denominator ((29), (38)) is treated
#: as singular when |det| (or |denominator|) falls below this fraction of the product
#: of its entries' scales: a relative condition number of 1e12, beyond which float64
#: results carry fewer than ~4 correct digits.  Dimensionless.
SINGULAR_MATRIX = 1e-12

#: A normal force counts as pushing, and a sticking force as inside the cone, only
#: beyond this fraction of the force scale (max |f| + m|g|): forces are computed to
#: ~1e-12 relative, so anything smaller is rounding, not physics.  Dimensionless.
CONSISTENCY = 1e-9
