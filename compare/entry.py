"""The ``twofinger`` console script.  It imports the CLI (numpy, scipy, MuJoCo: most of
a second) inside the interrupt handling, so that Ctrl-C during start-up ends as
cleanly as Ctrl-C during a run: one line, exit code 130."""

import sys


def main() -> int:
    try:
        from compare.cli import main as cli_main
    except KeyboardInterrupt:
        print("twofinger: interrupted", file=sys.stderr)
        return 130
    return cli_main()
