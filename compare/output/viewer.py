"""The Rerun viewer as a child process of ``twofinger view``: started in a process group
of its own, its log filtered to what a person needs (the URL first, then only Rerun's
warnings and errors, without colour codes), and the whole group ended when twofinger is
interrupted or terminated — no viewer or port is left behind.

The web viewer serves two ports on 127.0.0.1: the page (``--port``, default
:data:`WEB_PORT`) and the gRPC proxy the page reads the recording from (a free port).
A port already taken is refused before anything starts, naming it.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import socket
import subprocess
import sys
import threading
from urllib.parse import quote

from analytic.errors import ParameterError

#: The web viewer page's default port (Rerun's own default).
WEB_PORT = 9090
#: How long the web viewer may take to say it is serving, s (it loads the whole
#: recording first: ~1 s for a report's 20 MB recording here).
READY_TIMEOUT = 120.0
#: How long the viewer's process group has to end after SIGTERM before SIGKILL, s.
STOP_TIMEOUT = 10.0
#: Rerun's line when the web viewer serves (rerun-sdk 0.41).
_READY = "Hosting a web-viewer at"
_ANSI = re.compile(r"\x1b\[[0-9;]*m")
_LEVEL = re.compile(r"^\S+\s+(TRACE|DEBUG|INFO|WARN|ERROR)\s+(?:\S+:\s)?(.*)$")


def port_free(port: int) -> bool:
    """Whether 127.0.0.1:``port`` can be bound (nothing listens there)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def free_port() -> int:
    """A port on 127.0.0.1 that nothing listens on now (the OS's pick)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def web_url(port: int, grpc: int) -> str:
    """The page that opens the recording served by the gRPC proxy on ``grpc``."""
    proxy = quote(f"rerun+http://127.0.0.1:{grpc}/proxy", safe="")
    return f"http://127.0.0.1:{port}/?url={proxy}&renderer=webgl"


def command(exe: str, path: str, web: bool, port: int, grpc: int) -> list[str]:
    """The rerun command that shows ``path`` in a viewer of its own.

    By default ``rerun FILE`` hands the file to whatever viewer already listens on
    127.0.0.1:9876 — another user's, on a shared machine — and exits 0; ``--new``
    always starts a new one.  The web viewer serves the page on ``port`` and the
    recording on ``grpc``, both on 127.0.0.1 only."""
    if web:
        return [
            exe, path, "--web-viewer", "--renderer", "webgl", "--bind", "127.0.0.1",
            "--web-viewer-port", str(port), "--port", str(grpc),
        ]  # fmt: skip
    return [exe, path, "--new"]


def _plain(line: str) -> tuple[str | None, str]:
    """(level or None, message) of one line of Rerun's log, colour codes removed."""
    text = _ANSI.sub("", line).rstrip()
    m = _LEVEL.match(text)
    return (m.group(1), m.group(2)) if m else (None, text)


def run(exe: str, path: str, web: bool, port: int = WEB_PORT, say=print) -> int:
    """Show ``path`` in a new viewer and wait for it to close; its exit code.

    ``say`` gets the first line — the URL with the viewer's process id — and Rerun's
    warnings and errors (``rerun: …``) go to stderr.  On SIGINT or SIGTERM
    (KeyboardInterrupt or any BaseException raised while waiting) the viewer's
    process group is ended (SIGTERM, then SIGKILL after :data:`STOP_TIMEOUT`) and the
    exception goes on.

    Raises:
        ParameterError: the page's port is taken, or the web viewer ended or did not
            say it serves within :data:`READY_TIMEOUT` (with its last message).
    """
    grpc = 0
    if web:
        if not port_free(port):
            raise ParameterError(
                f"port {port} on 127.0.0.1 is in use (another viewer, or another program): "
                "serve on another with --port N"
            )
        grpc = free_port()
    env = os.environ | {"NO_COLOR": "1", "RUST_LOG_STYLE": "never"}
    proc = subprocess.Popen(
        command(exe, path, web, port, grpc),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        stdin=subprocess.DEVNULL,
        text=True,
        errors="replace",
        env=env,
        start_new_session=True,  # its own process group: ended as one
    )
    ready, last = threading.Event(), {"error": ""}

    def drain() -> None:  # keeps the pipe from filling; forwards what matters
        for line in proc.stdout:
            level, message = _plain(line)
            if _READY in message:
                ready.set()
            elif level in ("WARN", "ERROR") or (level is None and message):
                last["error"] = message
                print(f"rerun: {message}", file=sys.stderr, flush=True)
        ready.set()  # the viewer ended: stop waiting

    reader = threading.Thread(target=drain, daemon=True)
    reader.start()
    try:
        if web:
            if not ready.wait(READY_TIMEOUT) or proc.poll() is not None:
                code = proc.poll()
                why = f"exited with {code}" if code is not None else "did not start in time"
                raise ParameterError(
                    f"the web viewer {why}: {last['error'] or 'no message'} "
                    f"(page port {port}, recording port {grpc})"
                )
            say(
                f"twofinger: serving {path} at {web_url(port, grpc)} "
                f"(rerun pid {proc.pid}; Ctrl-C stops it)"
            )
        else:
            say(f"twofinger: opening {path} in a new native viewer (rerun pid {proc.pid})")
        code = proc.wait()
    finally:
        stop(proc)
        reader.join(timeout=STOP_TIMEOUT)
    return code


def stop(proc: subprocess.Popen) -> None:
    """End ``proc``'s process group (SIGTERM, SIGKILL after STOP_TIMEOUT) and reap it."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, sig)
        try:
            proc.wait(timeout=STOP_TIMEOUT)
            return
        except subprocess.TimeoutExpired:
            continue
