"""The config schema documents config.yaml and agrees with it.

Every leaf of workflow/schemas/config.schema.yaml says what it is; every default it gives is the
value config.yaml has there; schema and config.yaml have the same leaves; and config.yaml, alone
and with each overlay in profiles/ merged over it, passes the schema as the workflow checks it.

A leaf is a property whose schema (after its ``$ref``) has no ``properties`` of its own: a value,
a list, or an open map such as ``data.nwb`` (session name -> file) whose keys are the user's.
"""

import copy

import jsonschema
import pytest
import yaml
from snakemake.utils import update_config

from motorloop.config import check_config, load_schema
from tests.conftest import ROOT

SCHEMA = load_schema(ROOT / "workflow/schemas/config.schema.yaml")
CONFIG = yaml.safe_load((ROOT / "config.yaml").read_text())
PROFILES = ("tiny", "paper", "myoarm", "myoelbow")

# Optional keys that config.yaml leaves out on purpose: each one, when set, replaces the
# musim.sac value of the same name for the reaching run only (common.smk merges musim.sac with
# musim.reaching.sac). Writing them into config.yaml would pin them, so that an overlay changing
# musim.sac (profiles/paper.yaml: batch_episodes) would no longer reach the reaching run.
OPTIONAL = {("musim", "reaching", "sac", key) for key in (
    "n_envs", "updates_per_round", "batch_episodes", "buffer_episodes", "seed",
    "checkpoint_every", "log_every")}
# Optional keys of musim.env that fit the environment to another body (MuSimConfig's defaults
# apply when they are absent). config.yaml leaves them out and the schema gives them no default
# on purpose: a filled-in default would add them to the env block, which the committed
# controllers' metadata (workflow/checkpoints/musim) must match key for key.
OPTIONAL_ENV = {("musim", "env", key) for key in (
    "hand", "locked_joints", "axes", "centre", "workspace_samples", "workspace_seed",
    "kinematics_dt_ms", "timestep_ms", "max_episode_steps")}

MISSING = object()


def _dotted(path):
    return ".".join(path) or "<root>"


def _resolved(node):
    """``node`` with its ``$ref`` (into ``$defs``) replaced by the definition; the keywords
    beside the ``$ref`` (description, default) win over the definition's."""
    if "$ref" not in node:
        return node
    name = node["$ref"].removeprefix("#/$defs/")
    assert name in SCHEMA["$defs"], f"{node['$ref']}: not a definition of the schema"
    return {**_resolved(SCHEMA["$defs"][name]), **{k: v for k, v in node.items() if k != "$ref"}}


def _is_leaf(node):
    return "properties" not in _resolved(node)


def _config_shaped(node=SCHEMA, path=()):
    """(path, property schema) of every property reachable through ``properties`` only: the key
    paths a config can have."""
    for key, sub in _resolved(node).get("properties", {}).items():
        yield path + (key,), sub
        if not _is_leaf(sub):
            yield from _config_shaped(sub, path + (key,))


def _every_property(node=SCHEMA, path=()):
    """(path, property schema) of every property anywhere in the schema: also those of the
    entries of open maps (``*``), of list items (``[]``) and of the definitions."""
    node = _resolved(node)
    for key, sub in node.get("properties", {}).items():
        yield path + (key,), sub
        yield from _every_property(sub, path + (key,))
    if isinstance(node.get("additionalProperties"), dict):
        yield from _every_property(node["additionalProperties"], path + ("*",))
    if isinstance(node.get("items"), dict):
        yield from _every_property(node["items"], path + ("[]",))


def _every_property_with_defs():
    yield from _every_property()
    for name, definition in SCHEMA["$defs"].items():
        yield from _every_property(definition, ("$defs", name))


SCHEMA_PATHS = dict(_config_shaped())
SCHEMA_LEAVES = {path for path, sub in SCHEMA_PATHS.items() if _is_leaf(sub)}


def _lookup(config, path):
    for key in path:
        if not isinstance(config, dict) or key not in config:
            return MISSING
        config = config[key]
    return config


def _config_leaves(config, path=()):
    """Key paths of config's leaves: where the schema has no ``properties`` to descend into (an
    open map is one leaf), or where the config has no mapping; a key the schema lacks is a leaf
    too (and then no schema path)."""
    for key, value in config.items():
        here = path + (key,)
        sub = SCHEMA_PATHS.get(here)
        if sub is not None and not _is_leaf(sub) and isinstance(value, dict):
            yield from _config_leaves(value, here)
        else:
            yield here


def _merged(profile):
    config = copy.deepcopy(CONFIG)
    update_config(config, yaml.safe_load((ROOT / "profiles" / f"{profile}.yaml").read_text()))
    return config


def test_the_schema_is_a_valid_draft_2020_12_schema():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)
    assert SCHEMA["$schema"] == "https://json-schema.org/draft/2020-12/schema"


# the JSON-Schema keywords the schema uses; anything else beside them is a slip, typically an
# unquoted comma in a flow mapping (`description: a, b`), which YAML reads as a further key
KEYWORDS = {
    "$schema", "$defs", "$ref", "title", "description", "default", "type", "enum", "const",
    "properties", "additionalProperties", "required", "minProperties", "propertyNames", "items",
    "prefixItems", "minItems", "maxItems", "uniqueItems", "minimum", "maximum",
    "exclusiveMinimum", "exclusiveMaximum", "multipleOf", "minLength", "pattern", "oneOf", "not",
}


