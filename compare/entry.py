"""The ``twofinger`` console script.  It imports the CLI (numpy, scipy, MuJoCo: most of
a second) inside the interrupt handling, so that Ctrl-C during start-up ends as
cleanly as Ctrl-C during a run: one line, exit code 130.

A signal that arrives once the command has finished — its outputs in place, the
process on its way out — changes nothing: it must not end the process by the signal,
with a code that says it did not finish.  So SIGINT and SIGTERM get a handler that does
nothing before the command (which installs its own for its run and puts these back
when it returns), and are ignored once it has returned, for the interpreter's own
shutdown (which resets the handlers it set to the defaults).  A handler while the
command runs, not SIG_IGN: a caught signal is reset to its default in a child process
(a pool worker, the viewer), an ignored one would stay ignored there."""

import signal
import sys

_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _finished(signum, frame) -> None:
    """A signal after the command: nothing left to stop."""


def main() -> int:
    try:
        from compare.cli import main as cli_main
    except KeyboardInterrupt:
        print("twofinger: interrupted", file=sys.stderr)
        return 130
    for sig in _SIGNALS:
        signal.signal(sig, _finished)
    code = cli_main()
    for sig in _SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    return code
