"""A recording stream encoded in memory and written to its file atomically when the
block ends (a full disk or a stuck encoder is an ``OSError`` naming the file)."""

from __future__ import annotations

import contextlib
import errno

import rerun as rr

from compare import io

#: How long the encoding of a recording may take, s: it is in memory (a 10 s run is
#: ~1 MB, encoded in well under a second), so a stream that has not flushed by then is
#: stuck, and is reported as an output that cannot be written.
FLUSH_TIMEOUT_S = 120.0


@contextlib.contextmanager
def _stream(path, rid: str, name: str, layout=None):
    """A recording stream whose bytes go to ``path`` when the block ends.

    Rerun encodes into memory (its binary stream), flushed with a timeout; the file is
    written by :func:`compare.io.write_atomic`.  Rerun's own file sink blocked for good
    in its flush when the disk filled, deaf to SIGINT and SIGTERM; here a full disk is
    an ``OSError`` naming ``path``, raised in Python, and the old file stays."""
    rec = rr.RecordingStream("twofinger", recording_id=rid)
    stream = rec.binary_stream()
    if layout is not None:
        # Active as well as default: Rerun 0.41's web viewer, served a file, opened it
        # on its own heuristic layout when the saved one was only the default (seen in
        # headless Chromium).
        rec.send_blueprint(layout, make_active=True, make_default=True)
    rec.send_recording_name(name)
    try:
        yield rec
        try:
            data = stream.read(flush=True, flush_timeout_sec=FLUSH_TIMEOUT_S) or b""
        except Exception as err:  # rerun's flush timeout: a stuck encoder, not a bug here
            msg = f"the recording did not flush within {FLUSH_TIMEOUT_S:g} s ({err})"
            raise OSError(errno.ETIMEDOUT, msg, str(path)) from None
    except BaseException:
        # Interrupted (Ctrl-C, SIGTERM) or failed: what was encoded is read and let go,
        # else Rerun warns on stderr that it drops the unread bytes.
        with contextlib.suppress(Exception):
            rec.disconnect()  # the batcher's last bytes into the storage, then read
            stream.read(flush=False)
        raise
    finally:
        rec.disconnect()
    io.write_atomic(path, data)
