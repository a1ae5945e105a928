"""The ``twofinger`` argument parser: every subcommand, its arguments and their help,
each subcommand bound to the function that runs it."""

from __future__ import annotations

import argparse

from compare.cli.commands import (
    cmd_check,
    cmd_compare,
    cmd_evaluate,
    cmd_export,
    cmd_list,
    cmd_reproduce,
    cmd_simulate,
)
from compare.cli.commands_baseline import cmd_baseline
from compare.cli.commands_studies import cmd_converge, cmd_report, cmd_sweep
from compare.cli.commands_view import cmd_view
from compare.run.engines import ENGINE_CHOICES, ENGINES
from compare.run.modes import CONTROL_RATE, MODE_SOURCES, MODES, STUDY_MODES
from compare.run.modes import DEFAULT as DEFAULT_MODE

SCENARIO_HELP = "a built-in scenario name (`twofinger list`) or a TOML file"


def _subcommand(sub, name: str, func, help: str, description: str | None = None, scenario=None):
    """Add subcommand `name` running `func`, with a positional `scenario` if given its help."""
    s = sub.add_parser(name, help=help, description=description or help[0].upper() + help[1:] + ".")
    if scenario:
        s.add_argument("scenario", help=scenario)
    s.set_defaults(func=func)
    return s


def _add_out_folder(s) -> None:
    s.add_argument("--out", default="reports", help="output folder (default reports/)")


def _add_mode_filter(s, choices, default: str) -> None:
    s.add_argument(
        "--mode",
        action="append",
        choices=choices,
        help=f"only this comparison mode (repeatable; default: {default})",
    )


def _add_list(sub) -> None:
    _subcommand(sub, "list", cmd_list, "list the built-in scenarios")


def _add_check(sub) -> None:
    s = _subcommand(
        sub, "check-scenario", cmd_check, "validate a scenario and print its parameters"
    )
    s.add_argument("file", help="a built-in scenario name or a TOML file")


def _add_evaluate(sub) -> None:
    s = _subcommand(
        sub,
        "evaluate",
        cmd_evaluate,
        "evaluate the analytic equations at a scenario's start and goal",
        "Inverse kinematics at the start and goal poses, contact geometry and "
        "validity, and at rest the contact forces, M, C, N and the PD torque (50) under "
        "every contact-mode hypothesis, in both model variants.",
        scenario=SCENARIO_HELP,
    )
    s.add_argument(
        "--summary", metavar="FILE.json", help="write the full summary as JSON (default: none)"
    )


def _add_simulate(sub) -> None:
    s = _subcommand(
        sub,
        "simulate",
        cmd_simulate,
        "run a scenario through a model and write its trajectory",
        "The θ-driven run of the paper's §VII: IK for θ_0 and θ_d, the PD error "
        "dynamics (51)/(52), the object's motion with contact modes switching over time. "
        "Writes the trajectory as a parquet table (fixed-rate samples plus every event "
        "time) with the resolved parameters, versions and status in its metadata.",
        scenario=SCENARIO_HELP,
    )
    s.add_argument(
        "--out", metavar="FILE.parquet", help="write the trajectory table (default: none)"
    )
    from analytic.options import SimOptions

    rate = SimOptions().sample_rate
    s.add_argument("--rate", type=float, default=rate, help=f"sample rate, Hz (default {rate:g})")
    s.add_argument(
        "--variant",
        choices=["exact", "paper"],
        help="override the scenario's model variant (default: the scenario's own)",
    )


def _add_reproduce(sub) -> None:
    what = "re-plot the paper's Fig. 3, 4, 6 from our runs and compare its numbers"
    _add_out_folder(_subcommand(sub, "reproduce", cmd_reproduce, what))


def _add_export(sub) -> None:
    s = _subcommand(
        sub,
        "export-mjcf",
        cmd_export,
        "write a scenario's MuJoCo model as standalone MJCF",
        "The MJCF MuJoCo loads on its own: the hand with ε-coupled joints, "
        "BH8-282 link inertias, link contact boxes on the analytic link lines, and the "
        "object as a planar free body, with the scenario's contact and solver settings.",
        scenario=SCENARIO_HELP,
    )
    s.add_argument("--out", required=True, metavar="FILE.xml", help="where to write the MJCF")


