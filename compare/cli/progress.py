"""The progress bar of the long commands (report, baseline, converge, sweep)."""

from __future__ import annotations

import sys


class Progress:
    """A progress bar with an ETA (tqdm, on stderr) over ``total`` steps: calling it
    with a text starts the next step, the previous one done; as a context manager it
    closes with the last step done.  Where stderr is not a terminal (a log, CI) the bar
    is off and each step's text is printed as a line instead (``echo=False``: not,
    where the steps print their own lines)."""

    def __init__(self, total: int, desc: str, file=None, echo: bool = True):
        from tqdm import tqdm

        disable = None if file is None else False  # None: off unless a terminal
        self.bar = tqdm(
            total=total,
            desc=desc,
            unit="step",
            disable=disable,
            file=file or sys.stderr,
            dynamic_ncols=True,
        )
        self.started, self.echo = False, echo

    def __call__(self, text: str) -> None:
        if self.started:
            self.bar.update(1)
        self.started = True
        if not self.bar.disable:
            self.bar.set_postfix_str(text)
        elif self.echo:
            print(f"  {text}", flush=True)

    def write(self, text: str) -> None:
        """A line of output that does not break the bar."""
        if self.bar.disable:
            print(text, flush=True)
        else:
            self.bar.write(text, file=sys.stdout)

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        if self.started and exc[0] is None:
            self.bar.update(1)
        self.bar.close()
