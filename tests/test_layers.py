"""The README's architecture table, checked: imports point down only (core <- methods and data <- commands)."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COMMANDS = {"train", "evaluate", "compare", "odometry", "label", "export", "bench", "__main__"}


def _imports(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out


def _modules(package: str):
    for p in sorted((ROOT / package).rglob("*.py")):
        yield p, p.relative_to(ROOT / package).parts[0].removesuffix(".py")


def test_core_imports_no_command_and_no_upper_package():
    bad = []
    for p, top in _modules("gridodom"):
        if top in COMMANDS:
            continue
        for m in _imports(p):
            parts = m.split(".")
            if parts[0] in ("baselines", "data_tools") or (parts[0] == "gridodom" and len(parts) > 1
                                                           and parts[1] in COMMANDS):
                bad.append(f"{p.relative_to(ROOT)} imports {m}")
    assert not bad, bad


def test_methods_and_data_import_no_command_and_data_tools_no_baselines():
    bad = []
    for package in ("baselines", "data_tools"):
        for p, _ in _modules(package):
            if p.name == "__main__.py":  # a package's command (python -m baselines.csm ...)
                continue
            for m in _imports(p):
                parts = m.split(".")
                if parts[0] == "gridodom" and len(parts) > 1 and parts[1] in COMMANDS:
                    bad.append(f"{p.relative_to(ROOT)} imports the command {m}")
                if package == "data_tools" and parts[0] == "baselines":
                    bad.append(f"{p.relative_to(ROOT)} imports {m}")
    assert not bad, bad
