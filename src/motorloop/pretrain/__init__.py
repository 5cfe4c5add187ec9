"""P1, pretraining (Bu et al. 2026): which models exist and what each starts from
(:mod:`.registry`), their tasks' conditions, the tables' statistics and the figures. It uses the
generic layers (tasks, train, analysis, stats, figure style); nothing but the steps uses it."""