def _add_compare(sub) -> None:
    s = _subcommand(
        sub,
        "compare",
        cmd_compare,
        "run a scenario through both models and summarise where they diverge",
        "The analytic run and MuJoCo on the same task, in one of the comparison modes "
        f"({', '.join(MODES)}: see --mode). Prints per-signal divergence "
        "onsets and their causes; writes a JSON summary, a Rerun recording and, "
        "optionally, both trajectories as parquet.",
        scenario=SCENARIO_HELP,
    )
    s.add_argument(
        "--mode",
        choices=MODES,
        default=DEFAULT_MODE,
        metavar="MODE",
        help=f"how MuJoCo's fingers are driven (default {DEFAULT_MODE}): "
        + "; ".join(f"{name}: {m.help}" for name, m in MODES.items()),
    )
    s.add_argument(
        "--control-rate",
        type=float,
        default=CONTROL_RATE,
        help=f"closed-loop: PD law rate, Hz (default {CONTROL_RATE:g})",
    )
    s.add_argument(
        "--mode-source",
        choices=MODE_SOURCES,
        default=MODE_SOURCES[0],
        help="closed-loop: contact mode for 𝓜, 𝒞, 𝒩 from the analytic "
        f"prediction or from MuJoCo's contacts (default {MODE_SOURCES[0]})",
    )
    s.add_argument(
        "--engine",
        choices=ENGINE_CHOICES,
        default="mujoco",
        help="the engine beside the analytic model (default mujoco); 'both' runs every "
        "engine of the mode and compares them with each other too: "
        + "; ".join(f"{n}: {e.help}" for n, e in ENGINES.items()),
    )
    s.add_argument(
        "--summary", metavar="FILE.json", help="write the summary as JSON (default: none)"
    )
    s.add_argument("--rrd", metavar="FILE.rrd", help="write the Rerun recording (default: none)")
    s.add_argument(
        "--render",
        action="store_true",
        help="with --rrd: add MuJoCo's own render of its run (offscreen, camera grasp, "
        "25 frames/s; EGL without a display; skipped with a note where no GL exists)",
    )
    s.add_argument(
        "--trajectories",
        metavar="DIR",
        help="write both runs' tables there, analytic.parquet and mujoco.parquet (default: none)",
    )


def _port(text: str) -> int:
    """A TCP port number, 1024 … 65535 (below 1024 needs privileges)."""
    try:
        port = int(text)
    except ValueError:
        port = -1
    if not 1024 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"a port is a number in 1024 … 65535, got {text!r}")
    return port


def _add_view(sub) -> None:
    s = _subcommand(
        sub,
        "view",
        cmd_view,
        "open a recording in the Rerun viewer",
        "The native viewer needs a display and GPU; --web serves the web viewer "
        "on localhost (WebGL), for machines without them.",
    )
    s.add_argument("file", help="an .rrd written by `twofinger compare --rrd`")
    s.add_argument(
        "--web", action="store_true", help="serve the web viewer on localhost (127.0.0.1) only"
    )
    s.add_argument(
        "--port",
        type=_port,
        help="the web viewer page's port on 127.0.0.1 (default 9090; the recording is "
        "served on a free port beside it)",
    )


def _add_baseline(sub) -> None:
    s = _subcommand(
        sub,
        "baseline",
        cmd_baseline,
        "regenerate or check the agreement baselines (compare/baselines/)",
        "Agreement baselines: per built-in scenario × comparison mode, the "
        "summary metrics, labels and golden series with their tolerance bands. 'update' "
        "reruns them on purpose (with the probe ensemble that sets the MuJoCo bands) and "
        "prints what changed against the committed ones; 'check' runs the comparisons "
        "and reports every quantity outside its band.",
    )
    s.add_argument(
        "action", choices=["update", "check"], help="rebuild the baselines, or check against them"
    )
    s.add_argument("scenarios", nargs="*", help="built-in scenario names (default: all)")
    _add_mode_filter(s, MODES, "all")
    s.add_argument(
        "--engine",
        action="append",
        choices=list(ENGINES),
        help="only this engine's baselines (repeatable; default: every installed engine, "
        "each in the modes it runs)",
    )
    s.add_argument(
        "--dir", help="baseline folder (default: compare/baselines, shipped with the package)"
    )
    s.add_argument(
        "--rrd-dir",
        default="agreement-failures",
        help="check: where the recordings of failing runs go (default agreement-failures/)",
    )


