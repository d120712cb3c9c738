"""The package's import layers (issue 22): no cycle, no import upwards, api imported by the command line only.

Read from the source with ``ast``: every ``import`` statement of every module, at module level and
inside functions alike (an import inside a function is still a dependency, only a later one).
Names built at run time are not imports: the package's ``__init__`` exports the public names
lazily from a table of module paths (``wingbeat.api`` among them), and ``wingbeat._moved`` maps the
old paths; neither is an import statement.
"""

import ast
from pathlib import Path

import wingbeat

PACKAGE = Path(wingbeat.__file__).parent

# Lowest first.  A module may import its own layer and those below it, never one above.  A module
# is in the layer of the longest prefix that names it.
LAYERS = (
    ("base", ("wingbeat", "wingbeat.errors", "wingbeat.params", "wingbeat.results", "wingbeat.cache",
              "wingbeat._moved", "wingbeat.gym_registration", "wingbeat.ranges")),
    ("physics", ("wingbeat.physics",)),
    # what the plant speaks and the controller it flies unless told otherwise
    ("control protocol", ("wingbeat.control.protocol", "wingbeat.control.mahjoubi2012")),
    ("sim", ("wingbeat.sim",)),
    ("figures", ("wingbeat.figures",)),
    ("analysis", ("wingbeat.analysis",)),
    # designs built on the analyses (the averaged model, the authority), and the registry of all
    ("control designs", ("wingbeat.control",)),
    ("studies", ("wingbeat.studies",)),
    ("report", ("wingbeat.report",)),
    ("api", ("wingbeat.api",)),
    ("command line", ("wingbeat.cli", "wingbeat.cli_common", "wingbeat.cli_studies", "wingbeat.__main__")),
)
API_USERS = {"wingbeat.cli"}


