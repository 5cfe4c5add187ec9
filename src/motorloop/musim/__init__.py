"""P2, µSim (Almani et al.): the experiment logic of the paper. ``activity`` (the simulations in
the recordings' schema), ``environments`` (µSim environments on the recorded paths, SAC settings,
policies), ``cycling`` (speeds, splits, kinematic and neural score tables), ``dynamics`` (jPCA
summaries), ``nusim`` (ηµSim's targets and neural fit), ``delay`` (the delay experiment),
``ablation`` (the test-time ablations), ``reaching`` and ``snapshots`` (the reaching stage and its
training snapshots), and ``figures``. It uses the generic layers (envs, train, analysis, figure
style); nothing but the steps uses it."""
