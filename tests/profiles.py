"""The test suite's size profile: ``TWOFINGER_PROFILE`` = ``ci`` (the default, what the
README's test command and CI run), ``quick`` (a tenth of the Hypothesis examples, for
daily work with ``-m "not slow"``) or ``thorough`` (ten times them, before a release).

Each property test states its size for the ``ci`` profile as ``examples(n)``; the
profile scales it (at least one example).  The draws stay seeded (derandomized), so a
profile runs the same examples on every machine.
"""

from __future__ import annotations

import os

#: The profiles and their scale of every test's ``ci`` size.
PROFILES = {"quick": 0.1, "ci": 1.0, "thorough": 10.0}
NAME = os.environ.get("TWOFINGER_PROFILE", "ci")
if NAME not in PROFILES:
    raise ValueError(f"TWOFINGER_PROFILE must be one of {', '.join(PROFILES)}, got {NAME!r}")


def examples(n: int) -> int:
    """The number of Hypothesis examples of a test whose ``ci`` size is ``n``."""
    return max(1, round(n * PROFILES[NAME]))
