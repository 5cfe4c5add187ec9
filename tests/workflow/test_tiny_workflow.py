"""The whole workflow on the tiny profile: results contract, rerun semantics, bad input."""

import ast
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from motorloop.io.artifacts import read_artifact
from tests.conftest import ROOT
from tests.workflow.conftest import snakemake

pytestmark = pytest.mark.workflow

SESSIONS = ("C_co_1", "C_co_2", "M_co_1", "M_co_2", "I_rtt", "C_dr", "D_cycling")


def _planned_jobs(result) -> dict[str, int]:
    """Job counts from a dry run's 'Job stats' table."""
    table = result.stdout.split("Job stats:")[1].split("Reasons:")[0]
    return {m[1]: int(m[2]) for m in re.finditer(r"^(\w+)\s+(\d+)$", table, re.M)
            if m[1] not in ("job", "total")}


def test_results_contract(tiny_run):
    for session in SESSIONS:
        assert (tiny_run / "results/data/nwb" / f"{session}.nwb").is_file()
        ds = read_artifact(tiny_run / "results/neural/sessions" / f"{session}.nc",
                           dims={"rates": ("condition", "time", "unit")})
        assert ds.attrs["session"] == session
        assert (tiny_run / "results/logs/preprocess_session" / f"{session}.log").stat().st_size
    for table in ("betas", "lift"):
        assert (tiny_run / "results/data" / f"{table}.tsv").is_file()
    read_artifact(tiny_run / "results/p3_dtdm/ingested/betas.nc",
                  dims={"beta": ("subject", "run", "condition", "fir_bin", "roi")})
    read_artifact(tiny_run / "results/p3_dtdm/ingested/lift_kinematics.nc",
                  dims={"height_mm": ("trial", "sample")})
    assert (tiny_run / "results/neural/figures/pca_trajectories.png").is_file()
    for table in ("analysis/jpca", "analysis/cca_pairs", "analysis/dsa_pairs",
                  "tables/monkey_alignment"):
        assert (tiny_run / f"results/neural/{table}.csv").is_file()
        read_artifact(tiny_run / f"results/neural/{table}.nc")


def test_robot_stage_writes_its_table_with_every_controller(tiny_run):
    import pandas as pd

    table = pd.read_csv(tiny_run / "results/p3_dtdm/tables/robot.csv")
    assert list(pd.unique(table.arm)) == ["none", "mse", "dtdm"]
    assert (tiny_run / "results/p3_dtdm/figures/fig8.png").is_file()
    assert table.prior_success_centred.between(0, 1).all()


def test_musim_stage_writes_its_model_activity_and_kinematics_table(tiny_run, config):
    import pandas as pd

    p2 = tiny_run / "results/p2_musim"
    assert (p2 / "models/musim.pt").is_file()
    assert read_artifact(p2 / "models/musim_curves.nc").sizes["round"] == 2  # tiny n_rounds
    activity = read_artifact(p2 / "activity/musim.nc",
                             dims={"rates": ("condition", "time", "unit"),
                                   "hand_pos": ("condition", "time", "hand_pos_channel"),
                                   "excitation": ("condition", "time", "muscle")})
    speeds = config["synth"]["layouts"]["cycling"]["speeds_hz"]
    assert activity.speed_hz.values.tolist() == speeds
    controllers = list(config["musim"]["controllers"])
    tables = pd.read_csv(p2 / "tables/kinematics.csv")
    assert tables.controller.unique().tolist() == controllers
    for _, table in tables.groupby("controller"):
        assert table[table.level == "speed"].speed_hz.tolist() == speeds
        assert table[table.level == "split"].split.tolist() == ["train", "interpolated",
                                                                 "extrapolated"]
    assert (tables[["trained", "hold_still", "untrained"]] > 0).all().all()
    read_artifact(p2 / "tables/kinematics.nc")
    for name in controllers:
        assert read_artifact(p2 / f"activity/{name}.nc").attrs["model"] == name
    delayed = read_artifact(p2 / "activity/musim_delay.nc")
    assert delayed.attrs["delay_steps"] == 6  # 60 ms of 10 ms control steps


