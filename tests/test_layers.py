"""The packages and compare's rooms import one way only (docs/architecture.md):
compare → drake_model → mujoco_model → analytic (the Drake engine reuses the MuJoCo
model's geometry and contact readings), and inside compare cli → output → analyse → run →
schema, io.  Read from the source with ast, so a lazy import inside a function counts
too — except the few named here, which sit at an edge on purpose."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: What each layer must not import (prefixes of module names).
FORBIDDEN = {
    "analytic": (
        "mujoco_model",
        "drake_model",
        "compare",
        "mujoco",
        "pydrake",
        "rerun",
        "matplotlib",
        "pyarrow",
    ),
    "mujoco_model": ("drake_model", "pydrake", "compare", "rerun", "matplotlib"),
    "drake_model": ("compare", "rerun", "matplotlib"),
    "compare.schema": ("compare.run", "compare.analyse", "compare.output", "compare.cli"),
    "compare.io": ("compare.run", "compare.analyse", "compare.output", "compare.cli"),
    "compare.run": ("compare.analyse", "compare.output", "compare.cli"),
    "compare.analyse": ("compare.output", "compare.cli"),
    "compare.output": ("compare.cli",),
}
#: Deliberate exceptions, each at an edge: (module, imported module).
ALLOWED = {
    # A baseline that fails keeps the run's recording for a person to open.
    ("compare.analyse.baseline", "compare.output.recording"),
}


def _modules():
    for pkg in ("analytic", "mujoco_model", "drake_model", "compare"):
        for path in sorted((ROOT / pkg).rglob("*.py")):
            rel = path.relative_to(ROOT).with_suffix("")
            name = ".".join(p for p in rel.parts if p != "__init__")
            yield name, path


def _imports(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            out |= {f"{node.module}.{a.name}" for a in node.names}
    return out


def _under(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


@pytest.mark.parametrize("module,path", list(_modules()), ids=lambda x: str(x))
def test_imports_go_one_way(module, path):
    bad = []
    for layer, forbidden in FORBIDDEN.items():
        if not _under(module, layer):
            continue
        for imp in _imports(path):
            hit = next((f for f in forbidden if _under(imp, f)), None)
            if hit and not any(_under(imp, b) for a, b in ALLOWED if a == module):
                bad.append(imp)
    assert not bad, f"{module} imports {sorted(set(bad))} against the layering"


def test_only_the_recording_imports_rerun():
    users = [m for m, p in _modules() if any(_under(i, "rerun") for i in _imports(p))]
    assert users == ["compare.output.recording"]


def test_the_check_can_fail(tmp_path):
    bad = tmp_path / "m.py"
    bad.write_text("def f():\n    from compare.output import report\n")
    assert "compare.output.report" in _imports(bad)


def test_the_command_line_starts_without_the_heavy_libraries():
    """`import compare.cli` and building its parser (what `twofinger list`, `--help`
    and `--version` need) load none of scipy, numba, MuJoCo, Rerun, matplotlib, pyarrow: each
    command imports what it uses when it runs (issue 14's lazy imports)."""
    import subprocess
    import sys

    code = (
        "import sys, compare.cli as c; c.build_parser(); "
        "print(' '.join(m for m in ('scipy', 'numba', 'mujoco', 'rerun', 'matplotlib', "
        "'pyarrow') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", out.stdout
