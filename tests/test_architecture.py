"""The package's layers, read statically from the AST (imports inside functions included).

* no import cycle between modules of ``wheelbot_cas``;
* imports between layers point down only (:data:`LAYERS`, lowest first);
* no private name (``_x``) is imported from another module;
* no module reads a file when it is imported (no ``open``/``read_text``/``load_scenario`` at
  module level).
"""

from __future__ import annotations

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "wheelbot_cas"

#: the layers, lowest first; a module may import from its own layer and the ones before it
LAYERS = (
    ("base",),
    ("tape", "graph", "build"),
    ("config",),
    ("sim",),
    ("mpc", "codegen"),
    ("simulation",),
    ("verify",),
    ("reporting",),
    ("cli", "__init__", "__main__"),
)
RANK = {name: i for i, layer in enumerate(LAYERS) for name in layer}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _is_module(dotted: str) -> bool:
    path = PKG.parent / dotted.replace(".", "/")
    return path.with_suffix(".py").exists() or (path / "__init__.py").exists()


def _imports(path: Path) -> list[tuple[str, list[str], int]]:
    """(imported module, names, line) of every import of ``wheelbot_cas`` in ``path``."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(a.name, [], node.lineno) for a in node.names if a.name.split(".")[0] == "wheelbot_cas"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.split(".")[0] != "wheelbot_cas":
                continue
            names = [a.name for a in node.names]
            # `from pkg import module` imports the module
            subs = [f"{mod}.{n}" for n in names if _is_module(f"{mod}.{n}")]
            plain = [n for n in names if f"{mod}.{n}" not in subs]
            out += [(s, [], node.lineno) for s in subs]
            if plain or not subs:
                out.append((mod, plain, node.lineno))
    return out


def _graph() -> dict[str, set[str]]:
    modules = {_module_name(p): p for p in PKG.rglob("*.py")}
    graph = {m: set() for m in modules}
    for m, p in modules.items():
        for target, _, _ in _imports(p):
            if target in modules and target != m:
                graph[m].add(target)
    return graph


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def test_no_import_cycles():
    graph = _graph()
    state: dict[str, int] = {}
    cycles = []

    def visit(m, stack):
        state[m] = 1
        stack.append(m)
        for n in sorted(graph[m]):
            if state.get(n) == 1:
                cycles.append(stack[stack.index(n) :] + [n])
            elif n not in state:
                visit(n, stack)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [])
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_package_layers_are_known():
    assert {_layer(m) for m in _graph()} <= set(RANK), "a new layer: add it to LAYERS (and the README)"


def test_imports_point_down_only():
    up = []
    for m, targets in _graph().items():
        for t in targets:
            if RANK[_layer(t)] > RANK[_layer(m)]:
                up.append(f"{m} imports {t}")
    assert not up, "imports pointing up a layer: " + "; ".join(sorted(up))


def test_no_private_name_is_imported_across_modules():
    bad = []
    for p in PKG.rglob("*.py"):
        for target, names, line in _imports(p):
            bad += [f"{_module_name(p)}:{line} imports {target}.{n}" for n in names if n.startswith("_")]
        modules = {alias for alias, target in _module_aliases(p).items()}
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in modules:
                if node.attr.startswith("_") and not node.attr.startswith("__"):
                    bad.append(f"{_module_name(p)}:{node.lineno} uses {node.value.id}.{node.attr}")
    assert not bad, "; ".join(bad)


def _module_aliases(path: Path) -> dict[str, str]:
    """Local name -> wheelbot_cas module, for `from wheelbot_cas.x import module [as alias]`."""
    out = {}
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("wheelbot_cas"):
            for a in node.names:
                full = f"{node.module}.{a.name}"
                if _is_module(full):
                    out[a.asname or a.name] = full
    return out


def test_no_file_is_read_at_import_time():
    readers = {"open", "read_text", "read_bytes", "load", "loads", "load_scenario", "parse_scenario", "_bundled"}
    bad = []
    for p in PKG.rglob("*.py"):
        tree = ast.parse(p.read_text())
        for node in tree.body:  # module level only: definitions are not run at import
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                continue
            for sub in ast.walk(node):
                if isinstance(sub, ast.Call):
                    f = sub.func
                    name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
                    if name in readers:
                        bad.append(f"{_module_name(p)}:{sub.lineno} calls {name} at import")
    assert not bad, "; ".join(bad)


def test_every_file_the_package_reads_is_package_data():
    """A non-editable install (CI's `pip install .`) ships every template and scenario the code reads."""
    import tomllib

    data = tomllib.loads((PKG.parent / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    for folder in (PKG / "codegen" / "templates", PKG / "config" / "scenarios"):
        package = ".".join(
            folder.relative_to(PKG.parent).parts[:-1]
            if folder.name == "scenarios"
            else folder.relative_to(PKG.parent).parts
        )
        patterns = data[package]
        for f in folder.iterdir():
            if f.suffix == ".py" or f.name == "__pycache__":
                continue
            rel = f.name if folder.name != "scenarios" else f"scenarios/{f.name}"
            assert any(Path(rel).match(p) for p in patterns), f"{f} is not package data of {package}: {patterns}"
