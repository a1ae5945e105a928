"""Which agreement baselines there are — each built-in scenario in each mode each engine
runs — and which of them a ``twofinger baseline`` command runs."""

from __future__ import annotations

from analytic.errors import ParameterError
from compare.run.engines import ENGINES
from compare.run.scenario import builtin_names


def cases() -> list[tuple[str, str, str]]:
    """Every (scenario, mode, engine) with a committed baseline: each built-in scenario
    in each mode each engine runs (:data:`compare.run.engines.ENGINES`)."""
    return [
        (name, mode, engine.name)
        for name in builtin_names()
        for engine in ENGINES.values()
        for mode in engine.modes
    ]


def scenarios(names: list[str]) -> list[str]:
    """The scenarios named (all built-in ones if none); ParameterError for any other."""
    for name in names:
        if name not in builtin_names():
            raise ParameterError(
                f"baseline scenario {name!r} is not built in; one of {', '.join(builtin_names())}"
            )
    return names or builtin_names()


def engines(asked: list[str] | None) -> tuple[list[str], dict[str, str]]:
    """The engines whose baselines a command runs: those asked for (each must be
    installed), else every installed one; and those left out, each with why."""
    if asked:
        for name in asked:
            why = ENGINES[name].missing()
            if why:
                raise ParameterError(why)
        return asked, {}
    out, left_out = [], {}
    for name, engine in ENGINES.items():
        why = engine.missing()
        if why:
            left_out[name] = why
        else:
            out.append(name)
    return out, left_out


def select(
    names: list[str], modes: list[str] | None, engine_names: list[str]
) -> list[tuple[str, str, str]]:
    """The cases of the scenarios ``names`` on the engines ``engine_names`` in ``modes``
    (every mode if none); ParameterError where there is none."""
    chosen = [
        (name, mode, engine)
        for name, mode, engine in cases()
        if name in names and engine in engine_names and (not modes or mode in modes)
    ]
    if not chosen:
        raise ParameterError(
            f"no baseline of engine {'/'.join(engine_names)} in mode {'/'.join(modes)}: "
            f"the engines' modes are {_engine_modes()}"
        )
    return chosen


def _engine_modes() -> str:
    return "; ".join(f"{e.name}: {', '.join(e.modes)}" for e in ENGINES.values())
