"""Code versions derived from the code a step reaches (motorloop.code_version)."""

import ast
import shutil
import textwrap
from pathlib import Path

import pytest

from motorloop import code_version
from motorloop.code_version import FUTURE, RUNS, SCOPE, CodeIndex
from tests.conftest import ROOT

# A throwaway motorloop: two stage modules, a registry like motorloop.steps, and library modules
# reached by a from-import of a function, of a submodule, by a relative import, by an import
# of a dotted module, and through getattr.
PACKAGE = {
    "motorloop/__init__.py": '''
        """A small motorloop."""
        ''',
    "motorloop/errors.py": '''
        class InputError(Exception):
            """Bad input."""
        ''',
    "motorloop/lib.py": '''
        """What alpha calls."""
        from motorloop import util
        import motorloop.deep.leaf as leaf

        SCALE = 2


        def work(x):
            """Work."""
            # scale it
            return util.double(x) * SCALE


        def unused(x):
            return -x
        ''',
    "motorloop/util.py": '''
        def double(x):
            return 2 * x


        def triple(x):
            return 3 * x
        ''',
    "motorloop/deep/__init__.py": "",
    "motorloop/deep/leaf.py": '''
        def f():
            return 1


        def g():
            return 2
        ''',
    "motorloop/dyn.py": '''
        def one():
            return 1


        def two():
            return 2
        ''',
    "motorloop/steps/__init__.py": '''
        """The registry."""
        from motorloop.errors import InputError
        from motorloop.steps import other, stage

        STAGES = (stage, other)


        def _steps():
            return {name: getattr(s, name) for s in STAGES for name in s.__all__}


        STEPS = _steps()


        def run_step(smk):
            try:
                STEPS[smk.rule](smk.input, smk.output, smk.params)
            except InputError:
                raise SystemExit(1)
        ''',
    "motorloop/steps/stage.py": '''
        """A stage."""
        from __future__ import annotations

        from .helpers import shared

        __all__ = ["alpha", "beta", "gamma"]

        LIMIT = 3


        def _helper(x):
            return min(x, LIMIT)


        def alpha(inputs, outputs, params):
            """Alpha."""
            from motorloop.lib import work

            return work(_helper(params)) + shared()


        def beta(inputs, outputs, params):
            import motorloop.deep.leaf

            return motorloop.deep.leaf.f()


        def gamma(inputs, outputs, params):
            from motorloop import dyn

            return getattr(dyn, params)()
        ''',
    "motorloop/steps/helpers.py": '''
        def shared():
            return 0


        def other_helper():
            return 1
        ''',
    "motorloop/steps/other.py": '''
        __all__ = ["delta"]


        def delta(inputs, outputs, params):
            return None
        ''',
}
ALL = {"alpha", "beta", "gamma", "delta"}


def _write(root: Path) -> Path:
    for name, text in PACKAGE.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text).lstrip())
    return root


def _versions(root: Path, cache=None) -> dict[str, str]:
    index = CodeIndex(root, cache=cache)
    return {step: index.version(step) for step in index.steps()}


def test_the_steps_are_read_from_the_stage_modules(tmp_path):
    assert CodeIndex(_write(tmp_path)).steps() == {
        "alpha": "motorloop.steps.stage", "beta": "motorloop.steps.stage",
        "gamma": "motorloop.steps.stage", "delta": "motorloop.steps.other"}


