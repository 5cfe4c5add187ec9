"""The package's layers import only downward, and no generic layer holds a paper's code.

The order is the README's Layout section: the shared checks at the bottom, then the data and
model layers, the analyses, the trainers and figure primitives, the three papers' packages, and
the steps and command line on top. A module may import its own package and any lower layer.
"""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "motorloop"

# top-level module or package of motorloop -> its layer (lower imports nothing higher)
LAYERS = {
    "errors": 0,
    "__init__": 1, "validation": 1, "device": 1, "config": 1, "code_version": 1,
    "io": 2,
    "preprocess": 3,
    "envs": 4,
    "models": 5,
    "tasks": 6,
    "synth": 7,
    "stats": 8,
    "analysis": 9,
    "train": 10,
    "figures": 11, "compare": 11,
    "pretrain": 12, "musim": 12, "dtdm": 12, "cross_paradigm": 12,
    "steps": 13, "cli": 13,
}
PAPERS = ("pretrain", "musim", "dtdm")


def _modules() -> list[Path]:
    return sorted(SRC.rglob("*.py"))


def _package(path: Path) -> str:
    """The top-level name under motorloop of a source file (``io``, ``cli``, ``__init__``)."""
    return path.relative_to(SRC).with_suffix("").parts[0]


def _imported(path: Path) -> set[str]:
    """Top-level motorloop names a module imports, at module level or inside functions."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            modules = [node.module]
            if node.module == "motorloop":  # from motorloop import io, __version__
                modules = [f"motorloop.{alias.name}" for alias in node.names]
        elif isinstance(node, ast.Import):
            modules = [alias.name for alias in node.names]
        else:
            continue
        for module in modules:
            parts = module.split(".")
            if parts[0] == "motorloop":
                names.add(parts[1] if len(parts) > 1 else "__init__")
    return {name if name in LAYERS else "__init__" for name in names}


def test_every_top_level_module_has_a_layer():
    assert {_package(path) for path in _modules()} == set(LAYERS)


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(SRC)))
def test_a_module_imports_only_its_own_package_and_lower_layers(path):
    own = _package(path)
    upward = {name for name in _imported(path)
              if name != own and LAYERS[name] >= LAYERS[own]}
    assert not upward, f"{path.relative_to(SRC)} imports {sorted(upward)} (layer of "\
                       f"{own}: {LAYERS[own]})"


def test_only_the_steps_and_command_line_use_the_papers_packages():
    users = {_package(path) for path in _modules()
             if _package(path) not in PAPERS and _imported(path) & set(PAPERS)}
    assert users <= {"steps", "cli"}


def test_the_import_parser_sees_function_level_imports(tmp_path):
    module = tmp_path / "m.py"
    module.write_text("def f():\n    from motorloop.steps import STEPS\n"
                      "    import motorloop.dtdm.figures\n")
    assert _imported(module) == {"steps", "dtdm"}
