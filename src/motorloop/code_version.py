"""Code versions of the workflow's steps, derived from the code each step runs.

Every rule runs the step named like it (:mod:`motorloop.steps`) and carries the step's code
version as a param, so that Snakemake reruns a rule when, and only when, the code it runs
changes. The version is a hash of the normalised source (the AST: no comments, no docstrings,
no line numbers) of every top-level statement of :mod:`motorloop` that the step reaches: its own
function, :func:`motorloop.steps.run_step` that calls it, and what those reach in turn. The
reach is read from the source (nothing is imported), and what a statement reaches is what
Python would run:

- a name it uses: the statements of its module that bind that name, or, for an imported name,
  what binds it in the module it comes from (or the submodule of that name);
- ``m.f`` on a module ``m``: what binds ``f`` in ``m``; a module used any other way (passed on,
  ``getattr(m, name)``) reaches the whole module;
- importing a module (at the top of a reached module, or inside a reached function) runs its
  package's ``__init__`` and its own top level: the statements there that are not definitions
  (calls, ``if`` blocks) are reached, and its top-level imports import in turn. A definition
  (``def``, ``class``, an assignment to a name, an import) counts only when its name is reached;
  a module's ``from __future__`` imports count with any statement of it.

So a comment or docstring edit changes no version, an edit of one figure function changes the
versions of the steps that draw with it, and an edit of anything a step reaches changes that
step's. Names are matched without scopes: a local variable named like a module-level name
reaches that name too, which errs towards rerunning. Not seen: files the code reads (the MJCF
models of :mod:`motorloop.envs`), other packages (the environment pins them), modules imported
by a computed name (``importlib.import_module``, which motorloop does not use). Another Python
minor version may give every step another version: the AST is Python's.
"""

from __future__ import annotations

import ast
import hashlib
import marshal
import os
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import NamedTuple

PACKAGE = "motorloop"
# How motorloop.steps finds a rule's step: run_step looks the rule's name up in STEPS, built from
# the ``__all__`` of the stage modules in STAGES. A step's version follows that dispatch to its
# own function only, so STAGES is hashed but not followed into every stage module.
STEPS_PACKAGE = "motorloop.steps"
RUNNER = "run_step"
STAGES = "STAGES"
# Bump when what a summary holds changes: cached summaries of another format are not read.
_FORMAT = b"1"
_SCOPES = (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)

# what a top-level statement is: a def or class (its imports bind names of its own), another
# definition (an assignment to names, an import), a statement that runs on import, a
# ``from __future__`` import
SCOPE, DEFINITION, RUNS, FUTURE = "scope", "definition", "runs", "future"


class _Import(NamedTuple):
    """An import statement: ``module`` None for ``import a.b``, else ``from module import``."""

    module: str | None
    level: int
    names: tuple[tuple[str, str | None], ...]  # (name, asname)


class _Statement(NamedTuple):
    """What the reach needs of one top-level statement."""

    lines: tuple[int, int]  # first (its decorators included) and last line
    kind: str
    binds: tuple[str, ...]  # the module-level names it binds (a def also its ``global`` ones)
    uses: tuple[tuple[str, tuple[str, ...]], ...]  # each name with the attributes read from it
    imports: tuple[_Import, ...]  # the imports in it
    elements: tuple[str, ...] | None  # a literal tuple or list of names or strings it assigns
    digest: bytes  # of its normalised AST


def _summarise(source: bytes) -> tuple[_Statement, ...]:
    """The top-level statements of a module's source, docstrings dropped."""
    body = ast.parse(source).body
    return tuple(_statement(node) for node in (body[1:] if _docstring(body) else body))


def _docstring(body: list[ast.stmt]) -> bool:
    first = body[0] if body else None
    return isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) \
        and isinstance(first.value.value, str)


