"""The Slurm profile renders as Snakemake renders it (YTE) and names only rules that exist.

Snakemake ignores a `set-resources` entry for a rule it does not have without a message, so a
renamed rule would silently lose its memory and wall time on a cluster; this test catches it.
The run on a real Slurm is `bench/slurm_proof.sh` (not part of CI).
"""

import ast
import re
from pathlib import Path

import pytest
import yte

ROOT = Path(__file__).resolve().parents[2]
PROFILE = ROOT / "workflow" / "profiles" / "slurm" / "config.yaml"


def _rules() -> set[str]:
    names = set()
    for path in [ROOT / "Snakefile", *sorted((ROOT / "workflow" / "rules").glob("*.smk"))]:
        names |= set(re.findall(r"^rule (\w+):", path.read_text(), flags=re.MULTILINE))
    return names


def _device_rules() -> set[str]:
    """The rules that run a model on the config's ``device`` (a ``device`` param)."""
    names = set()
    for path in [ROOT / "Snakefile", *sorted((ROOT / "workflow" / "rules").glob("*.smk"))]:
        for block in re.split(r"^(?=rule \w+:)", path.read_text(), flags=re.MULTILINE):
            rule = re.match(r"rule (\w+):", block)
            if rule and re.search(r"^\s+device=config\[\"device\"\]", block, re.MULTILINE):
                names.add(rule.group(1))
    return names


def _render(monkeypatch, **env) -> dict:
    for name in ("PARTITION", "ACCOUNT", "GPUS", "GPU_PARTITION"):
        monkeypatch.delenv(f"MOTORLOOP_SLURM_{name}", raising=False)
    for name, value in env.items():
        monkeypatch.setenv(f"MOTORLOOP_SLURM_{name}", value)
    with open(PROFILE) as handle:
        return yte.process_yaml(handle, require_use_yte=True)


def test_every_rule_with_resources_exists(monkeypatch):
    profile = _render(monkeypatch)
    assert profile["executor"] == "slurm"
    unknown = set(profile["set-resources"]) - _rules()
    assert not unknown, f"{PROFILE}: set-resources names no rule: {sorted(unknown)}"
    assert "train_group" in profile["set-resources"]


def test_site_settings_come_from_the_environment(monkeypatch):
    plain = _render(monkeypatch)
    assert "slurm_partition" not in plain["default-resources"]
    assert "slurm_account" not in plain["default-resources"]
    assert all("gpu" not in plain["set-resources"][rule] for rule in _device_rules())

    # Snakemake evaluates a resource value as a Python expression, so names must be quoted
    # strings: an unquoted partition called "all" would become Python's all()
    site = _render(monkeypatch, PARTITION="all", ACCOUNT="lab", GPUS="1", GPU_PARTITION="gpu")
    assert ast.literal_eval(site["default-resources"]["slurm_partition"]) == "all"
    assert ast.literal_eval(site["default-resources"]["slurm_account"]) == "lab"
    training = site["set-resources"]["train_group"]
    assert training["gpu"] == 1 and ast.literal_eval(training["slurm_partition"]) == "gpu"
    # the rules that run a model on `device` ask for GPUs, and only they: a job with
    # device cuda on a node without one stops with a config error
    device_rules = _device_rules()
    assert {"train_group", "evaluate_behaviour", "simulate_activity"} <= device_rules
    asking = {rule for rule, res in site["set-resources"].items() if "gpu" in res}
    assert asking == device_rules
    assert all(ast.literal_eval(site["set-resources"][rule]["slurm_partition"]) == "gpu"
               for rule in device_rules)


@pytest.mark.parametrize("rule", ["compare_model_monkey", "train_prior_policies", "train_group"])
def test_resources_are_positive_whole_numbers(monkeypatch, rule):
    res = _render(monkeypatch)["set-resources"][rule]
    assert isinstance(res["mem_mb"], int) and res["mem_mb"] > 0
    assert isinstance(res["runtime"], int) and res["runtime"] > 0


def test_snakemake_reads_the_profile_with_and_without_gpus(monkeypatch):
    # without GPUs the evaluation rules' entries are empty mappings, which Snakemake must take
    from snakemake.profiles import ProfileConfigFileParser

    for env in ({}, {"GPUS": "1"}):
        _render(monkeypatch, **env)  # sets the environment the profile reads
        with open(PROFILE) as handle:
            parsed = ProfileConfigFileParser().parse(handle)
        gpu = [item for item in parsed["set-resources"] if item.endswith(":gpu=1")]
        assert sorted(item.split(":")[0] for item in gpu) == (
            sorted(_device_rules()) if env else [])
