"""P3, distributional adaptation (Mitchell et al. 2021), with its robot experiment.

- :mod:`~motorloop.dtdm.conditions`: which trials of a block are pre, rotation and post;
- :mod:`~motorloop.dtdm.states`: lift states, exclusions, state and distance distributions, the
  Weibull error fits (W_i, W_e) and the DTDM, TDM and CVaR errors;
- :mod:`~motorloop.dtdm.betas`: beta checks, ROI sets, treelet features, PCA curves, lift bins,
  beta-distance Weibulls and t-tests;
- :mod:`~motorloop.dtdm.relations`: the errors against the mean beta deviation;
- :mod:`~motorloop.dtdm.summary`: the statistics table beside the paper's values (data:
  ``paper_values.yaml``) and the subjects table;
- :mod:`~motorloop.dtdm.robot`: the lift environment, prior policies and adaptation run;
- :mod:`~motorloop.dtdm.figures`, :mod:`~motorloop.dtdm.robot_figures`: Figures 1, 2, 4-8.

It uses the generic layers; nothing but the steps uses it.
"""
