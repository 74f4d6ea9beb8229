"""The rooms and their one-way doors (issue 19; docs/architecture.md).

The import graph of the package, the FMU slaves and ``build_fmu.py`` is read with
``ast`` (every import, those inside functions too, and the slaves'
``importlib.import_module(_PKG + ".x")``).  Two rules keep the house in order:

- no circle: the graph of modules has no cycle;
- no door runs back up: a module imports only from its own layer or the layers below
  (ground -> models -> co-simulation and FMUs -> scenarios and studies -> command line).

``python tests/test_import_graph.py`` prints the counts (modules, imports, cycles,
imports running back up) and each offending edge.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "fmu_src"

#: layers, lowest first; a module belongs to the longest prefix listed
LAYER_NAMES = ("ground", "models", "co-simulation and FMUs", "scenarios and studies",
               "command line")
LAYERS = {
    # ground: parameters, their files and validation; resources; executors
    "towedwheel": 0, "towedwheel.params": 0, "towedwheel.fields": 0, "towedwheel.errors": 0,
    "towedwheel.numeric": 0,
    "towedwheel.resources": 0,
    "towedwheel._numba_cache": 0, "towedwheel.parallel": 0, "towedwheel.sweep": 0,
    "towedwheel.ssv": 0,
    # models: linear analysis, nonlinear core, tyre models, vehicles, charts
    "towedwheel.linear": 1, "towedwheel.nonlinear": 1, "towedwheel.tyres": 1,
    "towedwheel.vehicle": 1, "towedwheel._native": 1, "towedwheel.plotting": 1,
    "towedwheel.nonlinear.fold": 1, "towedwheel.plotting.region": 1,
    # co-simulation: the driver, the FMU variables and slaves, the builder, the system
    # description and the masters
    "towedwheel.cosim": 2, "towedwheel.fmu_interface": 2, "towedwheel.fmu_common": 2,
    "towedwheel.tyres.fmu_variables": 2, "towedwheel.tyres.fmu_adapter": 2,
    "towedwheel.vehicle.fmu_variables": 2,
    "towedwheel.importer": 2, "towedwheel.system": 2, "towedwheel.ssp": 2,
    "towedwheel.master": 2, "towedwheel.system_checks": 2, "towedwheel.engine_logs": 2, "towedwheel.fmu_build": 2,
    "TowedWheel": 2, "TowingCar": 2, "TowingVehicle": 2, "TyreModels": 2,
    # scenarios and studies: what users run
    "towedwheel.scenarios": 3, "towedwheel.scenarios.micro_shimmy_region": 3,
    "towedwheel.tyres.benchmark": 3,
    "towedwheel.tyres.harness": 3, "towedwheel.tyres.pipeline": 3,
    "towedwheel.tyres.harness_checks": 3,
    # the command line
    "towedwheel.cli": 4, "towedwheel.cli_common": 4, "towedwheel.__main__": 4,
    "towedwheel.linear.cli": 4, "towedwheel.nonlinear.cli": 4, "towedwheel.tyres.cli": 4,
    "towedwheel.scenarios.cli": 4, "towedwheel.scenarios.continuation_cli": 4,
    "towedwheel.scenarios.fold_cli": 4, "towedwheel.params_cli": 4, "build_fmu": 4,
}


def modules() -> dict[str, Path]:
    """Module name -> file: the package, the slaves beside it, build_fmu.py."""
    out = {}
    pkg = SRC / "towedwheel"
    for f in sorted(pkg.rglob("*.py")):
        parts = list(f.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    for f in sorted(SRC.glob("*.py")):
        out[f.stem] = f
    out["build_fmu"] = ROOT / "build_fmu.py"
    return out


def _is_package(name: str, files: dict[str, Path]) -> bool:
    return files[name].name == "__init__.py"


def _resolve(name: str, files: dict[str, Path]) -> str | None:
    """The longest prefix of ``name`` that is a module of ours."""
    parts = name.split(".")
    while parts:
        cand = ".".join(parts)
        if cand in files:
            return cand
        parts.pop()
    return None


def imported_names(name: str, files: dict[str, Path]) -> set[str]:
    """Every dotted module name that ``name`` imports (anywhere in its file)."""
    tree = ast.parse(files[name].read_text(), str(files[name]))
    pkg = name if _is_package(name, files) else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                found.add(a.name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[:len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            for a in node.names:
                sub = f"{mod}.{a.name}"
                found.add(sub if sub in files else mod)
        elif (isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "import_module"
              and node.args and isinstance(node.args[0], ast.BinOp)
              and isinstance(node.args[0].right, ast.Constant)):
            # the slaves: importlib.import_module(_PKG + ".fmu_common")
            found.add("towedwheel" + node.args[0].right.value)
        elif (isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "modules"
              and node.args and getattr(node.args[0], "id", "") == "_PKG"):
            # the slaves: _common.modules(_PKG, "fmu_interface", "cosim", ...)
            found.update("towedwheel." + a.value for a in node.args[1:])
    return found


def imports(name: str, files: dict[str, Path]) -> set[str]:
    """The modules of ours that ``name`` imports (anywhere in its file)."""
    out = {_resolve(m, files) for m in imported_names(name, files)}
    return {m for m in out if m and m != name}


def layer(name: str) -> int:
    parts = name.split(".")
    while parts:
        cand = ".".join(parts)
        if cand in LAYERS:
            return LAYERS[cand]
        parts.pop()
    raise KeyError(f"module '{name}' has no layer in tests/test_import_graph.py LAYERS")


def graph() -> dict[str, set[str]]:
    files = modules()
    return {m: imports(m, files) for m in files}


def cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in g.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def back_up(g: dict[str, set[str]]) -> list[tuple[str, str]]:
    return sorted((a, b) for a, bs in g.items() for b in bs if layer(a) < layer(b))


def test_every_module_has_a_layer():
    for m in modules():
        layer(m)   # raises KeyError naming the module


def test_every_import_of_ours_names_an_existing_module():
    # a relative import inside a function that counts its dots wrong fails only when it
    # runs; here it fails at once
    files = modules()
    bad = [(m, i) for m in files for i in imported_names(m, files)
           if i.split(".")[0] == "towedwheel" and i not in files]
    assert bad == []


def test_no_circle_of_imports():
    assert cycles(graph()) == []


def test_no_import_runs_back_up():
    assert back_up(graph()) == []


def test_the_package_never_imports_the_build_script():
    g = graph()
    assert not [m for m, bs in g.items() if "build_fmu" in bs]


def test_module_sizes():
    # params.py keeps only the physical parameters, their metadata, validation and the
    # file loader; no Python module over 600 lines (issue 19)
    files = modules()
    n = {m: len(f.read_text().splitlines()) for m, f in files.items()}
    assert n["towedwheel.params"] <= 450
    assert max(n.values()) <= 600, max(n, key=n.get)


if __name__ == "__main__":
    g = graph()
    files = modules()
    n_edges = sum(len(v) for v in g.values())
    cyc = cycles(g)
    up = back_up(g)
    print(f"{len(g)} modules, {n_edges} imports, {len(cyc)} cycles, {len(up)} imports "
          f"running back up")
    for c in cyc:
        print("  cycle:", " <-> ".join(c))
    for a, b in up:
        print(f"  up: {a} ({LAYER_NAMES[layer(a)]}) -> {b} ({LAYER_NAMES[layer(b)]})")
    sizes = sorted(((len(f.read_text().splitlines()), m) for m, f in files.items()),
                   reverse=True)[:5]
    print("largest:", ", ".join(f"{m} {k}" for k, m in sizes))


def test_no_private_name_crosses_a_module_boundary():
    """Issue 26: what one module takes from another is public.  ``from X import _name``
    inside the package is refused; a private *module* (``_native``, ``_kernels``,
    ``_numba_cache``, ``_dimless``) is the package's own plumbing and may be imported."""
    offenders = []
    for name, path in modules().items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                for a in node.names:
                    if a.name.startswith("_") and not a.name.startswith("__"):
                        full = f"{node.module or ''}.{a.name}".lstrip(".")
                        if not _is_private_module(node, a.name, path):
                            offenders.append(f"{name}: from {node.module} import {a.name}"
                                             f" ({full})")
    assert not offenders, "\n".join(offenders)


def _is_private_module(node: ast.ImportFrom, alias: str, path: Path) -> bool:
    """``from . import _kernels`` names a module file, not a private name."""
    base = path.parent
    for _ in range(max(node.level - 1, 0)):
        base = base.parent
    if node.module and node.level:
        base = base.joinpath(*node.module.split("."))
    elif node.module:
        base = ROOT / "fmu_src" / Path(*node.module.split("."))
    return (base / f"{alias}.py").exists() or (base / alias / "__init__.py").exists()
