"""The workflow config checked against its JSON schema, with one short line per error.

Snakemake's ``validate`` fills the schema's defaults the same way, but on an error it prints the
whole schema and the whole config (about 4 000 lines for an unknown top-level key) after the one
line that matters. :func:`check_config` keeps its semantics (Draft 2020-12, a property's
``default`` set before that property is validated, so nested defaults fill in too) and raises a
:class:`ConfigError` that names the key path, the problem and, for an unknown key, the keys that
block accepts.
"""

from __future__ import annotations

import difflib
import reprlib
from collections.abc import Mapping
from pathlib import Path

import jsonschema
import yaml

__all__ = ["ConfigError", "check_config", "load_schema"]

# an instance longer than this is shortened in a message (a whole block given the wrong type)
_MAX_REPR = 80


class ConfigError(ValueError):
    """A config value the schema refuses; the message is one line: ``config <path>: <problem>``."""


def load_schema(path: str | Path) -> dict:
    """The schema at ``path`` (YAML or JSON)."""
    return yaml.safe_load(Path(path).read_text())


def _with_defaults(validator_class):
    """``validator_class`` whose ``properties`` keyword first sets each missing property that has
    a ``default`` (the jsonschema FAQ's recipe, which Snakemake's ``validate`` uses)."""
    validate_properties = validator_class.VALIDATORS["properties"]

    def set_defaults(validator, properties, instance, schema):
        if validator.is_type(instance, "object"):
            for name, subschema in properties.items():
                if isinstance(subschema, Mapping) and "default" in subschema:
                    instance.setdefault(name, subschema["default"])
        yield from validate_properties(validator, properties, instance, schema)

    return jsonschema.validators.extend(validator_class, {"properties": set_defaults})


def _path(prefix: str, error: jsonschema.ValidationError) -> str:
    path = prefix
    for part in error.absolute_path:
        path += f"[{part}]" if isinstance(part, int) else (f".{part}" if path else str(part))
    return path


def _unknown_keys(path: str, error: jsonschema.ValidationError) -> str:
    """``'<key>' was unexpected (did you mean ...? valid keys: ...)`` for an unknown key."""
    valid = list(error.schema.get("properties", {}))
    unknown = [key for key in error.instance if key not in valid]
    quoted = ", ".join(repr(key) for key in unknown)
    problem = f"{quoted} {'was' if len(unknown) == 1 else 'were'} unexpected"
    close = difflib.get_close_matches(str(unknown[0]), valid, n=1)
    hint = f"did you mean {close[0]!r}? " if close else ""
    return f"{problem} ({hint}valid keys of {path or 'the config'}: {', '.join(valid)})"


def _message(prefix: str, error: jsonschema.ValidationError) -> str:
    path = _path(prefix, error)
    if error.validator == "additionalProperties":
        problem = _unknown_keys(path, error)
    else:
        # jsonschema puts the refused value's repr first; a whole block would fill the screen
        full = repr(error.instance)
        problem = error.message
        if len(full) > _MAX_REPR:
            problem = problem.replace(full, reprlib.repr(error.instance))
    return f"config {path}: {problem}" if path else f"config: {problem}"


def check_config(config: dict, schema: Mapping, prefix: str = "", *,
                 set_default: bool = False) -> None:
    """Check ``config`` against ``schema``; with ``set_default``, fill the schema's defaults in.

    Parameters
    ----------
    config : dict
        The config, or one block of it; changed in place when ``set_default`` is true.
    schema : mapping
        A JSON schema (its ``$schema`` picks the draft; Draft 2020-12 when it has none).
    prefix : str, default ""
        The key path of ``config`` within the whole config (e.g. ``"musim.controllers.x.env"``),
        so that a message names the full path.
    set_default : bool, default False
        Set every missing property that has a ``default`` in the schema, as Snakemake's
        ``validate(..., set_default=True)`` does.

    Raises
    ------
    ConfigError
        For the error jsonschema ranks most relevant (``best_match``), as one line
        ``config <path>: <problem>``; an unknown key lists the valid keys of its block.
    """
    cls = jsonschema.validators.validator_for(schema, default=jsonschema.Draft202012Validator)
    validator = (_with_defaults(cls) if set_default else cls)(schema)
    error = jsonschema.exceptions.best_match(validator.iter_errors(config))
    if error is not None:
        raise ConfigError(_message(prefix, error))