def _unknown_keywords(node, path=()):
    if not isinstance(node, dict):
        return
    for key, value in node.items():
        if key not in KEYWORDS:
            yield _dotted(path + (str(key),))
        elif key in ("properties", "$defs"):
            for name, sub in value.items():
                yield from _unknown_keywords(sub, path + (name,))
        elif key in ("oneOf", "prefixItems"):
            for i, sub in enumerate(value):
                yield from _unknown_keywords(sub, path + (f"{key}[{i}]",))
        elif key in ("items", "additionalProperties", "propertyNames", "not"):
            yield from _unknown_keywords(value, path + (key,))


def test_the_schema_uses_no_unknown_keyword():
    unknown = list(_unknown_keywords(SCHEMA))
    assert not unknown, f"not JSON-Schema keywords (an unquoted comma?): {unknown}"


def test_every_leaf_says_in_one_line_what_it_is():
    leaves = [(path, sub) for path, sub in _every_property_with_defs() if _is_leaf(sub)]
    assert len(leaves) > 400  # the walk reaches the definitions and the entries of maps too
    bad = [_dotted(path) for path, sub in leaves
           if not isinstance(sub.get("description"), str) or not sub["description"].strip()
           or "\n" in sub["description"].strip()]
    assert not bad, f"leaves without a one-line description: {', '.join(bad)}"


def test_every_default_is_the_value_config_yaml_has_there():
    checked, wrong = 0, []
    for path, sub in SCHEMA_PATHS.items():
        node = _resolved(sub)
        if "default" not in node:
            continue
        value = _lookup(CONFIG, path)
        assert value is not MISSING, f"{_dotted(path)}: a default for a key config.yaml lacks"
        default = copy.deepcopy(node["default"])
        if not _is_leaf(sub):
            # a block's default is filled by its properties' defaults before it is used
            check_config(default, {"$defs": SCHEMA["$defs"], **node}, _dotted(path),
                         set_default=True)
        checked += 1
        if default != value:
            wrong.append(f"{_dotted(path)}: default {node['default']!r}, config.yaml {value!r}")
    assert checked > 100  # defaults inside definitions count once per place that uses them
    assert not wrong, "\n".join(wrong)


def test_schema_and_config_yaml_have_the_same_leaves():
    config_leaves = set(_config_leaves(CONFIG))
    not_in_schema = sorted(_dotted(p) for p in config_leaves - SCHEMA_LEAVES)
    assert not not_in_schema, f"config.yaml keys the schema does not describe: {not_in_schema}"
    not_in_config = sorted(_dotted(p) for p in SCHEMA_LEAVES - config_leaves - OPTIONAL
                           - OPTIONAL_ENV)
    assert not not_in_config, f"schema keys missing from config.yaml: {not_in_config}"


def test_the_optional_keys_are_schema_leaves_config_yaml_leaves_out_and_have_no_default():
    for path in OPTIONAL:
        assert path in SCHEMA_LEAVES, _dotted(path)
        assert _lookup(CONFIG, path) is MISSING, _dotted(path)
        assert "default" not in _resolved(SCHEMA_PATHS[path]), _dotted(path)
        assert "musim.sac" in SCHEMA_PATHS[path]["description"], _dotted(path)


def test_the_optional_env_keys_have_no_default_and_say_what_absent_means():
    for path in OPTIONAL_ENV:
        assert path in SCHEMA_LEAVES, _dotted(path)
        assert _lookup(CONFIG, path) is MISSING, _dotted(path)
        node = _resolved(SCHEMA_PATHS[path])
        assert "default" not in node, _dotted(path)
        assert "absent" in node["description"], _dotted(path)


def _added(filled, original, path=()):
    """Key paths that ``filled`` has and ``original`` lacks (or has with another value)."""
    for key, value in filled.items():
        here = path + (key,)
        if key not in original:
            yield here
        elif isinstance(value, dict) and isinstance(original[key], dict):
            yield from _added(value, original[key], here)
        elif value != original[key]:
            yield here


def test_config_yaml_passes_the_schema_and_its_defaults_add_only_entries_of_open_maps():
    config = copy.deepcopy(CONFIG)
    check_config(config, SCHEMA, set_default=True)
    # every key with a default is in config.yaml already; what the check adds lies inside the
    # entries of open maps (musim.controllers.<name>.nusim), which are no config.yaml paths
    added = list(_added(config, CONFIG))
    outside = [_dotted(p) for p in added
               if not any(p[:n] in SCHEMA_LEAVES for n in range(1, len(p)))]
    assert not outside, f"defaults the check adds to config.yaml: {outside}"


@pytest.mark.parametrize("profile", PROFILES)
def test_each_profile_merged_over_config_yaml_passes_the_schema(profile):
    config = _merged(profile)
    assert config["profile"] == profile
    check_config(config, SCHEMA, set_default=True)


@pytest.mark.parametrize("profile", PROFILES)
def test_each_profile_names_only_keys_of_the_schema(profile):
    overlay = yaml.safe_load((ROOT / "profiles" / f"{profile}.yaml").read_text())
    unknown = sorted(_dotted(p) for p in _config_leaves(overlay) if p not in SCHEMA_LEAVES)
    assert not unknown, f"profiles/{profile}.yaml: keys that are no schema leaves: {unknown}"