def test_musim_variants_write_the_nusim_fit_delay_table_and_figure_3(tiny_run, config):
    import pandas as pd

    p2 = tiny_run / "results/p2_musim"
    fit = pd.read_csv(p2 / "tables/nusim_fit.csv", keep_default_na=False)
    assert set(fit.model) == {"nusim", "musim_lra", "emg_lra"}
    tiny = yaml.safe_load((ROOT / "profiles/tiny.yaml").read_text())
    per_neuron = fit[(fit.analysis == "r2_per_neuron") & (fit.model == "nusim")
                     & (fit.split == "seen")]
    assert len(per_neuron) == tiny["musim"]["nusim"]["n_units"]
    delay = pd.read_csv(p2 / "tables/delay.csv")
    assert delay.controller.unique().tolist() == ["musim_delay", "musim"]
    assert delay.delay_ms.unique().tolist() == [60.0, 0.0]
    assert delay[["r2_present_state", "r2_received_state"]].notna().all().all()
    assert (p2 / "figures/fig3.png").is_file()


def test_musim_neural_fit_table_scores_every_split_model_and_analysis(tiny_run, config):
    import pandas as pd

    p2 = tiny_run / "results/p2_musim/tables"
    table = pd.read_csv(p2 / "neural_fit.csv")
    baselines = list(config["musim"]["analysis"]["baselines"])
    assert sorted(set(zip(table.analysis, table.model))) == sorted(
        [("cca_r2", "musim"), ("procrustes_disparity", "musim")]
        + [("lra_r2", model) for model in ["musim", "openloop", *baselines]])
    openloop = table[(table.analysis == "lra_r2") & (table.model == "openloop")]
    assert openloop.split.tolist() == ["train", "interpolated", "extrapolated", "overall"]
    assert set(table.split) == {"train", "interpolated", "extrapolated", "overall"}
    assert table.score.notna().all()
    disparity = table[table.analysis == "procrustes_disparity"].score
    assert disparity.between(0, 1).all()
    read_artifact(p2 / "neural_fit.nc", dims={"score": ("row",)})


def test_musim_ablations_run_every_ablation_and_the_intact_run_is_the_simulation(tiny_run,
                                                                                 config):
    import numpy as np
    import pandas as pd

    p2 = tiny_run / "results/p2_musim"
    runs = read_artifact(p2 / "activity/ablations.nc",
                         dims={"rates": ("ablation", "condition", "time", "unit")})
    removed = config["musim"]["ablations"]["removed"]
    assert runs.ablation.values.tolist() == ["intact", *removed]
    ablated = config["musim"]["ablations"]["controller"]  # its simulate_musim run is intact
    intact = read_artifact(p2 / f"activity/{ablated}.nc")
    np.testing.assert_array_equal(runs.rates.sel(ablation="intact").values, intact.rates.values)
    table = pd.read_csv(p2 / "tables/ablations.csv")
    mse = table[table.metric == "kinematic_mse"]
    assert sorted(set(zip(mse.ablation, mse.split))) == sorted(
        (a, s) for a in runs.ablation.values
        for s in ("train", "interpolated", "extrapolated", "all"))
    assert (mse.value > 0).all()
    windows = config["musim"]["jpca"]["windows_ms"]
    jpc = table[table.metric == "jpc_variance"]
    assert sorted(set(zip(jpc.ablation, jpc.window_ms))) == sorted(
        (a, float(w)) for a in runs.ablation.values for w in windows)
    assert (p2 / "figures/fig4.png").is_file()
    read_artifact(p2 / "tables/ablations.nc", dims={"value": ("row",)})
def test_openloop_rnn_runs_on_every_speed_with_its_emg_fit(tiny_run, config):
    p2 = tiny_run / "results/p2_musim"
    activity = read_artifact(p2 / "activity/openloop.nc",
                             dims={"rates": ("condition", "time", "unit"),
                                   "emg_r2": ("condition",)})
    speeds = config["synth"]["layouts"]["cycling"]["speeds_hz"]
    assert activity.speed_hz.values.tolist() == speeds
    assert activity.sizes["unit"] == 16  # tiny n_hidden
    assert np.isfinite(activity.emg_r2.values).all()
    log = (tiny_run / "results/logs/train_openloop/openloop.log").read_text()
    assert "EMG R² train speeds" in log and "EMG R² extrapolated speeds" in log
    assert (p2 / "models/openloop.pt").is_file()
