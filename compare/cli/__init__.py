"""The ``twofinger`` command line: a thin front end over compare/ and analytic/.

Exit codes: 0 success, 1 the run failed (e.g. no IK solution), 2 bad input.

:func:`main` parses the arguments (:mod:`compare.cli.parser`), runs the command
(``commands``, ``commands_view``, ``commands_baseline``, ``commands_studies``) and turns
how it ended into an exit code (:mod:`compare.cli.process`).
"""

from __future__ import annotations

import signal
import sys
import threading
import traceback
import warnings

from analytic.errors import ParameterError
from compare.cli import process
from compare.cli.commands import cmd_compare
from compare.cli.commands_baseline import cmd_baseline
from compare.cli.commands_studies import cmd_converge, cmd_report
from compare.cli.parser import build_parser
from compare.cli.process import EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_OK, EXIT_SIGINT, EXIT_SIGTERM
from compare.cli.progress import CompileNote


def _runs_mujoco(func) -> bool:
    return func in (cmd_compare, cmd_baseline, cmd_converge, cmd_report)


def main(argv=None) -> int:
    main_thread = threading.current_thread() is threading.main_thread()
    if main_thread:
        previous = (
            signal.signal(signal.SIGTERM, process.on_sigterm),
            signal.signal(signal.SIGINT, process.on_sigint),
        )
    process.SIGINTS.clear()
    args = None
    notes = warnings.catch_warnings()
    notes.__enter__()
    warnings.showwarning = process.show_note
    try:
        args = build_parser().parse_args(argv)
        if getattr(args, "render", False):
            from compare.output.render import prepare_gl

            prepare_gl()  # before anything imports MuJoCo, which reads MUJOCO_GL then
        if _runs_mujoco(args.func):
            process.route_mujoco_warnings()
        with CompileNote() as compiling:
            code = args.func(args)
            compiling.done()
        return code
    except ParameterError as err:
        print(f"twofinger: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # output piped into a pager that quit
        return EXIT_OK
    except OSError as err:  # an output path that cannot be written
        where = err.filename or "the outputs"  # a full disk may name no file
        print(f"twofinger: error: cannot write {where}: {err.strerror or err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("twofinger: interrupted", file=sys.stderr)
        return EXIT_SIGINT
    except process.Terminated:
        print("twofinger: terminated", file=sys.stderr)
        return EXIT_SIGTERM
    except Exception as err:  # a bug: say so in one line, not as a traceback
        if process.SIGINTS:  # Ctrl-C broke something on its way (an extension's import)
            print("twofinger: interrupted", file=sys.stderr)
            return EXIT_SIGINT
        debug = args is not None and args.debug
        if debug:
            traceback.print_exc()
        where = "" if debug else " (run with --debug for the traceback)"
        print(f"twofinger: internal error: {type(err).__name__}: {err}{where}", file=sys.stderr)
        return EXIT_INTERNAL
    finally:
        notes.__exit__(None, None, None)
        if main_thread:
            signal.signal(signal.SIGTERM, previous[0])
            signal.signal(signal.SIGINT, previous[1])
