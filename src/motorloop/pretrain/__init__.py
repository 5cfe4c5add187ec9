"""P1, pretraining (Bu et al. 2026): which models exist and what each starts from
(:mod:`.registry`), their tasks' conditions and samplers (:mod:`.conditions`), building, training
and loading a model (:mod:`.controllers`), its behaviour and activity (:mod:`.evaluation`), its
comparison with the recordings (:mod:`.similarity`), the tables and their statistics
(:mod:`.tables`) and the figures (:mod:`.figures`). It uses the generic layers (tasks, models,
train, analysis, stats, figure style); nothing but the steps uses it."""
