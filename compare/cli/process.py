"""The process around a command: its exit codes, its signal handling, and the notes it
prints on stderr instead of Python's and MuJoCo's own warnings."""

from __future__ import annotations

import signal
import sys
import warnings

from compare import io

#: Exit codes (README, "Exit codes"): a script can tell a result from a failure.
EXIT_OK = 0  # finished
EXIT_NOT_FINISHED = 1  # ran, and a model did not finish (or a check did not pass): a finding
EXIT_BAD_INPUT = 2  # bad input or an output that cannot be written: nothing was run
EXIT_INTERNAL = 3  # a bug in twofinger: one line, the traceback with --debug
EXIT_SIGINT = 130  # interrupted (Ctrl-C), 128 + SIGINT
EXIT_SIGTERM = 143  # terminated, 128 + SIGTERM


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that outputs are cleaned up on the way out."""


def on_sigterm(signum, frame):
    raise Terminated


SIGINTS: list[int] = []


def on_sigint(signum, frame):
    """Ctrl-C, remembered: an import it breaks surfaces as an ImportError, not as a
    KeyboardInterrupt, and must still end as an interrupt."""
    SIGINTS.append(signum)
    raise KeyboardInterrupt


def commit(outputs: io.OutputSet) -> None:
    """Commit the run's output set; from then on SIGINT and SIGTERM change nothing.

    A signal during the commit, or any later one, finds the new set complete, so
    ending with 130 / 143 ("the previous outputs untouched") would misreport it.  The
    handlers go from holding the signals (:func:`compare.io.signals_held`) straight
    to :func:`_after_commit`: the command finishes its last lines and exits with its
    own code, the signal noted on stderr.  ``main`` puts the previous handlers back."""
    with io.signals_held(then=_after_commit) as got:
        got += outputs.commit()
    for signum in got[:1]:
        _after_commit(signum, None)


def _after_commit(signum, frame) -> None:
    name = signal.Signals(signum).name
    print(f"twofinger: {name} after the outputs were written: they are complete", file=sys.stderr)


_SHOW_WARNING = warnings.showwarning


def show_note(message, category, filename, lineno, file=None, line=None) -> None:
    """twofinger's own warnings (a discarded compiled-code cache) as one line on
    stderr; any other warning as Python shows it."""
    from analytic.jit import CacheWarning

    if issubclass(category, CacheWarning) or category.__name__ == "RenderWarning":
        print(f"twofinger: note: {message}", file=sys.stderr)
    else:
        _SHOW_WARNING(message, category, filename, lineno, file, line)


def route_mujoco_warnings() -> None:
    """MuJoCo's warnings to stderr instead of its default handler, which also appends
    them to a MUJOCO_LOG.TXT in the current folder: a command writes only the outputs
    asked for.  The plant still detects every warning by MuJoCo's counters and reports
    it with its time (PlantError, the summary's status)."""
    import mujoco

    mujoco.set_mju_user_warning(lambda text: print(f"MuJoCo warning: {text}", file=sys.stderr))