def _add_converge(sub) -> None:
    s = _subcommand(
        sub,
        "converge",
        cmd_converge,
        "convergence study: MuJoCo's errors against timestep and contact settings",
        "Run MuJoCo on the scenario's analytic reference under timestep, "
        "contact solref/solimp, impratio, cone and pad-mass variants; report the errors "
        "before the first analytic event against the wall time (a speed–accuracy plot), "
        "the convergence rate, a least-squares fit of the contact settings and the "
        "settings it recommends.  Writes converge-SCENARIO.md, .png and .json.",
        scenario="a built-in scenario name or a TOML file",
    )
    _add_mode_filter(s, STUDY_MODES, "all of them")
    _add_out_folder(s)
    s.add_argument("--no-fit", action="store_true", help="skip the least-squares fit")
    s.add_argument(
        "--engine",
        choices=tuple(ENGINES),
        default="mujoco",
        help="whose settings to study (default mujoco); drake: timestep, solver and "
        "stiffness around Drake's chosen settings, its modes only, written to "
        "converge-SCENARIO-drake.md and .json",
    )


def _add_sweep(sub) -> None:
    s = _subcommand(
        sub,
        "sweep",
        cmd_sweep,
        "run a sweep spec: one comparison per member, a resumable parquet table",
        "Run every member of the sweep spec (a base scenario, comparison modes, grid / "
        "list / random axes over scenario fields by dotted name) on a local process "
        "pool. Each finished member's row is kept in OUT/members/; running the same spec "
        "again skips them. Writes OUT/sweep.parquet, one row per member.",
    )
    s.add_argument("spec", help="a sweep spec (TOML)")
    s.add_argument("--out", help="output folder (default sweep-SPEC/, SPEC the file's stem)")
    s.add_argument(
        "--workers",
        type=int,
        default=None,
        help="processes (default: the cores this process may use; 1 runs in this one)",
    )
    s.add_argument(
        "--cluster",
        metavar="ADDRESS",
        help="run the members on the Dask distributed cluster whose scheduler is at "
        "ADDRESS (e.g. tcp://host:8786; its workers need twofinger installed); default: "
        "the local pool",
    )


def _add_report(sub) -> None:
    what = "regenerate reports/ from runs of every scenario and mode"
    _add_out_folder(_subcommand(sub, "report", cmd_report, what))


#: The subcommands, in the order `twofinger --help` lists them.
SUBCOMMANDS = (
    _add_list,
    _add_check,
    _add_evaluate,
    _add_simulate,
    _add_reproduce,
    _add_export,
    _add_compare,
    _add_view,
    _add_baseline,
    _add_converge,
    _add_sweep,
    _add_report,
)


class _Parser(argparse.ArgumentParser):
    """argparse's parser whose usage errors are one line (argparse prints the usage
    block first): ``twofinger: error: …`` and where to find the usage, exit 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="twofinger",
        description="The analytic two-finger coupled-joint hand model beside MuJoCo.",
        epilog="Exit codes: 0 finished; 1 a model did not finish or a check failed; "
        "2 bad input or unwritable output (nothing ran); 3 internal error; "
        "130 interrupted; 143 terminated.",
    )
    p.add_argument("--debug", action="store_true", help="on an internal error, print the traceback")
    p.add_argument("--version", action=_Version)
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for add in SUBCOMMANDS:
        add(sub)
    return p


class _Version(argparse._VersionAction):
    """``--version``, its text read only when asked: the package metadata cost ~40 ms at
    the start of every command while the parser was built."""

    def __call__(self, parser, namespace, values, option_string=None):
        self.version = _version()
        super().__call__(parser, namespace, values, option_string)


def _version() -> str:
    """twofinger's version and the engines' it runs with (package metadata: no imports)."""
    from importlib import metadata

    def v(dist):
        try:
            return metadata.version(dist)
        except metadata.PackageNotFoundError:
            return "not installed"

    return f"twofinger {v('twofinger')} (mujoco {v('mujoco')}, rerun-sdk {v('rerun-sdk')})"