def module_name(path: Path, root: Path = PACKAGE) -> str:
    parts = path.relative_to(root.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def is_package(name: str, root: Path = PACKAGE) -> bool:
    return (root.parent / name.replace(".", "/") / "__init__.py").is_file()


def is_module(name: str, root: Path = PACKAGE) -> bool:
    return is_package(name, root) or (root.parent / (name.replace(".", "/") + ".py")).is_file()


def imports(path: Path, root: Path = PACKAGE) -> list[tuple[str, int, bool]]:
    """(module imported, line, inside a function) for each import of the package's own modules."""
    name = module_name(path, root)
    here = name if is_package(name, root) else name.rsplit(".", 1)[0]
    top = root.name
    found = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            inside = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if isinstance(child, ast.Import):
                found.extend((a.name, child.lineno, in_function) for a in child.names
                             if a.name == top or a.name.startswith(top + "."))
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = here.split(".")
                    base = ".".join(base[:len(base) - (child.level - 1)])
                    source = f"{base}.{child.module}" if child.module else base
                elif child.module and (child.module == top or child.module.startswith(top + ".")):
                    source = child.module
                else:
                    continue
                for a in child.names:  # `from . import cache` imports the module wingbeat.cache
                    sub = f"{source}.{a.name}"
                    found.append((sub if is_module(sub, root) else source, child.lineno, in_function))
            visit(child, inside)

    visit(ast.parse(path.read_text(), str(path)), False)
    return found


def graph(root: Path = PACKAGE) -> dict[str, list[tuple[str, int, bool]]]:
    return {module_name(p, root): imports(p, root) for p in sorted(root.rglob("*.py"))}


def layer(name: str) -> int | None:
    best = None
    for index, (_, prefixes) in enumerate(LAYERS):
        for prefix in prefixes:
            if (name == prefix or name.startswith(prefix + ".")) and (best is None or len(prefix) > best[1]):
                best = (index, len(prefix))
    return None if best is None else best[0]


def upward(edges) -> list[str]:
    out = []
    for source, targets in edges.items():
        for target, line, in_function in targets:
            if layer(target) > layer(source):
                where = "inside a function" if in_function else "at module level"
                out.append(f"{source} (layer {LAYERS[layer(source)][0]}) imports {target} "
                           f"(layer {LAYERS[layer(target)][0]}) on line {line}, {where}")
    return out


def cycles(edges) -> list[list[str]]:
    """The strongly connected components of more than one module (or a module importing itself)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def strong(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w, _, _ in edges.get(v, ()):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1 or any(t == v for t, _, _ in edges.get(v, ())):
                out.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            strong(v)
    return out


EDGES = graph()


def test_the_reader_finds_imports_at_module_level_and_inside_functions():
    trim = {t for t, _, f in EDGES["wingbeat.sim.trim"] if not f}
    assert {"wingbeat.physics.vehicle", "wingbeat.cache", "wingbeat.params"} <= trim
    cli = {t for t, _, f in EDGES["wingbeat.cli"] if f}
    assert "wingbeat.api" in cli  # the command line imports the API inside its commands


def test_every_module_is_in_a_layer():
    assert [m for m in EDGES if layer(m) is None] == []


def test_no_import_cycle():
    assert cycles(EDGES) == []


def test_no_import_against_the_layers_order():
    assert upward(EDGES) == []


def test_only_the_command_line_imports_the_api():
    users = sorted({m for m, targets in EDGES.items() for t, _, _ in targets if t == "wingbeat.api"})
    assert set(users) <= API_USERS, users


def test_the_folders_init_files_import_nothing():
    """Importing wingbeat.control.protocol runs wingbeat/control/__init__.py: it must stay empty."""
    for path in PACKAGE.glob("*/__init__.py"):
        assert imports(path) == [], path


def test_the_checks_catch_a_cycle_and_an_upward_import(tmp_path):
    root = tmp_path / "wingbeat"
    (root / "physics").mkdir(parents=True)
    (root / "report").mkdir()
    for p in (root, root / "physics", root / "report"):
        (p / "__init__.py").write_text("")
    (root / "params.py").write_text("from . import errors\n")
    (root / "errors.py").write_text("def f():\n    from .params import x\n")
    (root / "physics" / "wing.py").write_text("from ..params import Params\nfrom ..report import section\n")
    (root / "report" / "section.py").write_text("from ..physics.wing import x\n")
    edges = graph(root)
    assert cycles(edges) == [["wingbeat.errors", "wingbeat.params"],
                             ["wingbeat.physics.wing", "wingbeat.report.section"]]
    assert upward(edges) == ["wingbeat.physics.wing (layer physics) imports wingbeat.report.section "
                             "(layer report) on line 2, at module level"]


def _scopes(tree):
    """The module and each function: (name, the import statements directly in its body, nested blocks included)."""
    def own(node):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Lambda)):
                continue
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                yield child
            yield from own(child)

    yield "<module>", list(own(tree))
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node.name, list(own(node))


def test_every_import_of_the_package_resolves_inside_functions_too():
    """An import inside a function runs only when the function does: one that names no module or
    name (a relative path not updated by a move) would fail only then, so each is resolved here."""
    import importlib

    missing = []
    for path in sorted(PACKAGE.rglob("*.py")):
        name = module_name(path)
        here = name if is_package(name) else name.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom) and node.level:
                base = here.split(".")
                source = ".".join(base[:len(base) - (node.level - 1)]) + (f".{node.module}" if node.module else "")
                if not is_module(source):
                    missing.append(f"{name}:{node.lineno}: no module {source}")
                    continue
                module = importlib.import_module(source)
                missing += [f"{name}:{node.lineno}: {source} has no {a.name}" for a in node.names
                            if not (hasattr(module, a.name) or is_module(f"{source}.{a.name}"))]
    assert not missing, "\n".join(missing)


def test_no_name_is_imported_twice_in_one_scope():
    """Two imports binding one name in a module or function: the second silently replaces the first
    (two modules' make_config, say)."""
    twice = []
    for path in sorted(PACKAGE.rglob("*.py")):
        for scope, nodes in _scopes(ast.parse(path.read_text(), str(path))):
            seen = {}
            for node in nodes:
                for a in node.names:
                    bound = a.asname or a.name.split(".")[0]
                    # `import a` and `import a.b` both bind the package a: the same object
                    what = (getattr(node, "module", None), a.name if a.asname or isinstance(node, ast.ImportFrom) else bound)
                    if seen.get(bound, what) != what:
                        twice.append(f"{module_name(path)}:{node.lineno} ({scope}): {bound}")
                    seen[bound] = what
    assert not twice, "\n".join(twice)
