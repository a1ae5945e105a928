"""The ``view`` command: a recording checked (``rerun rrd verify``) and opened in the
Rerun viewer, native or on the web."""

from __future__ import annotations

import contextlib
import sys

from analytic.errors import ParameterError
from compare import io


def cmd_view(args) -> int:
    import shutil
    from pathlib import Path

    from compare.output import viewer

    if args.port is not None and not args.web:
        raise ParameterError("--port is the web viewer's: use it with --web")
    if not Path(args.file).is_file():
        print(f"twofinger: error: no such recording {args.file!r}", file=sys.stderr)
        return 2
    exe = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    with contextlib.suppress(OSError):  # a folder we may only read: view what is there
        io.recover(Path(args.file).parent)  # a set whose commit was killed: completed first
    problem = _unreadable_recording(exe, args.file)
    if problem:
        print(
            f"twofinger: error: {args.file} is not a readable recording: {problem}", file=sys.stderr
        )
        return 2
    if not args.web and _no_display():
        print(
            "twofinger: error: no display here ($DISPLAY and $WAYLAND_DISPLAY are unset): "
            f"the native viewer cannot open; serve the web viewer with `twofinger view "
            f"{args.file} --web` and open it in a browser",
            file=sys.stderr,
        )
        return 2
    return viewer.run(exe, args.file, args.web, args.port or viewer.WEB_PORT)


#: How long `rerun rrd verify` may take on a recording before view gives up on it, s
#: (a 20 MB report recording verifies in ~0.2 s).
VERIFY_TIMEOUT = 120.0


def _unreadable_recording(exe: str, path: str) -> str | None:
    """Why ``rerun rrd verify`` refuses the file (its last line), or None: a truncated
    recording was streamed into whatever viewer held the port, and a corrupt one made
    Rerun panic with 41 lines."""
    import os
    import subprocess

    if os.path.getsize(path) == 0:  # rerun rrd verify passes an empty file
        return "an empty file"
    try:
        proc = subprocess.run(
            [exe, "rrd", "verify", path],
            capture_output=True,
            text=True,
            timeout=VERIFY_TIMEOUT,
            check=False,
        )
    except subprocess.TimeoutExpired:
        return f"rerun rrd verify did not finish within {VERIFY_TIMEOUT:g} s"
    if proc.returncode == 0:
        return None
    lines = [ln.strip() for ln in (proc.stderr + proc.stdout).splitlines() if ln.strip()]
    return lines[-1] if lines else f"rerun rrd verify exited {proc.returncode}"


def _no_display() -> bool:
    """On Linux, no X11 or Wayland display to open a native window on."""
    import os

    linux = sys.platform.startswith("linux")
    return linux and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
