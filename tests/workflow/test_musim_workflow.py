"""The P2 dynamics and Figure 2 on the tiny profile: the jPCA table, the ellipses and the figure
of the default controller, and a second controller's analyses by the same rules."""


import pandas as pd
import pytest
from tests.workflow.conftest import snakemake
from tests.workflow.test_tiny_workflow import _planned_jobs

from motorloop.io.artifacts import read_artifact

pytestmark = pytest.mark.workflow

P2 = "results/p2_musim"


def test_jpca_ellipses_and_figure_2_of_the_musim_controller(tiny_run, config):
    settings = config["musim"]["jpca"]
    table = pd.read_csv(tiny_run / P2 / "tables/jpca_musim.csv")
    speeds = config["synth"]["layouts"]["cycling"]["speeds_hz"]
    assert list(pd.unique(table.source)) == ["musim", "recorded"]
    assert sorted(set(table.window_ms)) == sorted(settings["windows_ms"])
    per_source_window = table.groupby(["source", "window_ms"]).fit.value_counts().unstack()
    assert (per_source_window["pooled"] == 1).all()
    assert (per_source_window["speed"] == len(speeds)).all()
    assert table.pc_variance.between(0, 1).all() and table.r2_best.le(1).all()
    read_artifact(tiny_run / P2 / "tables/jpca_musim.nc", dims={"r2_skew": ("row",)})
    read_artifact(tiny_run / P2 / "dynamics/jpca_musim.nc",
                  dims={"angle_density": ("source", "window_ms", "angle_bin")})
    ellipses = read_artifact(tiny_run / P2 / "dynamics/ellipses_musim.nc",
                             dims={"projection": ("source", "condition", "phase", "ellipse_axis")})
    assert ellipses["speed_hz"].values.tolist() == speeds
    assert (tiny_run / P2 / "figures/fig2.png").stat().st_size > 0
    read_artifact(tiny_run / P2 / "figures/fig2.nc", dims={"lra_r2": ("lra_split", "lra_model")})
    for rule in ("jpca_musim", "ellipses_musim", "plot_musim_fig2"):
        assert list((tiny_run / "results/logs" / rule).glob("*.log")), rule


def test_another_controllers_activity_is_analysed_by_the_same_rules(repo_copy, tiny_run):
    # ηµSim's simulation (a controller of musim.controllers) gets its own jPCA and ellipses
    targets = [f"{P2}/tables/jpca_nusim.csv", f"{P2}/dynamics/ellipses_nusim.nc"]
    result = snakemake(repo_copy, tiny_run, "-n", *targets)
    assert _planned_jobs(result) == {"jpca_musim": 1, "ellipses_musim": 1}


@pytest.mark.parametrize("change, message", [
    ("{env: {delay_ms: -5}}",
     "config musim.controllers.bad.env.delay_ms: -5 is less than the minimum of 0"),
    ("{sac: {critic_input: future}}",
     "config musim.controllers.bad.sac.critic_input: 'future' is not one of"),
])
def test_a_controller_the_schema_refuses_stops_the_run_naming_its_key(repo_copy, tmp_path,
                                                                      change, message):
    result = snakemake(repo_copy, tmp_path, "-n", "--config",
                       f"musim={{controllers: {{bad: {change}}}}}", check=False)
    assert result.returncode != 0
    assert message in result.stdout + result.stderr
    assert not (tmp_path / "results").exists()


def test_the_default_run_takes_the_committed_controllers_that_match_its_config(repo_copy,
                                                                               tmp_path):
    """The default profile loads workflow/checkpoints/musim/*.pt only if each was trained with the
    settings config.yaml gives its controller (train_musim checks them): a changed setting or
    a stale file stops the default run, so this test runs the real check on every file."""
    import filecmp
    import subprocess

    import yaml

    from tests.workflow.conftest import SNAKEMAKE, job_environment

    for name in ("Snakefile", "config.yaml", "profiles", "workflow", "src"):
        (tmp_path / name).symlink_to(repo_copy / name)  # committed paths are relative to here
    pretrained = yaml.safe_load((repo_copy / "config.yaml").read_text())["musim"]["pretrained"]
    targets = [f"{P2}/models/{controller}.pt" for controller in pretrained]
    result = subprocess.run([*SNAKEMAKE, "--cores", "2", *targets], cwd=tmp_path,
                            capture_output=True, text=True, env=job_environment())
    assert result.returncode == 0, result.stdout + result.stderr
    for controller, path in pretrained.items():
        assert filecmp.cmp(tmp_path / P2 / "models" / f"{controller}.pt", repo_copy / path,
                           shallow=False), controller