def _statement(node: ast.stmt) -> _Statement:
    uses, imports, binds = set(), [], set()
    _collect(node, uses, imports, binds)
    if isinstance(node, _SCOPES):
        kind = SCOPE
        binds.add(node.name)
    elif isinstance(node, ast.ImportFrom) and node.module == "__future__":
        kind = FUTURE
    else:
        binds |= _bound(node)
        kind = DEFINITION if isinstance(node, (ast.Import, ast.ImportFrom)) or _assigns_names(
            node) else RUNS
    value = getattr(node, "value", None)
    elements = None
    if isinstance(value, (ast.Tuple, ast.List)):
        if all(isinstance(e, ast.Name) for e in value.elts):
            elements = tuple(e.id for e in value.elts)
        elif all(isinstance(e, ast.Constant) and isinstance(e.value, str) for e in value.elts):
            elements = tuple(e.value for e in value.elts)
    first = min([node.lineno, *(d.lineno for d in getattr(node, "decorator_list", ()))])
    return _Statement((first, node.end_lineno), kind, tuple(sorted(binds)), tuple(sorted(uses)),
                      tuple(imports), elements, hashlib.sha256(ast.dump(node).encode()).digest())


def _assigns_names(node: ast.stmt) -> bool:
    """Whether ``node`` is an assignment to names only (``x = ...``, ``a, b = ...``)."""
    if not isinstance(node, (ast.Assign, ast.AnnAssign, ast.AugAssign)):
        return False
    targets = node.targets if isinstance(node, ast.Assign) else [node.target]
    return all(isinstance(t, ast.Name) or (isinstance(t, (ast.Tuple, ast.List)) and all(
        isinstance(e, ast.Name) for e in t.elts)) for t in targets)


def _collect(node: ast.AST, uses: set, imports: list, globals_: set) -> None:
    """Into ``uses``, the names under ``node``, each with the chain of attributes read from it;
    into ``imports`` its imports; into ``globals_`` the names it declares ``global``. Drops the
    docstrings of the defs and classes under it (a body that was one behaves as ``pass``)."""
    if isinstance(node, ast.Attribute):
        chain, head = [], node
        while isinstance(head, ast.Attribute):
            chain.append(head.attr)
            head = head.value
        if isinstance(head, ast.Name):
            uses.add((head.id, tuple(reversed(chain))))
        else:
            _collect(head, uses, imports, globals_)
        return
    if isinstance(node, ast.Name):
        uses.add((node.id, ()))
        return
    if isinstance(node, _SCOPES) and _docstring(node.body):
        node.body = node.body[1:] or [ast.Pass()]
    elif isinstance(node, ast.Import):
        imports.append(_Import(None, 0, tuple((a.name, a.asname) for a in node.names)))
    elif isinstance(node, ast.ImportFrom):
        imports.append(_Import(node.module or "", node.level,
                               tuple((a.name, a.asname) for a in node.names)))
    elif isinstance(node, ast.Global):
        globals_.update(node.names)
    for child in ast.iter_child_nodes(node):
        _collect(child, uses, imports, globals_)


def _bound(node: ast.stmt) -> set[str]:
    """The names a top-level statement that is no def or class binds (in its blocks too)."""
    names, todo = set(), [node]
    while todo:
        sub = todo.pop()
        if isinstance(sub, (*_SCOPES, ast.Lambda)):
            names.update([sub.name] if hasattr(sub, "name") else [])
            continue
        if isinstance(sub, ast.Name) and isinstance(sub.ctx, ast.Store):
            names.add(sub.id)
        elif isinstance(sub, (ast.Import, ast.ImportFrom)):
            names.update(a.asname or a.name.split(".")[0] for a in sub.names)
        todo.extend(ast.iter_child_nodes(sub))
    return names


class _Module:
    """A parsed module: its statements, which bind each name, and what its imports import."""

    def __init__(self, name: str, is_package: bool, statements: tuple[_Statement, ...]):
        self.name = name
        self.is_package = is_package
        self.statements = statements
        binders: dict[str, list[int]] = {}
        for index, statement in enumerate(statements):
            for bound in statement.binds:
                binders.setdefault(bound, []).append(index)
        self.binders = {name: tuple(indices) for name, indices in binders.items()}
        self.future = tuple(i for i, s in enumerate(statements) if s.kind == FUTURE)
        self.targets: dict[int, list[tuple[str, tuple, list[str]]]] = {}
        self.imported: set[str] | None = None


