"""Steps of the P3 robot stage: prior policies, the adaptation experiment, Figure 8, its table."""

from __future__ import annotations

import logging

import xarray as xr

from motorloop.io.artifacts import read_artifact, write_artifact, write_table
from motorloop.steps._common import attrs_for

# the steps, one per rule
__all__ = ["plot_dtdm_fig8", "run_robot_adaptation", "tabulate_dtdm_robot", "train_prior_policies"]

log = logging.getLogger("motorloop")


def train_prior_policies(inputs, outputs, params):
    """Train the centred and the off-centre prior policy (behaviour cloning or DDPG + HER, as
    ``dtdm.robot.priors.method`` says); report their lift success rates."""
    import torch

    from motorloop.dtdm.robot import save_priors, train_priors

    torch.manual_seed(params["seed"])
    priors, report = train_priors(params["env"], params["priors"], params["seed"])
    log.info("prior lift success rates (%s): %s", params["priors"]["method"],
             report["success_rate"].values.tolist())
    save_priors(outputs.priors, priors, params["priors"]["method"])
    write_artifact(report, outputs.report, attrs_for("train_prior_policies", params, inputs))


def run_robot_adaptation(inputs, outputs, params):
    """One seed: train the dynamics model with the centred COM, switch it, compare the updates."""
    import torch

    from motorloop.dtdm.robot import adapt_to_com_switch, load_priors

    torch.manual_seed(params["seed"])
    result = adapt_to_com_switch(load_priors(inputs[0]), params["env"], params["model"],
                                 params["mpc"], params["adaptation"], params["seed"])
    write_artifact(result, outputs[0], attrs_for("run_robot_adaptation", params, inputs))


def plot_dtdm_fig8(inputs, outputs, params):
    """Figure 8: model error across the switch and |roll| over a trial per controller."""
    from motorloop.dtdm.robot_figures import fig8_data
    from motorloop.dtdm.robot_figures import plot_dtdm_fig8 as draw
    from motorloop.figures.style import save_figure

    data = fig8_data([read_artifact(p) for p in inputs], params["confidence_level"])
    write_artifact(data, outputs.data, attrs_for("plot_dtdm_fig8", params, inputs))
    save_figure(draw(data), outputs.png)


def tabulate_dtdm_robot(inputs, outputs, params):
    """Per run and controller: error before/after the switch, trials to adapt, mean |roll|; per
    controller: their mean and CI over seeds and how many runs never adapted."""
    from motorloop.dtdm.adaptation import robot_summary, robot_table

    table = robot_table([read_artifact(p) for p in inputs.adaptation],
                        read_artifact(inputs.priors))
    summary = robot_summary(table, params["confidence_level"])
    attrs = attrs_for("tabulate_dtdm_robot", params, inputs)
    for frame, csv, nc in ((table, outputs.csv, outputs.nc),
                           (summary, outputs.summary_csv, outputs.summary_nc)):
        ds = xr.Dataset.from_dataframe(frame.reset_index(drop=True).rename_axis("row"))
        write_table(ds, csv, nc, attrs)
    for row in summary.itertuples():
        log.info("%s: %d of %d runs adapted (trials to adapt %.1f); mean |roll| after the switch "
                 "%.2f deg [%.2f, %.2f]", row.arm, row.n_adapted, row.n_runs,
                 row.trials_to_adapt_mean, row.mean_abs_roll_post_deg_mean,
                 row.mean_abs_roll_post_deg_ci_low, row.mean_abs_roll_post_deg_ci_high)
