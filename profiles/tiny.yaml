# CI profile: the real workflow on very small built-in data (seconds per rule).
synth:
  sessions:
    co:
      C: {n_sessions: 2, units_mean: 24, units_sd: 2, trials_mean: 40, trials_sd: 2}
      M: {n_sessions: 2, units_mean: 20, units_sd: 2, trials_mean: 40, trials_sd: 2}
    rtt:
      I: {n_sessions: 1, units_mean: 20, units_sd: 0, trials_mean: 30, trials_sd: 0}
    dr:
      C: {n_sessions: 1, units_mean: 24, units_sd: 0, trials_mean: 48, trials_sd: 0}
    cycling:
      D: {n_sessions: 1, units_mean: 20, units_sd: 0, trials_mean: 24, trials_sd: 0}
  subjects:
    n_subjects: 4
    n_runs: 2
  betas:
    n_structures: 20
  lift:
    trials_per_run: 20
analysis:
  bootstrap: {n_boot: 1000}
  dsa: {rank: 6}
dtdm:
  anderson_darling: {n_resamples: 99, n_repeats: 50}
  weibull_gof: {n_mc_samples: 99}
  max_test_samples: 200
robot:
  priors: {n_demo_episodes: 20, bc_steps: 800, n_eval_episodes: 5}
  mpc: {n_candidates: 100}
  adaptation: {n_warmup_trials: 4, n_pre_trials: 4, n_post_trials: 4, updates_per_trial: 10,
               reference_trials: 2, adapt_window: 2}