class CodeIndex:
    """The motorloop modules under one source root, read on demand, and the steps' versions.

    Parameters
    ----------
    root : path
        The folder that holds the ``motorloop`` package (the repository's ``src``).
    cache : path, optional
        A file that keeps each module's summary by the hash of its source, so that a later
        index parses only the modules edited since (best effort: an unwritable or unreadable
        file is a cache miss).
    """

    def __init__(self, root: str | Path, cache: str | Path | None = None):
        self.root = Path(root)
        self.cache = Path(cache) if cache else None
        self._modules: dict[str, _Module | None] = {}
        self._versions: dict[str, str] = {}
        self._steps: dict[str, str] | None = None
        self._runner: _Reach | None = None
        self._summaries: dict[bytes, tuple] = {}
        self._summarised = False
        self._used: set[bytes] = set()
        if self.cache is not None:
            try:
                summaries = marshal.loads(self.cache.read_bytes())
            except (OSError, EOFError, ValueError, TypeError):
                summaries = None
            self._summaries = summaries if isinstance(summaries, dict) else {}

    def module(self, name: str) -> _Module | None:
        """The parsed module ``name``, or None if it is not a motorloop module under the root."""
        if name not in self._modules:
            self._modules[name] = self._read(name)
        return self._modules[name]

    def _read(self, name: str) -> _Module | None:
        if name != PACKAGE and not name.startswith(PACKAGE + "."):
            return None
        base = self.root.joinpath(*name.split("."))
        for path, is_package in ((base.with_suffix(".py"), False), (base / "__init__.py", True)):
            if path.is_file():
                source = path.read_bytes()
                key = hashlib.sha256(_FORMAT + sys.version.encode() + source).digest()
                if key not in self._summaries:
                    # plain tuples, which marshal writes
                    self._summaries[key] = tuple(
                        (*s[:4], tuple(map(tuple, s.imports)), *s[5:]) for s in _summarise(source))
                    self._summarised = True
                self._used.add(key)
                statements = tuple(_Statement(*s[:4], tuple(_Import(*i) for i in s[4]), *s[5:])
                                   for s in self._summaries[key])
                return _Module(name, is_package, statements)
        return None

    def save(self) -> None:
        """Write the summaries of the modules read so far to the cache, if any was new."""
        if self.cache is None or not self._summarised:
            return
        # only the summaries of the sources read now: those of edited-away sources go
        keep = {key: self._summaries[key] for key in self._used}
        temporary = self.cache.with_name(f"{self.cache.name}.{os.getpid()}.tmp")
        try:
            self.cache.parent.mkdir(parents=True, exist_ok=True)
            temporary.write_bytes(marshal.dumps(keep))
            # atomic: rules parsed at once (cluster jobs) read either file whole
            os.replace(temporary, self.cache)
        except OSError:
            temporary.unlink(missing_ok=True)

    def steps(self) -> dict[str, str]:
        """Each step's name and the stage module that defines it, read as
        :mod:`motorloop.steps` builds :data:`~motorloop.steps.STEPS`: the ``__all__`` of each
        module in its ``STAGES``."""
        if self._steps is None:
            package = self.module(STEPS_PACKAGE)
            steps = {}
            for name in self._elements(package, STAGES):
                stage = self._stage(package, name)
                steps.update(dict.fromkeys(self._elements(stage, "__all__"), stage.name))
            self._steps = steps
        return self._steps

    def _elements(self, module: _Module | None, name: str) -> tuple[str, ...]:
        """The names or strings of the literal tuple or list that ``module`` binds ``name`` to."""
        indices = module.binders.get(name, ()) if module else ()
        elements = module.statements[indices[0]].elements if len(indices) == 1 else None
        if elements is None:
            where = module.name if module else f"{STEPS_PACKAGE} under {self.root}"
            raise ValueError(f"{where}: {name} must be bound once, to a literal tuple or list")
        return elements

    def _stage(self, package: _Module, name: str) -> _Module:
        """The stage module that ``package`` imports as ``name``."""
        for index in package.binders.get(name, ()):
            for bound, target, _ in _targets(self, package, index):
                if bound == name and target[0] == "attr":
                    stage = self.module(f"{target[1]}.{target[2]}")
                    if stage is not None:
                        return stage
        raise ValueError(f"{STEPS_PACKAGE}.{STAGES}: {name} is no imported module")

    def reached(self, step: str) -> dict[str, tuple[int, ...]]:
        """The top-level statements that ``step`` reaches: per module, their indices among the
        module's statements (its docstring not counted).

        Raises
        ------
        KeyError
            If no stage module of :mod:`motorloop.steps` lists ``step``.
        """
        stage = self.steps()[step]
        if self._runner is None:
            self._runner = _Reach(self, opaque={(STEPS_PACKAGE, STAGES)})
            self._runner.run([("name", STEPS_PACKAGE, RUNNER, ())])
        # what run_step reaches is every step's; walk on from there (a fact reaches the same
        # wherever it is met)
        return self._runner.copy().run([("name", stage, step, ())])

    def version(self, step: str) -> str:
        """The code version of ``step``: 16 hex digits of a hash of what it reaches."""
        if step not in self._versions:
            digest = hashlib.sha256()
            for name, indices in sorted(self.reached(step).items()):
                digest.update(name.encode() + b"\n")
                statements = self.module(name).statements
                for index in indices:
                    digest.update(statements[index].digest)
            self._versions[step] = digest.hexdigest()[:16]
        return self._versions[step]


