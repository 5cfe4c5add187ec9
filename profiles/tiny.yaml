# CI profile: the real workflow on very small built-in data.
profile: tiny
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
pretrain:
  model: {n_units: 20}
  tasks:
    densities: {dense: 25.0, moderate: 30.0, sparse: 35.0}
    co_multi: {centres_joint_deg: [[38.0, 113.3], [55.0, 105.0]], radii_m: [0.08, 0.12],
               n_directions: 8, reach_s: 0.4}
    dr_multi: {centres_joint_deg: [[38.0, 113.3]], radii_m: [0.08, 0.12],
               angle_intervals_deg: [90.0, 120.0], reach_s: 0.3}
  training:
    checkpoint_every: 2
    tasks:
      grid: {n_batches: 3, batch_size: 8}
      co_single: {n_batches: 3, batch_size: 8}
      co_multi: {n_batches: 3, batch_size: 8}
      rtt: {n_batches: 3, batch_size: 8}
      dr_single: {n_batches: 3, batch_size: 8}
      dr_multi: {n_batches: 3, batch_size: 8}
  use_pretrained: false
  sizes: [10, 20, 30]
  evaluation: {n_random: 20, cartesian_spacing_m: 0.2, rtt_sequences: 4}
musim:
  sac: {n_rounds: 2, n_envs: 2, updates_per_round: 2, batch_episodes: 2, buffer_episodes: 8,
        n_ff: 16, n_rnn: 16, critic_hidden: 16, checkpoint_every: 1, log_every: 1,
        eval_every: 1}
  use_pretrained: false       # the committed controllers are default-profile ones
  # the delayed controller's own rounds, and its delay ramp within them (all three listed, so
  # that they keep config.yaml's order: the merged block starts with the keys named here)
  controllers:
    musim: {}
    nusim: {nusim: true}
    musim_delay: {sac: {n_rounds: 2, delay_ramp_start: 0, delay_ramp_rounds: 1}}
  nusim: {n_units: 8}         # of the tiny RNN's 16 units
  openloop: {n_hidden: 16, n_iterations: 20, log_every: 5}
  reaching:
    sac: {n_rounds: 2, eval_every: 1}
dtdm:
  anderson_darling: {n_resamples: 99, n_repeats: 50}
  weibull_gof: {n_mc_samples: 99}
  max_test_samples: 200
  bootstrap: {n_boot: 50}
  robot:
    priors: {n_demo_episodes: 20, bc_steps: 800, n_eval_episodes: 5}
    mpc: {n_candidates: 100}
    adaptation: {n_warmup_trials: 4, n_pre_trials: 4, n_post_trials: 4, updates_per_trial: 10,
                 reference_trials: 2, adapt_window: 2}
