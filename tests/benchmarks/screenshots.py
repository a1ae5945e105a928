"""Screenshots of recordings in Rerun's web viewer, as a user sees them: each `.rrd`
served by `twofinger view --web`, opened in headless Chromium with WebGL in software
(SwiftShader), photographed after the viewer has loaded.  Writes PNGs and a page
(`reports/viewer.md` by default) listing them.  Not a test: it needs Chromium
(Debian's `chromium` package) and Playwright (`pip install playwright`, driving that
Chromium; no browser download), neither a dependency of the project; `twofinger` is
taken from the PATH.

    python tests/benchmarks/screenshots.py [--out reports] [--wait 100] NAME=FILE.rrd ...

Software WebGL takes 55–100 s to load a comparison's recording on a 2-core machine,
so each shot waits ``--wait`` seconds (the viewer reports no "loaded" event a page
could wait on).
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
#: Flags for Chromium as root on a closed network (the env tool's probe's), and
#: SwiftShader for WebGL.
FLAGS = (
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
)


def shot(rrd: str, png: Path, port: int, wait_s: float) -> str:
    """Serve ``rrd``, photograph the page into ``png``; the URL it was served at."""
    from playwright.sync_api import sync_playwright

    exe = shutil.which("twofinger") or str(Path(sys.executable).with_name("twofinger"))
    view = subprocess.Popen(
        [exe, "view", rrd, "--web", "--port", str(port)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = view.stdout.readline()  # the first line is the address: synchronise on it
        m = re.search(r"at (\S+) \(rerun pid", line)
        if not m:
            raise RuntimeError(f"view did not serve {rrd}: {line}{view.stderr.read()}")
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=list(FLAGS))
            page = browser.new_page(viewport={"width": 1800, "height": 1100})
            page.goto(m.group(1))
            page.wait_for_timeout(1000 * wait_s)
            page.screenshot(path=str(png))
            browser.close()
        return m.group(1)
    finally:
        view.terminate()
        view.wait(timeout=60)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("shots", nargs="+", help="NAME=FILE.rrd")
    ap.add_argument("--out", default="reports", help="folder of the page and its PNGs")
    ap.add_argument("--wait", type=float, default=100.0, help="seconds to let it load")
    ap.add_argument("--port", type=int, default=19400)
    args = ap.parse_args()
    out = Path(args.out)
    (out / "viewer").mkdir(parents=True, exist_ok=True)
    lines = [
        "# The recordings in Rerun's web viewer",
        "",
        "Taken by `tests/benchmarks/screenshots.py` (headless Chromium, software WebGL).",
        "",
    ]
    for k, item in enumerate(args.shots):
        name, rrd = item.split("=", 1)
        png = out / "viewer" / f"{name}.png"
        shot(rrd, png, args.port + k, args.wait)
        print(f"{png}", flush=True)
        lines += [f"## {name}", "", f"![{name}](viewer/{name}.png)", ""]
    (out / "viewer.md").write_text("\n".join(lines))


if __name__ == "__main__":
    main()
