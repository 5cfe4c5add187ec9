"""motorloop.config: one-line schema errors that name the key path; Snakemake's defaults."""

import copy

import pytest
import yaml
from snakemake.utils import validate

from motorloop.config import ConfigError, check_config, load_schema
from tests.conftest import ROOT

SCHEMA_PATH = ROOT / "workflow/schemas/config.schema.yaml"

BLOCK = {
    "type": "object",
    "additionalProperties": False,
    "properties": {
        "training": {
            "type": "object", "additionalProperties": False, "default": {},
            "properties": {"lr": {"type": "number", "default": 0.001},
                           "sizes": {"type": "array", "items": {"type": "integer",
                                                                "minimum": 1}}}},
        "model": {"type": "object"},
        "tasks": {"type": "object"},
    },
}


def _error(config, schema=BLOCK, prefix=""):
    with pytest.raises(ConfigError) as info:
        check_config(config, schema, prefix)
    return str(info.value)


def test_an_unknown_key_names_its_block_the_closest_key_and_every_valid_one():
    message = _error({"p1": {"trainng": {}}}, {"type": "object",
                                               "properties": {"p1": BLOCK}})
    assert message == ("config p1: 'trainng' was unexpected (did you mean 'training'? "
                       "valid keys of p1: training, model, tasks)")


def test_unknown_keys_at_the_top_are_listed_together_without_a_guess():
    assert _error({"xyz": 1, "abc": 2}) == (
        "config: 'xyz', 'abc' were unexpected (valid keys of the config: training, model, "
        "tasks)")


def test_a_value_out_of_range_names_its_full_path_with_list_indices():
    message = _error({"training": {"sizes": [4, -3]}}, prefix="p1")
    assert message == "config p1.training.sizes[1]: -3 is less than the minimum of 1"


def test_a_whole_block_of_the_wrong_type_is_shortened_to_one_line():
    message = _error({"model": list(range(1000))})
    assert message.startswith("config model: [0, 1, 2, 3, 4, 5, ...] is not of type 'object'")
    assert len(message) < 100 and "\n" not in message


def test_defaults_fill_in_nested_blocks_only_when_asked():
    config = {}
    check_config(config, BLOCK)
    assert config == {}
    check_config(config, BLOCK, set_default=True)
    # the default {} of training is set first, then validated, which sets lr inside it
    assert config == {"training": {"lr": 0.001}}


def test_the_real_config_gets_exactly_the_defaults_snakemake_validate_gives():
    schema = load_schema(SCHEMA_PATH)
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    removed = []

    def drop_defaults(block, subschema, path):
        """Remove every optional key that has a default, so the check must put it back."""
        subschema = schema["$defs"][subschema["$ref"].split("/")[-1]] if "$ref" in subschema \
            else subschema
        for key, sub in subschema.get("properties", {}).items():
            if isinstance(block, dict) and key in block:
                if "default" in sub and key not in subschema.get("required", []):
                    removed.append(path + key)
                    del block[key]
                else:
                    drop_defaults(block[key], sub, f"{path}{key}.")

    drop_defaults(config, schema, "")
    assert len(removed) > 50  # nested defaults (preprocess.co.sqrt, ...) as well as top ones
    ours, snakemakes = copy.deepcopy(config), copy.deepcopy(config)
    check_config(ours, schema, set_default=True)
    validate(snakemakes, str(SCHEMA_PATH), set_default=True)
    assert ours == snakemakes != config


def test_the_real_schema_refuses_a_misspelt_top_level_key_in_one_line():
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    config["sedd"] = 1
    message = _error(config, load_schema(SCHEMA_PATH))
    assert message.startswith("config: 'sedd' was unexpected (did you mean 'seed'? valid keys "
                              "of the config: profile, seed, device, data, ")
    assert "\n" not in message
