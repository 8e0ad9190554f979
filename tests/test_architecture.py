"""The layout's promises, checked on the source: every package installed, no import cycle, imports pointing one way
(calibration -> rigs -> beans, calibration -> rsm), and a library that never prints (only the CLI does)."""
import ast
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("beans", "rigs", "rsm", "calibration")


def _modules() -> dict[str, Path]:
    out = {}
    for top in PACKAGES:
        for path in (ROOT / top).rglob("*.py"):
            name = ".".join(path.relative_to(ROOT).with_suffix("").parts)
            out[name.removesuffix(".__init__")] = path
    return out


def _imports(path: Path, modules: dict, everywhere: bool) -> set[str]:
    """Project modules imported by ``path``: at module level (what runs on import), or anywhere with ``everywhere``
    (imports inside functions too). A ``from a.b import c`` names the module a.b.c when there is one."""
    tree = ast.parse(path.read_text())
    nodes = ast.walk(tree) if everywhere else tree.body
    found = set()
    for node in nodes:
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                found.add(sub if sub in modules else node.module)
        elif isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
    return {m for m in found if m in modules}


def _cycles(graph: dict) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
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
    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_every_package_folder_is_installed():
    """pyproject lists its packages (assets/ installs as beancal_assets, which packages.find cannot say): a folder
    left out would be missing from a wheel, not from a source checkout."""
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    folders = {".".join(p.parent.relative_to(ROOT).parts) for top in PACKAGES for p in (ROOT / top).rglob("__init__.py")}
    assert folders <= listed, f"not installed: {sorted(folders - listed)}"
    assert "beancal_assets" in listed


def test_no_import_cycle_even_through_imports_inside_functions():
    modules = _modules()
    for everywhere in (False, True):
        graph = {name: _imports(path, modules, everywhere) - {name} for name, path in modules.items()}
        assert _cycles(graph) == [], f"import cycles ({'any import' if everywhere else 'module level'})"


def test_imports_point_one_way():
    modules = _modules()
    allowed = {"beans": {"beans"}, "rigs": {"rigs", "beans"}, "rsm": {"rsm"},
               "calibration": {"calibration", "rigs", "beans", "rsm"}}
    for name, path in modules.items():
        top = name.split(".")[0]
        wrong = {m for m in _imports(path, modules, everywhere=True) if m.split(".")[0] not in allowed[top]}
        assert not wrong, f"{name} imports {sorted(wrong)}"


def test_the_library_never_prints():
    """Progress and cost estimates go to the `beancal` logger; only the command-line interface prints."""
    for name, path in _modules().items():
        if name.startswith("calibration.cli"):
            continue
        calls = [n.lineno for n in ast.walk(ast.parse(path.read_text()))
                 if isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and n.func.id == "print"]
        assert not calls, f"{path.relative_to(ROOT)} prints at line(s) {calls}"


def _package(module: str) -> str:
    """The stage a module belongs to: calibration's subpackage (calibration.paper for calibration.paper.bean), or
    the module itself for calibration's top-level modules (errors, log, plotting) and the package's __init__."""
    parts = module.split(".")
    return ".".join(parts[:2]) if parts[0] == "calibration" and len(parts) > 2 else module


def test_no_stage_of_calibration_imports_one_that_imports_it():
    """Stages form layers: no two subpackages of calibration import each other, directly or round a loop (the
    package's __init__, which gathers the public API, is left out). paper/ and waves/ imported each other until
    the bean-bean problem got its own home (calibration.bean_bean) and reproduce moved above both."""
    modules = _modules()
    graph: dict[str, set] = {}
    for name, path in modules.items():
        if not name.startswith("calibration.") :
            continue
        here = _package(name)
        graph.setdefault(here, set())
        graph[here] |= {_package(m) for m in _imports(path, modules, everywhere=True)
                        if m.startswith("calibration.") and _package(m) != here}
    for deps in graph.values():
        deps &= set(graph)
    assert _cycles(graph) == [], "stages of calibration that import each other"


MAX_FILE_LINES = 350       # a module one can read in a sitting
MAX_FUNCTION_LINES = 80    # a function one can hold in mind (docstring and comments included)


def test_no_module_or_function_of_the_library_is_too_long_to_read():
    long_files, long_functions = [], []
    for name, path in _modules().items():
        text = path.read_text()
        if len(text.splitlines()) > MAX_FILE_LINES:
            long_files.append(f"{path.relative_to(ROOT)} ({len(text.splitlines())} lines)")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = node.end_lineno - node.lineno + 1
                if length > MAX_FUNCTION_LINES:
                    long_functions.append(f"{name}.{node.name} ({length} lines)")
    assert not long_files, f"modules over {MAX_FILE_LINES} lines: {long_files}"
    assert not long_functions, f"functions over {MAX_FUNCTION_LINES} lines: {long_functions}"
