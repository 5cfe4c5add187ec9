# The papers' values. Built-in data sizes already match the papers in config.yaml; this overlay
# holds the paper-scale iteration counts and sizes of the training and analysis stages, and is
# run on a GPU (device: cuda) or a cluster (workflow/profiles/slurm).
profile: paper
device: cuda
synth:
  subjects:
    n_subjects: 16
    n_runs: 6
  betas:
    n_structures: 62
  lift:
    trials_per_run: 40
preprocess:
  co: {bin_ms: 30, window_ms: [-500, 500], smooth_sigma_ms: 50, min_rate_hz: 1.0, resample_ms: 10,
       soft_norm_offset_hz: 5.0}
  rtt: {bin_ms: 10, smooth_sigma_ms: 50, min_rate_hz: 1.0, n_reaches: 4, soft_norm_offset_hz: 5.0}
  dr: {bin_ms: 10, window_ms: [-1300, 1000], smooth_sigma_ms: 50, min_rate_hz: 1.0,
       soft_norm_offset_hz: 5.0}
  cycling: {bin_ms: 10, smooth_sigma_ms: 20}
pretrain:
  # the paper's model and optimiser (Table 1, Table 2, §2.2.4), trained here from scratch
  model: {noise_scaling: song, feedback_noise: 0.1, b_out_init: 0.6}
  training:
    lr: 1.0e-4
    checkpoint_every: 200
    tasks:
      grid: {n_batches: 20000, batch_size: null}   # every grid trial in each batch
      co_single: {n_batches: 20000, batch_size: 80}
      co_multi: {n_batches: 20000, batch_size: 960}
      rtt: {n_batches: 5000, batch_size: 128}
      dr_single: {n_batches: 10000, batch_size: 30}
      dr_multi: {n_batches: 10000, batch_size: 30}
  use_pretrained: false
  n_seeds: 10
musim:
  # the paper's reward, no early termination, the two-layer RNN critic and the reference code's
  # SAC step sizes and batch (the paper gives none). The body: MyoSuite's MyoArm (63 muscles)
  # as in profiles/myoarm.yaml, the nearest to the paper's macaque arm (38-39 muscles) that
  # ships. Your macaque MJCF goes in by path with an overlay of its own (README, P2, The body):
  #   musim: {env: {model: /path/arm.xml, hand: NAME, axes: [0, 2], centre: auto,
  #                 locked_joints: []}}
  env:
    reward: exponential
    w_d: 5.0
    terminate_distance: null
    model: myoarm
    hand: thirdmc_r
    locked_joints: [deviation_r, flexion_r, cmc_flexion, cmc_abduction, mp_flexion_r,
                    ip_flexion_r, "mcp*", "pm*", "md*"]
    axes: [1, 2]
    centre: auto
  sac: {n_rounds: 5000, batch_episodes: 8, tau: 0.005, lr: 3.0e-4, init_temperature: 1.0,
        critic: rnn, critic_hidden: 256}
  use_pretrained: false       # the committed controllers are default-profile ones
  # the delay experiment with the paper's settings above (no early termination), trained as the
  # paper trains µSim: the delay from the first round, the critics reading the observation
  controllers:
    musim_delay:
      env: {delay_ms: 60.0, terminate_distance: null}
      sac: {n_rounds: 5000, critic_input: observation, delay_ramp_start: null}
  # §3.15 (the defaults already): jPCA on the top 4 PCs, from onset to 150 and to 620 ms after it
  jpca: {n_pcs: 4, windows_ms: [150, 620], min_pc_variance: 0.9}
  # openloop (the open-loop RNN baseline, §2.2): the paper gives no size or training settings
  # for it, so config.yaml's apply
  # the paper gives no training length for reaching: as long as its cycling run; a snapshot
  # every 250 rounds gives 19 controllers between random and trained
  reaching: {sac: {n_rounds: 5000, eval_every: 250}}
dtdm:
  anderson_darling: {n_resamples: 9999, n_repeats: 10000}
  weibull_gof: {n_mc_samples: 9999}
  max_test_samples: 1000
  cvar_alpha: 0.1
  betas: {n_fir_bins: 17, fir_bin_s: 0.4, pre_lift_bins: [0, 1], n_features: 10}
  lift_filter:
    rate_hz: 150.0
    order: 4
    cutoff_hz: 5.0
  robot:
    priors:
      method: ddpg_her           # the paper's DDPG + HER at the defaults of OpenAI baselines' HER
      ddpg_her: {total_timesteps: 1000000, learning_starts: 1000, learning_rate: 1.0e-3,
                 buffer_size: 1000000, batch_size: 256, gamma: 0.95, tau: 0.05,
                 train_freq_episodes: 2, gradient_steps: 40, n_sampled_goal: 4,
                 goal_selection_strategy: future, action_noise_std: 0.2,
                 net_arch: [256, 256, 256], distance_threshold_m: 0.05, roll_tolerance_deg: 5.0,
                 norm_episodes: 10}
    adaptation_seeds: [0]        # the paper reports one run (Fig. 8)
    mpc: {lift_weight: 0.0}      # the paper's cost: sum of |roll| over the horizon (§3.4)
    # the paper's uniform replay over the whole buffer (§2.6), one optimiser throughout
    adaptation: {n_warmup_trials: 30, n_pre_trials: 370, n_post_trials: 400, replay: all,
                 reset_optimizer: false}