class _Reach:
    """One walk over what some roots reach: a work list of facts still to follow.

    A fact is ``("statement", module, index)``, ``("name", module, name, chain)`` (a
    module-level name, with the attributes read from it), ``("attr", module, name, chain)``
    (an attribute of a module object), ``("whole", module)`` or ``("load", module)`` (its
    import). A statement that binds one of the ``opaque`` (module, name) pairs counts, but what
    it uses is not followed.
    """

    def __init__(self, index: CodeIndex, opaque: set[tuple[str, str]]):
        self.index = index
        self.opaque = opaque
        self.seen: set[tuple] = set()
        self.statements: dict[str, set[int]] = {}
        self.todo: list[tuple] = []

    def copy(self) -> _Reach:
        other = _Reach(self.index, self.opaque)
        other.seen = set(self.seen)
        other.statements = {name: set(indices) for name, indices in self.statements.items()}
        return other

    def run(self, roots: Iterable[tuple]) -> dict[str, tuple[int, ...]]:
        """Follow ``roots`` to everything they reach; the statements reached, per module."""
        handlers = {"statement": self._statement, "name": self._name, "attr": self._attr,
                    "whole": self._whole, "load": self._load}
        self.todo.extend(roots)
        while self.todo:
            fact = self.todo.pop()
            if fact not in self.seen:
                self.seen.add(fact)
                handlers[fact[0]](*fact[1:])
        return {name: tuple(sorted(indices)) for name, indices in self.statements.items()}

    def _statement(self, module_name: str, index: int) -> None:
        module = self.index.module(module_name)
        statement = module.statements[index]
        self.statements.setdefault(module_name, set()).update((index, *module.future))
        self.todo.append(("load", module_name))
        if any((module_name, name) in self.opaque for name in statement.binds):
            return
        # the imports of a def or class bind names of its own; a module-level statement's
        # bind module-level names, which the "name" facts below find through it again
        local: dict[str, list[tuple]] = {}
        for bound, target, loads in _targets(self.index, module, index):
            self.todo.extend(("load", name) for name in loads)
            if statement.kind == SCOPE:
                local.setdefault(bound, []).append(target)
        for name, chain in statement.uses:
            # a name both imported in a function and module-level is followed both ways: names
            # are matched without scopes
            self.todo.extend(_follow(target, chain) for target in local.get(name, ()))
            if name in module.binders:  # not a builtin, nor a local variable only
                # the attributes matter only on a module of the package
                chain = chain if name in _imported(self.index, module) else ()
                self.todo.append(("name", module_name, name, chain))

    def _name(self, module_name: str, name: str, chain: tuple[str, ...]) -> None:
        """The statements binding ``name`` in the module, and what they import as ``name``."""
        module = self.index.module(module_name)
        for index in module.binders.get(name, ()):
            self.todo.append(("statement", module_name, index))
            if module.statements[index].kind != SCOPE:
                self.todo.extend(_follow(target, chain)
                                 for bound, target, _ in _targets(self.index, module, index)
                                 if bound == name)

    def _attr(self, module_name: str, name: str, chain: tuple[str, ...]) -> None:
        """Attribute ``name`` of a module: the submodule of that name (importing a submodule
        sets it as an attribute) and what binds the name in the module."""
        if self.index.module(module_name) is None:
            return
        self.todo.append(("load", module_name))
        submodule = f"{module_name}.{name}"
        if self.index.module(submodule) is not None:
            self.todo.append(_follow(("module", submodule), chain))
        self.todo.append(("name", module_name, name, chain))

    def _whole(self, module_name: str) -> None:
        module = self.index.module(module_name)
        if module is not None:
            self.todo.append(("load", module_name))
            self.todo.extend(("name", module_name, name, ()) for name in module.binders)

    def _load(self, module_name: str) -> None:
        """Importing a module: its package's import, then its own top level."""
        module = self.index.module(module_name)
        if module is None:
            return
        parent = module_name.rpartition(".")[0]
        if parent:
            self.todo.append(("load", parent))
        for index, statement in enumerate(module.statements):
            if statement.kind == RUNS:
                self.todo.append(("statement", module_name, index))
            if statement.kind != SCOPE:
                self.todo.extend(("load", name) for _, _, loads in
                                 _targets(self.index, module, index) for name in loads)


