"""The layer rule of docs/architecture (README "Layout"), read from the import graph with ast.

Layers bottom up: config -> link -> fe -> chain -> controllers -> experiment -> linear -> run
-> analysis -> output -> cli. ``linear`` (the plant as a python-control system, LQR/LQG
designs) needs ``fe`` and ``chain`` and is needed by ``run``, whose dispatcher designs the
optimal laws it runs. A module may import its own layer and the layers below, never one
above; the graph of flexsim's modules has no circle; ``fe``, ``link``, ``experiment`` and
``controllers`` import no mujoco, rerun or matplotlib; only ``output`` imports rerun and
matplotlib. Every import counts, also one inside a function (a lazy import is still a
dependency).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ["config", "link", "fe", "chain", "controllers", "experiment", "linear", "run",
          "analysis", "output", "cli"]
RANK = {name: i for i, name in enumerate(LAYERS)}
NO_ENGINES = {"config", "link", "fe", "experiment", "controllers"}   # no mujoco/dm_control
OUTPUT_ONLY = ("rerun", "matplotlib")
ENGINES = ("mujoco", "dm_control")
# Package-level modules outside the layers: the entry point and the one MuJoCo import.
TOP = {"flexsim": None, "flexsim.__main__": "cli", "flexsim._mujoco": "chain"}


def module_name(path: Path, root: Path = ROOT) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def layer_of(module: str) -> str | None:
    """The layer of a flexsim or controllers module (None: the bare ``flexsim`` package)."""
    if module in TOP:
        return TOP[module]
    if module.split(".")[0] == "controllers":
        return "controllers"
    return module.split(".")[1]


def imports(path: Path, module: str) -> set[str]:
    """Absolute names of every module ``path`` imports (relative imports resolved)."""
    tree = ast.parse(path.read_text())
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                stem = ".".join(base + ([node.module] if node.module else []))
            else:
                stem = node.module
            out.add(stem)
            # `from pkg import sub` may import a submodule: count it as pkg.sub
            out.update(f"{stem}.{a.name}" for a in node.names)
    return out


def graph(root: Path = ROOT) -> dict[str, set[str]]:
    """module -> the flexsim/controllers modules and third-party top names it imports."""
    files = sorted((root / "flexsim").rglob("*.py")) + sorted((root / "controllers").rglob("*.py"))
    mods = {module_name(f, root): f for f in files}
    out = {}
    for mod, f in mods.items():
        deps = set()
        for name in imports(f, mod):
            top = name.split(".")[0]
            if top in ("flexsim", "controllers"):
                # the longest prefix that is one of our modules
                parts = name.split(".")
                while parts and ".".join(parts) not in mods:
                    parts.pop()
                if parts:
                    deps.add(".".join(parts))
            else:
                deps.add(top)
        deps.discard(mod)
        out[mod] = deps
    return out


def violations(g: dict[str, set[str]]) -> list[str]:
    bad = []
    for mod, deps in g.items():
        here = layer_of(mod)
        for dep in deps:
            if dep.split(".")[0] in ("flexsim", "controllers"):
                there = layer_of(dep)
                if here and there and RANK[there] > RANK[here]:
                    bad.append(f"{mod} ({here}) imports {dep} ({there}): an upward import")
            elif dep in ENGINES and here in NO_ENGINES:
                bad.append(f"{mod} ({here}) imports {dep}")
            elif dep in OUTPUT_ONLY and here != "output":
                bad.append(f"{mod} ({here}) imports {dep}: only output/ may")
    return sorted(bad)


def cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """Every circle of imports among our modules (each found once, from its smallest module)."""
    ours = {m: {d for d in deps if d in g} for m, deps in g.items()}
    found = []

    def visit(start, node, path):
        for nxt in sorted(ours[node]):
            if nxt == start:
                found.append(path + [start])
            elif nxt > start and nxt not in path:
                visit(start, nxt, path + [nxt])

    for m in sorted(ours):
        visit(m, m, [m])
    return found


def _top_level_names(tree: ast.Module) -> set[str]:
    """Names a module defines at its top level (also inside top-level if/try blocks)."""
    names, todo = set(), list(tree.body)
    while todo:
        node = todo.pop()
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign, ast.AugAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for t in targets:
                names.update(n.id for n in ast.walk(t) if isinstance(n, ast.Name))
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names.update((a.asname or a.name).split(".")[0] for a in node.names)
        elif isinstance(node, (ast.If, ast.Try, ast.With)):
            todo.extend(node.body + getattr(node, "orelse", []) + getattr(node, "finalbody", [])
                        + [s for h in getattr(node, "handlers", []) for s in h.body])
    return names


def unresolved(root: Path = ROOT) -> list[str]:
    """Every import of a flexsim or controllers name, in the package, scripts/ and tests/, that
    names no module and no top-level name of its module (a moved or deleted module: the import
    graph above would silently drop it)."""
    files = sorted((root / "flexsim").rglob("*.py")) + sorted((root / "controllers").rglob("*.py"))
    mods = {module_name(f, root): f for f in files}
    names: dict[str, set[str]] = {}

    def defines(mod: str, name: str) -> bool:
        if mod not in names:
            names[mod] = _top_level_names(ast.parse(mods[mod].read_text()))
        return f"{mod}.{name}" in mods or name in names[mod]

    bad = []
    others = sorted((root / "scripts").rglob("*.py")) + sorted((root / "tests").rglob("*.py"))
    for f in files + others:
        mod = module_name(f, root) if f in files else None
        package = None if mod is None else (mod if f.name == "__init__.py"
                                            else mod.rpartition(".")[0])
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.split(".")[0] in ("flexsim", "controllers") and a.name not in mods:
                        bad.append(f"{f.relative_to(root)}:{node.lineno}: no module {a.name}")
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    if package is None:
                        continue
                    base = package.split(".")[: len(package.split(".")) - node.level + 1]
                    stem = ".".join(base + ([node.module] if node.module else []))
                else:
                    stem = node.module or ""
                if stem.split(".")[0] not in ("flexsim", "controllers"):
                    continue
                if stem not in mods:
                    bad.append(f"{f.relative_to(root)}:{node.lineno}: no module {stem}")
                    continue
                for a in node.names:
                    if a.name != "*" and not defines(stem, a.name):
                        bad.append(f"{f.relative_to(root)}:{node.lineno}: {stem} has no {a.name}")
    return bad


def test_every_import_of_ours_resolves():
    """No import in the package, the scripts or the tests names a module or a name that is not
    there (a lazy import inside a function fails only when it runs)."""
    assert unresolved() == []


def test_every_module_has_a_layer():
    g = graph()
    unknown = [m for m in g if m not in TOP and layer_of(m) not in RANK]
    assert not unknown, f"modules outside the layers {LAYERS}: {unknown}"


def test_no_upward_import_and_no_engine_or_output_library_where_it_does_not_belong():
    assert violations(graph()) == []


def test_no_import_circle():
    assert cycles(graph()) == []


def test_the_rule_catches_a_planted_upward_import(tmp_path):
    """A copy of the tree with one planted violation of each kind fails each check: the rule
    can fail."""
    import shutil

    for pkg in ("flexsim", "controllers"):
        shutil.copytree(ROOT / pkg, tmp_path / pkg, ignore=shutil.ignore_patterns("__pycache__"))
    fe_model = tmp_path / "flexsim" / "fe" / "model.py"
    fe_model.write_text(fe_model.read_text() + "\nfrom ..run import simulate  # planted\n")
    link = tmp_path / "flexsim" / "link" / "section.py"
    link.write_text(link.read_text() + "\nimport matplotlib  # planted\n")
    g = graph(tmp_path)
    bad = violations(g)
    assert "flexsim.fe.model (fe) imports flexsim.run.simulate (run): an upward import" in bad
    assert "flexsim.link.section (link) imports matplotlib: only output/ may" in bad
    assert any("flexsim.fe.model" in c for c in cycles(g))   # run imports fe: now a circle
    for sub in ("scripts", "tests"):
        shutil.copytree(ROOT / sub, tmp_path / sub, ignore=shutil.ignore_patterns("__pycache__"))
    script = tmp_path / "scripts" / "bench.py"
    script.write_text(script.read_text() + "\nfrom flexsim import eigen  # planted: moved\n")
    run_init = tmp_path / "flexsim" / "run" / "__init__.py"
    run_init.write_text(run_init.read_text() + "\nfrom .mujoco_sim import run  # planted\n")
    missing = unresolved(tmp_path)
    assert any(m.startswith("scripts/bench.py:") and m.endswith("flexsim has no eigen")
               for m in missing), missing
    assert any(m.endswith("no module flexsim.run.mujoco_sim") for m in missing), missing


@pytest.mark.parametrize("layer", sorted(NO_ENGINES))
def test_lower_layers_import_without_mujoco_rerun_or_matplotlib(layer):
    """Importing the lower layers in a fresh interpreter loads none of the engines."""
    import subprocess
    import sys

    mod = "controllers" if layer == "controllers" else f"flexsim.{layer}"
    code = (f"import sys, importlib; importlib.import_module({mod!r}); "
            "print(sorted(m for m in ('mujoco', 'rerun', 'matplotlib', 'dm_control') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    assert out.stdout.strip() == "[]"