@pytest.mark.parametrize("path, old, new, changed", [
    # comments, docstrings and blank lines: no step reruns
    ("motorloop/lib.py", "    # scale it\n", "    # scale it twice\n\n", set()),
    ("motorloop/lib.py", '"""Work."""', '"""Work, in more words."""', set()),
    ("motorloop/lib.py", '"""What alpha calls."""', '"""What alpha calls, and why."""', set()),
    ("motorloop/steps/stage.py", '    """Alpha."""\n', "", set()),
    ("motorloop/errors.py", '"""Bad input."""', '"""Bad input!"""', set()),
    ("motorloop/steps/stage.py", "LIMIT = 3\n", "# the cap\nLIMIT = 3  # (units)\n", set()),
    # a code edit in a reached function or constant, in steps/ or in a module it imports
    ("motorloop/steps/stage.py", "min(x, LIMIT)", "max(x, LIMIT)", {"alpha"}),
    ("motorloop/steps/stage.py", "LIMIT = 3", "LIMIT = 4", {"alpha"}),
    ("motorloop/lib.py", "* SCALE", "* SCALE + 0", {"alpha"}),
    ("motorloop/lib.py", "SCALE = 2", "SCALE = 3", {"alpha"}),
    ("motorloop/util.py", "2 * x", "x + x", {"alpha"}),  # a submodule from-imported
    ("motorloop/steps/helpers.py", "return 0", "return 0.0", {"alpha"}),  # a relative import
    ("motorloop/deep/leaf.py", "return 1", "return 1.0", {"beta"}),  # motorloop.deep.leaf.f
    ("motorloop/dyn.py", "return 2", "return 2.0", {"gamma"}),  # getattr: all of dyn
    # the same in a function nothing reaches, even beside reached ones
    ("motorloop/lib.py", "return -x", "return 0 - x", set()),
    ("motorloop/util.py", "3 * x", "x * 3", set()),
    ("motorloop/steps/helpers.py", "return 1", "return 1.0", set()),
    ("motorloop/deep/leaf.py", "return 2", "return 2.0", set()),
    # another step of the same stage module, of another one
    ("motorloop/steps/stage.py", "leaf.f()", "leaf.f() + 0", {"beta"}),
    ("motorloop/steps/other.py", "return None", "return 0", {"delta"}),
    # run_step runs every step; the registry reaches only the step itself
    ("motorloop/steps/__init__.py", "SystemExit(1)", "SystemExit(2)", ALL),
    # a statement that runs on import, in a module imported by alpha only (in its function),
    # by what alpha and beta import (deep/__init__ runs for motorloop.deep.leaf), by
    # steps/__init__ (every step)
    ("motorloop/lib.py", "SCALE = 2\n", "SCALE = 2\nprint(SCALE)\n", {"alpha"}),
    ("motorloop/deep/__init__.py", "", "print('deep')\n", {"alpha", "beta"}),
    ("motorloop/steps/other.py", '__all__ = ["delta"]\n', '__all__ = ["delta"]\nprint()\n', ALL),
])
def test_a_code_edit_reruns_the_steps_that_reach_it(tmp_path, path, old, new, changed):
    root = _write(tmp_path)
    before = _versions(root)
    file = root / path
    text = file.read_text()
    assert old in text
    file.write_text(text.replace(old, new, 1))
    after = _versions(root)
    assert {step for step in before if after[step] != before[step]} == changed


def test_a_version_does_not_depend_on_where_the_code_lives(tmp_path):
    assert _versions(_write(tmp_path / "a")) == _versions(_write(tmp_path / "b"))


def test_an_unknown_step_is_a_key_error(tmp_path):
    with pytest.raises(KeyError):
        CodeIndex(_write(tmp_path)).version("epsilon")


def test_the_cache_parses_only_the_modules_edited_since(tmp_path, monkeypatch):
    root, cache = _write(tmp_path / "src"), tmp_path / "cache" / "summaries"
    index = CodeIndex(root, cache=cache)
    before = {step: index.version(step) for step in index.steps()}
    index.save()
    parsed = []
    summarise = code_version._summarise
    monkeypatch.setattr(code_version, "_summarise",
                        lambda source: parsed.append(source) or summarise(source))
    assert _versions(root, cache) == before
    assert parsed == []
    (root / "motorloop/util.py").write_text("def double(x):\n    return x + x\n")
    after = _versions(root, cache)
    assert parsed == [b"def double(x):\n    return x + x\n"]
    assert {step for step in before if after[step] != before[step]} == {"alpha"}
    cache.write_bytes(b"not a cache")
    assert _versions(root, cache) == after


# --- the real package, on a copy of src/ -------------------------------------------------------


