"""The progress bar of the long commands (report, baseline, converge, sweep), and the
note of a first run that compiles the model's equations."""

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


#: How long a first run compiles, quoted in its note: ``twofinger compare paper-disk``
#: on an empty cache took 9.7–14.6 s end to end on a 2-core x86_64 machine (eight
#: runs in its quicker and slower spells, 2026-12-25, docs/speed.md), the compiling
#: all but ~1 s of it.
FIRST_RUN_COMPILE = "10–15 s"


class CompileNote:
    """While a command runs: a line on stderr when it starts compiling the model's
    kernels (the first run after an install or an edit of analytic/: numba's compile,
    not a cache load), saying where the compiled code is kept and how long it takes;
    :meth:`done`, at the command's end, says how long it took.  A run whose kernels all
    come from the cache prints nothing.  analytic prints nothing itself: this is the
    hook it calls (:data:`analytic.jit.on_compile`)."""

    def __init__(self):
        #: What to start in another process at the first compile (a command adds it:
        #: callables returning a :class:`compare.run.ahead.Ahead` or None), and what was
        #: started; while any is, :data:`analytic.jit.before_compile` waits on it.
        self.ahead, self.started, self.launched = [], [], False

    def __enter__(self) -> CompileNote:
        from analytic import jit

        _ACTIVE.append(self)
        self.jit, self.previous, self.cache = jit, jit.on_compile, None
        self.awaited = jit.before_compile
        self.before = jit.compile_seconds()
        jit.on_compile = self._started
        return self

    def launch(self) -> None:
        """Start what is to run in another process (at the first compile, or sooner:
        :func:`compile_ahead`), once."""
        if not self.launched:
            self.launched = True
            self.started = [p for p in (start() for start in self.ahead) if p is not None]
            if self.started:  # a kernel one of them compiles: wait for it, then load it
                self.jit.before_compile = self._await

    def _started(self, cache) -> None:
        if self.cache is None:
            self.cache = cache
            self.launch()
            also = ", part of it in a second process" if self.started else ""
            _note(
                f"compiling the model's equations, first run only … (~{FIRST_RUN_COMPILE} "
                f"on a 2-core machine{also}; kept in {cache})"
            )

    def done(self) -> None:
        """The closing line, if the command compiled."""
        if self.cache is not None:
            seconds = self.jit.compile_seconds() - self.before
            _note(f"compiled in {seconds:.1f} s, once: later runs load it from the cache")

    def _await(self, kernel: str) -> None:
        for ahead in self.started:
            ahead.wait_for(kernel)

    def __exit__(self, *exc) -> None:
        _ACTIVE.remove(self)
        self.jit.on_compile, self.jit.before_compile = self.previous, self.awaited
        for ahead in self.started:  # not needed any more: done, or the command ended
            ahead.stop()


_ACTIVE: list[CompileNote] = []


def compile_ahead(start, now: bool = False) -> None:
    """Have the command's :class:`CompileNote` call ``start`` at its first compile (a
    callable returning a started :class:`compare.run.ahead.Ahead` or None: kernels that
    another process compiles meanwhile, and reports), or at once with ``now`` (where
    the command knows it will compile: an empty kernel cache); nothing outside a
    command.  Called once per command."""
    if _ACTIVE:
        _ACTIVE[-1].ahead.append(start)
        if now:
            _ACTIVE[-1].launch()


def _note(text: str) -> None:
    try:
        print(f"twofinger: {text}", file=sys.stderr, flush=True)
    except OSError:  # a closed stderr: the note is not worth failing the run
        pass
