"""`twofinger view --web` as a user runs it, in a real process: its first line is the
URL, the page is served, a taken port is refused by name, and SIGTERM or SIGINT ends
the viewer's whole process group — no process and no port left behind.  Every wait
is on what a process reports (a line, an exit), bounded by a generous timeout."""

from __future__ import annotations

import os
import queue
import re
import signal
import socket
import subprocess
import sys
import threading
import urllib.request

import pytest

from compare.output import viewer
from compare.output.recording.stream import _stream

#: How long a loaded machine may take to start the web viewer, s (it says so in ~1 s).
STARTS_WITHIN = viewer.READY_TIMEOUT
#: How long twofinger may take to end after the signal: the viewer's group is given
#: viewer.STOP_TIMEOUT before SIGKILL.
ENDS_WITHIN = 3 * viewer.STOP_TIMEOUT


def _recording(path) -> str:
    import rerun as rr

    with _stream(path, "tiny", "tiny") as rec:
        rec.set_time("sim_time", duration=0.0)
        rec.log("/x", rr.Scalars(1.0))
    return str(path)


def _lines(proc) -> queue.Queue:
    q: queue.Queue = queue.Queue()

    def pump():
        for line in proc.stdout:
            q.put(line)
        q.put(None)

    threading.Thread(target=pump, daemon=True).start()
    return q


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # A zombie (ended, not yet reaped by its new parent) holds no port: ended.
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.skipif(sys.platform != "linux", reason="process groups and /proc: Linux")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_view_web_prints_the_url_serves_and_leaves_nothing_behind(tmp_path, sig):
    rrd = _recording(tmp_path / "r.rrd")
    port = viewer.free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "compare.cli", "view", rrd, "--web", "--port", str(port)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        first = _lines(proc).get(timeout=STARTS_WITHIN)
        assert first is not None, proc.stderr.read()
        m = re.match(r"twofinger: serving (\S+) at (\S+) \(rerun pid (\d+);", first)
        assert m and m.group(1) == rrd, first
        url, pid = m.group(2), int(m.group(3))
        assert url.startswith(f"http://127.0.0.1:{port}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A")
        grpc = int(re.search(r"127\.0\.0\.1%3A(\d+)%2Fproxy", url).group(1))
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=30) as page:
            assert page.status == 200  # the page is served
        proc.send_signal(sig)
        code = proc.wait(timeout=ENDS_WITHIN)
        assert code == 128 + sig, proc.stderr.read()
        assert not _alive(pid), "the viewer outlived twofinger"
        assert viewer.port_free(port) and viewer.port_free(grpc)
    finally:
        if proc.poll() is None:
            proc.kill()


def test_a_taken_port_is_refused_by_name(tmp_path, capsys):
    from compare import cli

    rrd = _recording(tmp_path / "r.rrd")
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        assert cli.main(["view", rrd, "--web", "--port", str(port)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"port {port} on 127.0.0.1 is in use" in err[0] and "--port" in err[0]


@pytest.mark.parametrize("bad", ["80", "70000", "x"])
def test_a_port_out_of_range_is_refused(tmp_path, bad, capsys):
    from compare import cli

    rrd = _recording(tmp_path / "r.rrd")
    with pytest.raises(SystemExit) as info:
        cli.main(["view", rrd, "--web", "--port", bad])
    assert info.value.code == 2 and "1024 … 65535" in capsys.readouterr().err


def test_port_without_web_is_refused(tmp_path, capsys):
    from compare import cli

    rrd = _recording(tmp_path / "r.rrd")
    assert cli.main(["view", rrd, "--port", "9999"]) == 2
    assert "--port is the web viewer's" in capsys.readouterr().err
