"""The house kept by linters (issue 26, item 4): what `.ci/run` checks with ruff, mypy and
cppcheck before the tests, and the two promises no tool checks by itself.

- Every public function and method of the package is fully annotated (its parameters
  and its return), the numba kernels excepted (numba types them when it compiles them;
  pyproject.toml says so beside their mypy exception).
- mypy's list of modules held to --strict's checks is exactly the ground and models
  layers of ``test_import_graph.LAYERS`` (a module moved between rooms moves here too).
"""

from __future__ import annotations

import ast
import tomllib

from test_import_graph import ROOT, layer, modules

#: numba-compiled: typed by numba, not by annotations (pyproject.toml [tool.mypy])
UNANNOTATED_BY_DESIGN = {"towedwheel.nonlinear._kernels"}


def _public_defs(tree: ast.Module):
    """(qualified name, node, is a method) of the module's public functions and of the
    public methods of its public classes (dunder methods count as public)."""
    def walk(body, prefix, in_class):
        for node in body:
            if isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                yield from walk(node.body, f"{prefix}{node.name}.", True)
            elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                dunder = node.name.startswith("__") and node.name.endswith("__")
                if dunder or not node.name.startswith("_"):
                    yield f"{prefix}{node.name}", node, in_class
    yield from walk(tree.body, "", False)


def _missing(node: ast.FunctionDef | ast.AsyncFunctionDef, method: bool) -> list[str]:
    a = node.args
    positional = a.posonlyargs + a.args
    skip = positional[0] if method and positional else None    # self or cls
    out = [x.arg for x in positional + a.kwonlyargs if x is not skip and x.annotation is None]
    out += [f"*{x.arg}" for x in (a.vararg, a.kwarg) if x is not None and x.annotation is None]
    if node.returns is None:
        out.append("return")
    return out


def test_every_public_function_is_annotated():
    bad = []
    for name, path in modules().items():
        if not name.startswith("towedwheel") or name in UNANNOTATED_BY_DESIGN:
            continue
        for qual, node, method in _public_defs(ast.parse(path.read_text())):
            miss = _missing(node, method)
            if miss:
                bad.append(f"{path.relative_to(ROOT)}:{node.lineno} {qual}: {', '.join(miss)}")
    assert not bad, "public functions without full annotations:\n" + "\n".join(bad)


def test_the_annotation_check_sees_what_it_should():
    """The checker itself: a public function without a return annotation, a method
    without a parameter's, and a private one (not checked)."""
    tree = ast.parse("def f(x: int): ...\nclass C:\n    def g(self, y) -> None: ...\n"
                     "def _h(z): ...\n")
    found = {q: _missing(n, m) for q, n, m in _public_defs(tree)}
    assert found == {"f": ["return"], "C.g": ["y"]}


def test_mypy_strict_set_is_the_ground_and_models_layers():
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mypy"]
    strict = [o for o in cfg["overrides"] if o.get("disallow_untyped_defs") is True]
    assert len(strict) == 1
    # every one of --strict's per-module checks, not a subset
    for flag in ("disallow_any_generics", "disallow_subclassing_any", "disallow_untyped_calls",
                 "disallow_untyped_defs", "disallow_incomplete_defs",
                 "disallow_untyped_decorators", "warn_return_any", "no_implicit_reexport",
                 "strict_equality", "extra_checks"):
        assert strict[0].get(flag) is True, flag
    want = {m for m in modules() if m.startswith("towedwheel") and layer(m) <= 1}
    assert set(strict[0]["module"]) == want - UNANNOTATED_BY_DESIGN