def test_musim_reaching_stage_scores_every_controller_and_draws_fig5(tiny_run, config):
    import pandas as pd
    import torch

    p2 = tiny_run / "results/p2_musim"
    snapshots = torch.load(p2 / "models/musim_reaching_snapshots.pt", weights_only=True)
    assert snapshots["rounds"] == [1]  # profiles/tiny.yaml: 2 rounds, a snapshot every round
    neural = ("condition", "time", "unit")
    for controller in ("reaching", "cycling", "random"):
        activity = read_artifact(p2 / f"activity/reaching_{controller}.nc", dims={"rates": neural})
        assert activity.attrs["recordings"] == config["musim"]["reaching"]["session"]
        assert activity.sizes["condition"] == config["synth"]["layouts"]["co"]["n_targets"]
    read_artifact(p2 / "activity/reaching_snapshots.nc", dims={"rates": ("round", *neural)})
    table = pd.read_csv(p2 / "tables/reaching.csv")
    assert table.model.tolist() == ["reaching", "cycling", "random", "round_0001",
                                    "hold_still", "kinematics"]
    networks = table[table.kind != "baseline"]
    assert networks[["kinematic_mse", "cca_r2", "lra_r2", "procrustes_disparity"]].notna().all(
        ).all()
    assert networks.procrustes_disparity.between(0, 1).all()
    assert (table.kinematic_mse.dropna() > 0).all()
    assert (p2 / "figures/fig5.png").stat().st_size > 0


def test_monkey_alignment_table_has_both_methods_and_monkeys(tiny_run):
    import pandas as pd

    table = pd.read_csv(tiny_run / "results/neural/tables/monkey_alignment.csv")
    assert set(zip(table.method, table.subject)) == {("cca", "C"), ("cca", "M"),
                                                      ("dsa", "C"), ("dsa", "M")}
    assert (table.ci_low <= table["mean"]).all() and (table["mean"] <= table.ci_high).all()


def test_jpca_of_the_built_in_sessions_finds_the_generated_rotation(tiny_run, config):
    import pandas as pd

    table = pd.read_csv(tiny_run / "results/neural/analysis/jpca.csv")
    slow = config["synth"]["latent"]["rotation_hz"][0]
    assert table.top_plane_hz.between(0.7 * slow, 1.3 * slow).all()


def test_a_second_run_has_nothing_to_do(repo_copy, tiny_run):
    result = snakemake(repo_copy, tiny_run)
    assert "Nothing to be done" in result.stdout + result.stderr


def test_changing_one_preprocessing_parameter_reruns_only_its_downstream(repo_copy, tiny_run):
    result = snakemake(repo_copy, tiny_run, "-n", "--config", "preprocess={co: {bin_ms: 20}}")
    # P1: the models compared with the CO recordings (CCA: Table 3 rows, Fig. 5 sizes, CO tuned
    # and the two reverse transfers; DSA: Table 3 rows, CO tuned and the reverse transfers),
    # and what reads them; the activity statistics read every recorded session
    p1 = {"compare_model_monkey": 10 + 8, "make_table3": 1, "make_family_table": 1,
          "make_dsa_co_table": 1, "make_activity_stats": 1,
          "make_reverse_table": 1, "plot_pretrain_fig4": 1, "plot_pretrain_fig5": 1}
    # P2: the reaching µSim is trained on a CO session, so all of its stage reruns (4
    # controllers: trained, snapshots, cycling, random)
    p2 = {"train_musim_reaching": 1, "simulate_musim_reaching": 4,
          "evaluate_musim_reaching": 1, "plot_musim_fig5": 1}
    # across paradigms: every CO recording is scored again, then the table and its figure
    cross = {"score_cross_paradigm": 4, "make_cross_paradigm_table": 1, "plot_cross_paradigm": 1}
    assert _planned_jobs(result) == {"preprocess_session": 4, "plot_pca_trajectories": 1,
                                     "jpca_sessions": 1, "compare_session_pairs": 2,
                                     "tabulate_monkey_alignment": 1, **p1, **p2, **cross,
                                     "summarise_benchmarks": 1, "all": 1}


def _edit_every_function(module: Path) -> None:
    """Add a code line at the top of every top-level function of ``module`` (none if it has
    no function)."""
    lines = module.read_text().splitlines(keepends=True)
    starts = []
    for node in ast.parse("".join(lines)).body:
        if isinstance(node, ast.FunctionDef):
            body = node.body[1:] if ast.get_docstring(node) is not None else node.body
            if body:  # a decorated statement starts at its first decorator
                first = body[0]
                starts.append((min([first.lineno, *(d.lineno for d in
                                                   getattr(first, "decorator_list", []))]) - 1,
                               first.col_offset))
    for index, indent in reversed(starts):
        lines.insert(index, " " * indent + "_edited = None\n")
    module.write_text("".join(lines))


@pytest.fixture
def restored_sources(repo_copy):
    """The repository copy's package sources, put back after the test edits them."""
    sources = {path: path.read_text() for path in (repo_copy / "src/motorloop").rglob("*.py")}
    yield sources
    for path, text in sources.items():
        path.write_text(text)


def test_a_comment_in_every_module_reruns_nothing(repo_copy, tiny_run, restored_sources):
    for path, text in restored_sources.items():
        path.write_text(text + "\n# an edit\n")
    assert "Nothing to be done" in snakemake(repo_copy, tiny_run, "-n").stdout


