"""The command lines of README's "Running parts of the workflow", as dry runs (seconds each)."""

import subprocess

import pytest

from tests.workflow.conftest import SNAKEMAKE, snakemake
from tests.workflow.test_tiny_workflow import _planned_jobs

pytestmark = pytest.mark.workflow


@pytest.mark.parametrize("override, message", [
    ("pretrain={trainng: 1}", "config pretrain: 'trainng' was unexpected (did you mean "
                              "'training'? valid keys of pretrain: seed, model, tasks, training, "
                              "use_pretrained, "),
    ("pretrain={training: {tasks: {grid: {n_batches: -3}}}}",
     "config pretrain.training.tasks.grid.n_batches: -3 is less than the minimum of 0"),
])
def test_a_config_error_is_a_few_lines_naming_the_key_path(repo_copy, tmp_path, override,
                                                           message):
    result = snakemake(repo_copy, tmp_path, "-n", "--config", override, check=False)
    output = (result.stdout + result.stderr).strip().splitlines()
    assert result.returncode != 0
    # Snakemake's validate printed the whole schema and config here (hundreds of lines)
    assert len(output) <= 6, "\n".join(output)
    assert any(line.startswith(message) for line in output), "\n".join(output)
    assert not (tmp_path / "results").exists()


def test_a_target_after_configfile_needs_the_double_dash(repo_copy, tmp_path):
    target = "results/neural/sessions/C_co_1.nc"
    command = [*SNAKEMAKE, "--snakefile", str(repo_copy / "Snakefile"), "--directory",
               str(tmp_path), "--cores", "2", "-n", "--configfile",
               str(repo_copy / "profiles/tiny.yaml")]
    # without `--`, Snakemake reads the target as a second config file, before the Snakefile
    alone = subprocess.run([*command, target], cwd=tmp_path, capture_output=True, text=True)
    assert alone.returncode != 0
    assert f"No such file or directory: '{target}'" in alone.stdout + alone.stderr
    run = subprocess.run([*command, "--", target], cwd=tmp_path, capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    assert _planned_jobs(run) == {"synthesize_nwb": 1, "preprocess_session": 1}