def _follow(target: tuple, chain: tuple[str, ...]) -> tuple:
    """The fact that reading the attributes ``chain`` from an import's ``target`` is."""
    if target[0] == "module":
        return ("attr", target[1], chain[0], chain[1:]) if chain else ("whole", target[1])
    return ("attr", target[1], target[2], chain)


def _imported(index: CodeIndex, module: _Module) -> set[str]:
    """The module-level names that ``module`` binds by importing from the package."""
    if module.imported is None:
        module.imported = {bound for i, s in enumerate(module.statements) if s.kind != SCOPE
                           for bound, _, _ in _targets(index, module, i)}
    return module.imported


def _targets(index: CodeIndex, module: _Module, statement: int) -> list[tuple[str, tuple, list]]:
    """Per motorloop name that the imports in a statement bind: the name, its target
    (``("module", name)`` or ``("attr", module, name)``) and the modules importing it runs."""
    if statement not in module.targets:
        module.targets[statement] = [
            target for node in module.statements[statement].imports
            for target in _import_targets(index, module, node)]
    return module.targets[statement]


def _import_targets(index: CodeIndex, module: _Module, node: _Import):
    if node.module is None:
        for name, asname in node.names:
            parts = name.split(".")
            if parts[0] == PACKAGE:
                loads = [".".join(parts[:i]) for i in range(1, len(parts) + 1)]
                # ``import motorloop.a.b`` binds ``motorloop``; ``... as m`` binds the module
                yield (asname, ("module", name), loads) if asname else (
                    PACKAGE, ("module", PACKAGE), loads)
        return
    source = node.module
    if node.level:
        package = module.name if module.is_package else module.name.rpartition(".")[0]
        base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
        source = f"{base}.{source}" if source else base
    if source != PACKAGE and not source.startswith(PACKAGE + "."):
        return
    for name, asname in node.names:
        submodule = f"{source}.{name}"
        loads = [source, submodule] if index.module(submodule) is not None else [source]
        yield asname or name, ("attr", source, name), loads