@pytest.fixture(scope="module")
def src(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("src")
    shutil.copytree(ROOT / "src" / "motorloop", root / "motorloop",
                    ignore=shutil.ignore_patterns("__pycache__"))
    return root


def _reached_names(index: CodeIndex, step: str) -> set[tuple[str, str]]:
    """(module, name) of every name that a statement reached by ``step`` binds."""
    return {(module, name) for module, indices in index.reached(step).items()
            for i in indices for name in index.module(module).statements[i].binds}


def test_the_steps_are_those_motorloop_steps_registers(src):
    from motorloop.steps import STEPS

    assert CodeIndex(src).steps() == {name: step.__module__ for name, step in STEPS.items()}


def test_the_modules_the_old_lists_missed_are_reached(src):
    index = CodeIndex(src)
    assert ("motorloop.train.sac", "policy_from_checkpoint") in _reached_names(index, "ablate_musim")
    assert ("motorloop.train.musim_rollout", "kinematic_mse") in _reached_names(index,
                                                                                "analyse_delay")
    for n in range(3, 8):  # the old lists named analysis/pca.py but not what it imports
        reached = index.reached(f"plot_pretrain_fig{n}")
        assert "motorloop.analysis.pca" not in reached or "motorloop.validation" in reached
    assert "motorloop.analysis.pca" in index.reached("plot_pretrain_fig3")
    # and a step reaches only its own functions of its stage module
    assert "motorloop.pretrain.figures" not in index.reached("train_model")
    assert not {name for module, name in _reached_names(index, "train_model")
                if module == "motorloop.steps.pretrain" and name.startswith("plot_p1_")}
    # and a figure rule only the drawing function it calls, not the paper's other figures
    for n in range(3, 8):
        drawn = {name for module, name in _reached_names(index, f"plot_pretrain_fig{n}")
                 if module == "motorloop.pretrain.figures" and name.startswith("plot_fig")}
        assert drawn == {f"plot_fig{n}"}


def _statement_node(tree: ast.Module, lines: tuple[int, int]) -> ast.stmt:
    """The top-level statement of ``tree`` on ``lines`` (its decorators included)."""
    (node,) = [n for n in tree.body if (min([n.lineno, *(d.lineno for d in getattr(
        n, "decorator_list", ()))]), n.end_lineno) == lines]
    return node


def _insert(text: str, after: int, line: str) -> str:
    lines = text.splitlines(keepends=True)
    return "".join(lines[:after] + [line + "\n"] + lines[after:])


def _code_edit(text: str, statement) -> str:
    """``text`` with a line of code added to one statement: in a def or class, at the end of
    its body; after a statement that runs on import, another; after another definition, one
    that rebinds its names."""
    last = statement.lines[1]
    if statement.kind == SCOPE:
        body = _statement_node(ast.parse(text), statement.lines).body
        return _insert(text, last, " " * body[-1].col_offset + "_edited = 0")
    names = ", ".join(statement.binds)
    return _insert(text, last, "int()" if statement.kind == RUNS else f"{names} = {names}")


def _comment_edit(text: str) -> str:
    """``text`` with a comment after every top-level statement and in every def and class, and
    every triple-quoted docstring reworded."""
    tree = ast.parse(text)
    edits = []  # (kind, line, column): a comment to add after the line, a docstring to reword
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) \
                and body and isinstance(body[0], ast.Expr) \
                and isinstance(body[0].value, ast.Constant) and isinstance(body[0].value.value, str):
            edits.append(("docstring", body[0].lineno, body[0].col_offset))
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            edits.append(("comment", node.end_lineno, body[-1].col_offset))
    edits += [("comment", node.end_lineno, 0) for node in tree.body]
    lines = text.splitlines(keepends=True)
    for kind, line, col in sorted(edits, key=lambda e: (e[1], e[0] == "docstring"), reverse=True):
        if kind == "comment":
            lines.insert(line, " " * col + "# an edited comment\n")
        elif lines[line - 1][col:col + 3] == '"""':
            lines[line - 1] = lines[line - 1][:col + 3] + "Edited. " + lines[line - 1][col + 3:]
    return "".join(lines)


def _module_path(root: Path, module: str) -> Path:
    path = root.joinpath(*module.split("."))
    return path.with_suffix(".py") if path.with_suffix(".py").is_file() else path / "__init__.py"


def test_every_module_a_step_reaches_is_in_its_version(src, tmp_path):
    """A comment or docstring edit of every module changes no version; a line of code added to
    one statement changes exactly the versions of the steps that reach that statement, and the
    statements edited cover every (step, module it reaches) pair."""
    cache = tmp_path / "summaries"
    base = CodeIndex(src, cache=cache)
    steps = sorted(base.steps())
    before = {step: base.version(step) for step in steps}
    reached = {step: base.reached(step) for step in steps}
    base.save()
    modules = sorted({module for step in steps for module in reached[step]})
    assert len(modules) > 60  # the walk found the package
    texts = {module: _module_path(src, module).read_text() for module in modules}
    try:
        for module, text in texts.items():
            edited = _comment_edit(text)
            # a real edit: comments added, and the docstrings there are reworded
            assert "# an edited comment" in edited, module
            if '"""' in text:
                assert ast.dump(ast.parse(edited)) != ast.dump(ast.parse(text)), module
            _module_path(src, module).write_text(edited)
        assert _versions(src, cache) == before
    finally:
        for module, text in texts.items():
            _module_path(src, module).write_text(text)
    for module, text in texts.items():
        path, statements = _module_path(src, module), base.module(module).statements
        uncovered = {step for step in steps if module in reached[step]}
        try:
            while uncovered:
                # the statement that the most of the steps still to cover reach
                index = max((i for step in uncovered for i in reached[step][module]
                             if statements[i].kind != FUTURE),
                            key=lambda i: sum(i in reached[step][module] for step in uncovered))
                path.write_text(_code_edit(text, statements[index]))
                after = _versions(src, cache)
                changed = {step for step in steps if after[step] != before[step]}
                expected = {step for step in steps if index in reached[step].get(module, ())}
                assert changed == expected, f"{module}: {statements[index].lines}"
                uncovered -= expected
        finally:
            path.write_text(text)
