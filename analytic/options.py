"""The analytic run's integrator and hybrid-system settings: plain data (numpy only,
no scipy), so that the command line can state their defaults without loading the
simulator.  :mod:`analytic.simulate` uses and re-exports :class:`SimOptions`."""

from __future__ import annotations

import dataclasses

from analytic.params import positive, spec, validate_fields


@dataclasses.dataclass(frozen=True)
class SimOptions:
    """Integrator and hybrid-system settings (all recorded with every run)."""

    method: str = "DOP853"
    rtol: float = spec(1e-10, unit="-", lo=1e-14, hi=1e-3, source="default")
    atol: float = spec(1e-12, unit="state units", lo=1e-16, hi=1e-3, source="default")
    max_step: float | None = positive(None, unit="s", source="default: None, no limit")
    slip_tol: float = spec(
        1e-9,
        unit="m/s",
        lo=0.0,
        source="below this slip speed a contact is not slipping; its direction then comes "
        "from the slip acceleration (event location leaves |slip| ~ 1e-12 m/s)",
    )
    zeno_window: float = positive(1e-6, unit="s", source="default")
    zeno_events: int = spec(8, unit="events", lo=2, source="default")
    max_events: int = spec(500, unit="events", lo=1, source="default")
    sample_rate: float = positive(1000.0, unit="Hz", source="default")
    max_nfev: int = spec(
        200_000,
        unit="evaluations",
        lo=1,
        source="default: a cap on integrator work (a jamming run's forces can grow without "
        "bound while its steps shrink); paper-disk needs ~400",
    )

    def __post_init__(self):
        validate_fields(self)
        for name in ("zeno_events", "max_events", "max_nfev"):
            object.__setattr__(self, name, int(getattr(self, name)))
