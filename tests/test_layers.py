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
    ("compare.analyse.baseline_check", "compare.output.recording"),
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
    assert users and all(_under(m, "compare.output.recording") for m in users), users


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
        "import sys, compare.cli, compare.cli.parser as c; c.build_parser(); "
        "print(' '.join(m for m in ('scipy', 'numba', 'mujoco', 'rerun', 'matplotlib', "
        "'pyarrow') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", out.stdout


def _graph() -> dict[str, set[str]]:
    """Each package module → the package modules it imports (at module level or inside
    a function: ``ast.walk`` sees both), ``from pkg import mod`` resolved to the module."""
    names = {m for m, _ in _modules()}

    def module_of(imp: str) -> str | None:
        parts = imp.split(".")
        return next(
            (".".join(parts[:k]) for k in range(len(parts), 0, -1) if ".".join(parts[:k]) in names),
            None,
        )

    return {
        m: {r for r in map(module_of, _imports(p)) if r is not None and r != m}
        for m, p in _modules()
    }


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The graph's strongly connected components of more than one module (Tarjan's)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while not comp or comp[-1] != v:
                comp.append(stack.pop())
                on.discard(comp[-1])
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles():
    """No two package modules import each other, directly or around a loop, counting
    the imports inside functions (a lazy import hides a cycle; it does not break it).
    A package's ``__init__`` re-exporting its modules is not an edge back: a module
    imports its package's ``__init__`` only as Python's import machinery does."""
    graph = _graph()
    packages = {m for m, p in _modules() if p.name == "__init__.py"}
    graph = {
        m: {d for d in deps if not (d in packages and _under(m, d))} for m, deps in graph.items()
    }
    assert _cycles(graph) == []


def test_the_cycle_check_finds_a_cycle():
    """The check itself: a loop of three and a pair are found, a chain is not."""
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"e"}, "e": {"d"}, "f": {"a"}}
    assert sorted(_cycles(g)) == [["a", "b", "c"], ["d", "e"]]
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []
