"""The Python packages' layers (README, design): sil/ (the harness: plants, transports, runner,
logs, report) never imports tools/ (plots of the fault matrix, replay, bench), and neither
edits the import path."""
import ast
import pathlib

ROOT = pathlib.Path(__file__).resolve().parent.parent


def _modules(pkg: str):
    return sorted((ROOT / pkg).rglob("*.py"))


def _imported(path: pathlib.Path):
    """(line, top-level package name) of every import statement of a module (at any depth)."""
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield node.lineno, a.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.lineno, node.module.split(".")[0]


def test_sil_never_imports_tools():
    back = [f"{p.relative_to(ROOT)}:{line}" for p in _modules("sil")
            for line, top in _imported(p) if top == "tools"]
    assert _modules("sil") and not back, f"sil/ imports tools/ at {back}"


def test_no_import_path_edits():
    edits = [f"{p.relative_to(ROOT)}:{n}" for pkg in ("sil", "tools") for p in _modules(pkg)
             for n, line in enumerate(p.read_text().splitlines(), 1) if "sys.path" in line]
    assert not edits, f"sys.path edited at {edits}"
