"""Every path the documents name exists: the README, docs/, the packages' READMEs and
the committed reports — a file moved (compare/explain.py → compare/analyse/explain.py)
leaves no stale pointer behind.  Placeholders (a folder or file name in capitals,
``DIR/map.png``, ``SCENARIO--MODE.rrd``) and outputs a command writes are not
paths of the repository."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: The project's documents: not what a tool left in a hidden folder (pytest's
#: ``.pytest_cache/README.md``: the tests collected must not depend on an earlier run).
DOCS = sorted(
    {
        ROOT / "README.md",
        *(ROOT / "docs").glob("*.md"),
        *(ROOT / "reports").glob("*.md"),
        *(p for p in ROOT.glob("*/README.md") if not p.parent.name.startswith(".")),
    }
)
#: A path: folders and a file with an extension, or a folder in backticks ending in /.
_FILE = re.compile(
    r"(?<![\w./:-])((?:[\w.-]+/)+[\w.-]+\.(?:py|md|toml|json|txt|png|sh|cfg|yml|yaml))\b"
)
_FOLDER = re.compile(r"`((?:[\w.-]+/)+)`")
#: Outputs the documents show being written (by the quick start, a report, a run).
_WRITTEN = ("agreement-failures/", "reports/", ".venv/", "/tmp/", "runs/", "out/")
#: Paths named as ones that must not exist, with the reason.
_NOT_PATHS = {"tests/analytic/": "docs/architecture.md: such a folder would shadow a package"}


def _placeholder(path: str) -> bool:
    return any(re.search(r"[A-Z]{2,}", part) for part in path.split("/"))


def _named(text: str) -> set[str]:
    return {m.group(1) for rx in (_FILE, _FOLDER) for m in rx.finditer(text)}


@pytest.mark.parametrize("doc", DOCS, ids=[str(d.relative_to(ROOT)) for d in DOCS])
def test_every_path_a_document_names_exists(doc):
    missing = []
    for path in sorted(_named(doc.read_text(encoding="utf-8"))):
        if _placeholder(path) or path.startswith(("http", "../")):
            continue
        if (ROOT / path).exists() or (doc.parent / path).exists() or path in _NOT_PATHS:
            continue
        if path.count("/") == 1 and path.endswith("/"):  # `analyse/` in a folder's table
            if any((d / path).is_dir() for d in ROOT.iterdir() if d.is_dir()):
                continue
        if path.startswith(_WRITTEN) and not path.endswith(".md"):
            continue  # an output a command writes (reports' pages are committed)
        missing.append(path)
    assert not missing, f"{doc.relative_to(ROOT)} names paths that do not exist: {missing}"


def test_the_check_finds_a_stale_path(tmp_path):
    """The check can fail: a moved module's old path is reported."""
    text = "see `compare/explain.py` and docs/engines.md"
    named = _named(text)
    assert "compare/explain.py" in named and "docs/engines.md" in named
    assert not (ROOT / "compare/explain.py").exists()
