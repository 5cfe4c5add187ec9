"""P2, µSim (Almani et al.): the cycling and reaching score tables, the jPCA summaries, ηµSim's
neural fit and the figures. It uses the generic layers (envs, train, analysis, figure style);
nothing but the steps uses it."""