def test_a_code_edit_reruns_the_rules_that_run_it(repo_copy, tiny_run, restored_sources):
    module = repo_copy / "src/motorloop/io/tables.py"
    original = restored_sources[module]
    assert original.count("    return frame\n") == 1  # the end of _read_table
    module.write_text(original.replace("    return frame\n",
                                       "    frame = frame.copy()\n    return frame\n"))
    result = snakemake(repo_copy, tiny_run, "-n")
    # the ingested tables feed the P3 stage, so its rules rerun after the ingestion rules
    p3 = {"compute_lift_states": 1, "compare_state_distributions": 1,
          "fit_error_distributions": 1, "transform_betas": 1, "compare_beta_distributions": 1,
          "relate_errors_to_betas": 1, "tabulate_dtdm_stats": 1, "plot_dtdm_figure": 6}
    assert _planned_jobs(result) == {"ingest_betas": 1, "ingest_lift_kinematics": 1, **p3,
                                     "summarise_benchmarks": 1, "all": 1}


def test_a_code_edit_in_the_figure_modules_reruns_only_the_figures(repo_copy, tiny_run,
                                                                    restored_sources):
    figure_modules = [path for path in restored_sources if "figures" in path.parts
                      or path.stem.endswith("figures")]
    assert len(figure_modules) >= 8  # the primitives and every paper's figures
    for path in figure_modules:
        _edit_every_function(path)
    planned = _planned_jobs(snakemake(repo_copy, tiny_run, "-n"))
    # every figure is drawn with the shared style, so each figure rule reruns, and nothing else
    figure_rules = {"plot_pca_trajectories", "plot_dtdm_figure", "plot_dtdm_fig8",
                    *(f"plot_pretrain_fig{n}" for n in range(3, 8)),
                    *(f"plot_musim_fig{n}" for n in range(2, 6)), "plot_cross_paradigm"}
    assert set(planned) == figure_rules | {"summarise_benchmarks", "all"}


def test_a_code_edit_in_the_cca_module_reruns_the_rules_that_compute_cca(repo_copy, tiny_run,
                                                                         restored_sources):
    _edit_every_function(repo_copy / "src/motorloop/analysis/cca.py")
    planned = set(_planned_jobs(snakemake(repo_copy, tiny_run, "-n")))
    # CCA scores models against sessions (P1), sessions against each other, and the µSim
    # networks against the recordings (P2)
    assert {"compare_model_monkey", "compare_session_pairs", "compare_musim",
            "evaluate_musim_reaching"} <= planned
    # nothing that only feeds CCA reruns: no data, training or simulation, and no P3 rule
    upstream = ("synthesize_", "ingest_", "preprocess_", "train_", "simulate_", "evaluate_behaviour")
    assert not {rule for rule in planned if rule.startswith(upstream)}
    assert not planned & {"compute_lift_states", "tabulate_dtdm_stats", "plot_dtdm_figure",
                          "run_robot_adaptation"}


def test_a_malformed_nwb_file_fails_its_rule_with_one_clear_line(repo_copy, tmp_path):
    bad = tmp_path / "garbage.nwb"
    bad.write_bytes(b"this is not an NWB file")
    result = snakemake(repo_copy, tmp_path, "results/neural/sessions/C_co_1.nc",
                       "--config", f"data={{nwb: {{C_co_1: {bad}}}}}", check=False)
    assert result.returncode != 0
    log = (tmp_path / "results/logs/preprocess_session/C_co_1.log").read_text()
    assert f"{bad}: file: not a readable NWB file" in log
    assert "Traceback" not in log
    assert not (tmp_path / "results/neural/sessions/C_co_1.nc").exists()


@pytest.mark.parametrize("override, message", [
    ("preprocess={co: {bin_ms: -30}}", "-30 is less than or equal to the minimum of 0"),
    ("preprocess={co: {bin_size: 30}}", "'bin_size' was unexpected"),
    ("seed=abc", "'abc' is not of type 'integer'"),
    ("musim={sac: {critic: lstm}}", "'lstm' is not one of ['rnn', 'feedforward']"),
    ("musim={task: {train_speeds: [0, 0]}}", "[0, 0] has non-unique elements"),
])
def test_an_impossible_config_value_stops_before_any_rule(repo_copy, tmp_path, override,
                                                          message):
    result = snakemake(repo_copy, tmp_path, "-n", "--config", override, check=False)
    assert result.returncode != 0
    assert message in result.stdout + result.stderr
    assert not (tmp_path / "results").exists()
