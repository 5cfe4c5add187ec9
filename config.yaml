# motorloop default run: built-in data at the papers' sizes, analyses at laptop scale.
# Every key is described in workflow/schemas/config.schema.yaml; the measurements behind the
# settings that differ from the papers are in docs/measurements.md. Blocks follow the data flow:
# data, shared preprocessing and analyses, then P1 (p1), P2 (musim), P3 (dtdm, robot). Overlays:
#   --configfile profiles/tiny.yaml   (CI: very small built-in data)
#   --configfile profiles/paper.yaml  (the papers' iteration counts and sizes; GPU or cluster)

profile: default    # named in the report's captions; each overlay in profiles/ sets its own
seed: 20260101      # seeds every built-in data generator (each item gets its own stream)
device: cpu         # torch device of the P1 rules that run a model: cpu, cuda or cuda:N

data:
  # Real recordings replace built-in sessions by name, e.g.
  #   nwb: {C_co_1: /data/000128/sub-Jenkins/sub-Jenkins_ses-full_desc-train_behavior+ecephys.nwb}
  nwb: {}
  # Further sessions of your own: name -> {path, task, subject}
  extra_sessions: {}
  betas: null       # tidy beta table (TSV/CSV: subject, run, condition, fir_bin, roi, beta)
  lift: null        # tidy lift kinematics (TSV/CSV: see README)
  # P2 on µSim's own files instead of the built-in cycling session (README, P2): set both
  # paths, e.g. --config 'data={musim: {kinematics: /data/kin.pkl, neural: /data/neural.pkl}}'
  musim:
    kinematics: null
    neural: null
    marker: null          # the marker the hand tracks; null: the first of marker_names
    scale_mm: 40.0        # mm per normalised unit ([-1, 1] -> 8 cm: the built-in circles' size)
    time_step_s: 0.01     # the files' time base (µSim's 10 ms control step)
    units: null           # recorded units kept (indices); null: all
    task_values: null     # condition -> task scalar; null: the name if numeric, else the index

synth:
  latent:
    rotation_hz: [1.5, 3.0]
    decay_per_s: 2.0
    prep_tau_s: 0.1
    lead_s: 0.1
    prep_radius: 1.0
    cis_amplitude: 0.5
  population:
    median_rate_hz: 8.0
    rate_log_sd: 0.6
    loading_scale: 0.6
    low_rate_fraction: 0.1
    low_rate_hz: 0.3
  sessions:
    # P1 §2.3.1: CO 5 sessions of monkey C (60.0 +- 11.8 units, 118 +- 17 trials) and 5 of
    # monkey M (40.8 +- 8.5 units, 210 +- 5 trials); RTT 61 units, 140 trials; DR 118 units,
    # 739 trials.
    co:
      C: {n_sessions: 5, units_mean: 60.0, units_sd: 11.8, trials_mean: 118, trials_sd: 17}
      M: {n_sessions: 5, units_mean: 40.8, units_sd: 8.5, trials_mean: 210, trials_sd: 5}
    rtt:
      I: {n_sessions: 1, units_mean: 61, units_sd: 0, trials_mean: 140, trials_sd: 0}
    dr:
      C: {n_sessions: 1, units_mean: 118, units_sd: 0, trials_mean: 739, trials_sd: 0}
    cycling:
      D: {n_sessions: 1, units_mean: 90, units_sd: 0, trials_mean: 160, trials_sd: 0}
  layouts:
    co:
      n_targets: 8
      radius_mm: 80.0
      reach_s: 0.4
      pre_s: 0.5
      delay_s: [0.3, 0.6]
      reaction_s: [0.25, 0.35]
      post_s: 0.8
    rtt:
      workspace_mm: 240.0
      target_distance_mm: [50.0, 150.0]
      reaches_per_trial: [2, 3, 4, 5]
      reaches_probability: [0.15, 0.25, 0.4, 0.2]
      reach_s: 0.4
      pre_s: 0.5
      reaction_s: [0.2, 0.3]
      post_s: 0.5
    dr:
      n_directions: 8
      separations_deg: [90.0, -90.0]
      radius_mm: 60.0
      reach_s: 0.4
      pause_s: [0.1, 0.2]
      pre_s: 1.0
      delay_s: [0.3, 0.6]
      reaction_s: [0.25, 0.35]
      post_s: 1.2
    cycling:
      speeds_hz: [0.5, 0.8, 1.1, 1.4, 1.7, 2.0, 2.3, 2.6]
      radius_mm: 40.0
      cycle_duration_s: 2.0
      pre_s: 0.6
      reaction_s: [0.0, 0.05]
      post_s: 0.5
      n_muscles: 6
  subjects:
    # P3: 16 subjects, 6 scanned runs of 40 trials
    n_subjects: 16
    n_runs: 6
    # Subjects differ in their roll jump only. The KL divergence (DTDM) is scale free, so with
    # adaptation rates and noise that vary across subjects too it would follow those, not the
    # jump that drives the betas (tests/dtdm/test_end_to_end.py shows both designs).
    jump_deg: [8.0, 30.0]
    decay_trials: [1.0, 1.0]
    baseline_deg: [1.75, 1.75]
  betas:
    n_structures: 62      # Juelich atlas: 62 bilateral structures, 124 left/right labels
    n_fir_bins: 17
    fir_bin_s: 0.4
    lift_bin: 3
    reach_before_lift_s: 1.2
    lift_amplitude: 1.0
    reach_amplitude: 0.5
    subject_sd: 0.2
    noise_sd: 0.3
    rotation_effect: 1.0
    deviation_model: null   # profiles/p3_recovery.yaml: deviations sized from the subjects' errors
  lift:
    trials_per_run: 40
    rate_hz: 150.0
    trial_duration_s: 3.0
    lift_onset_s: [0.8, 1.2]
    lift_height_mm: 50.0
    no_lift_fraction: 0.01
    state_model: null     # profiles/p3_recovery.yaml: states calibrated to the paper's Weibulls

preprocess:
  # P1 §2.3.1. Rates are counts / bin width (Hz) before the sqrt; the soft-normalisation
  # offset is in the same units.
  co:
    bin_ms: 30
    align_event: move_onset_time
    condition_column: trial_type
    window_ms: [-500, 500]
    smooth_sigma_ms: 50
    sqrt: true
    min_rate_hz: 1.0
    resample_ms: 10
    average: true
    n_reaches: null
    soft_norm_offset_hz: 5.0
    mean_centre: true
    only_successful: true
    behavior: [hand_pos, hand_vel]
  rtt:
    bin_ms: 10
    align_event: start_time
    condition_column: trial_type
    window_ms: [0, null]   # crop every four-reach trial to the shortest one
    smooth_sigma_ms: 50
    sqrt: true
    min_rate_hz: 1.0
    resample_ms: null
    average: false
    n_reaches: 4
    soft_norm_offset_hz: 5.0
    mean_centre: true
    only_successful: true
    behavior: [hand_pos, hand_vel]
  dr:
    bin_ms: 10
    align_event: move_onset_time
    condition_column: trial_type
    window_ms: [-1300, 1000]
    smooth_sigma_ms: 50
    sqrt: true
    min_rate_hz: 1.0
    resample_ms: null
    average: true
    n_reaches: null
    soft_norm_offset_hz: 5.0
    mean_centre: true
    only_successful: true
    behavior: [hand_pos, hand_vel]
  cycling:
    # P2 §3.1.1: Gaussian filtering (20 ms SD), trial average per speed
    bin_ms: 10
    align_event: move_onset_time
    condition_column: trial_type
    window_ms: [0, 2000]
    smooth_sigma_ms: 20
    sqrt: false
    min_rate_hz: 1.0
    resample_ms: null
    average: true
    n_reaches: null
    soft_norm_offset_hz: null
    mean_centre: false
    only_successful: true
    behavior: [hand_pos, hand_vel, emg]

analysis:
  # P1 §2.3.2-2.3.5
  jpca: {n_pcs: 12, epoch_ms: [-280, 220], subtract_cross_condition_mean: false,
         soft_normalise: false}
  cca: {n_components: 10, epoch_ms: null}
  # the settings that reproduce the authors' DSA numbers (SPEC.md)
  dsa: {n_delays: 5, delay_interval: 2, rank: 10, score_method: angular, seed: 0, epoch_ms: null}
  bootstrap: {n_boot: 10000, confidence_level: 0.95, seed: 0}

figures:
  pca_trajectories:
    n_components: 2

cross_paradigm:
  # Every model of P1 and P2 on the same recordings with the same metrics (README, "Across
  # paradigms"): analysis.cca and analysis.dsa as P1 scores, musim.analysis's Procrustes and
  # ridge settings as P2 scores, beside each recording's split-half ceiling and untrained networks.
  windows_s: {co: [null, null], cycling: [null, null]}   # s on the recordings' time axes
  lra_mode: leave_one_condition_out   # LRA R² on held-out conditions
  untrained_of: sr_dense              # the untrained E/I RNN: this model's initial weights
  alpha: 0.05                         # Holm over the family pairs of a metric

pretrain:
  # P1 (Bu et al. 2026): E/I RNN controllers of MotorNet's arm26, pretrained on reaching and
  # compared with the monkey recordings. Every model of the stage: motorloop.pretrain.registry.
  seed: 0
  model:
    n_units: 100
    frac_exc: 0.8
    tau_s: 0.05
    dt_s: 0.01
    sigma_rec: 0.15
    # The paper's text writes sqrt(2/alpha) ("song"); the authors' code uses sqrt(2 alpha)
    # ("authors": RevuBu/Pretrained_RNN model/rnn.py: RNNCell.forward). Why not "song":
    # docs/measurements.md (p1); every deviation from the paper: docs/deviations.md.
    noise_scaling: authors
    # paper 0.10 (authors' code 0.01: training/params.py: default_params)
    feedback_noise: 0.01
    spectral_radius: 1.5
    # Initial readout bias; paper 0.6 (why not: docs/measurements.md, p1), authors' code -0.6
    # (model/rnn.py: RNNCell.__init__). -5 (our choice: MotorNet's policy default) starts the
    # arm relaxed.
    b_out_init: -5.0
    h0_std: 0.1
    enforce_dale: true
    task_hidden: 64
    task_outputs: 12
  tasks:
    speeds_m_s: [0.25, 0.4, 0.5]          # motor-vigor inputs (mean reach speed)
    distance_range_m: [0.05, 0.35]
    # authors' code (tasks/grid_reach.py: BasicTask.genJointset); gives 25/15/8 grid points
    shoulder_range_deg: [10.0, 120.0]
    elbow_range_deg: [20.0, 140.0]
    densities: {dense: 15.0, moderate: 20.0, sparse: 25.0}   # joint-grid step dtheta (deg)
    catch_fraction: 0.1
    timing: {target_on_s: [0.1, 0.3], delay_s: [0.3, 0.6], hold_s: 0.1}
    co_single: {centres_joint_deg: [[38.0, 113.3]], radii_m: [0.12], n_directions: 8, reach_s: 0.4}
    co_multi:
      centres_joint_deg: [[38.0, 113.3], [55.0, 105.0], [30.0, 110.0], [45.0, 120.0]]
      radii_m: [0.06, 0.08, 0.10]
      n_directions: 8
      reach_s: 0.4
    rtt: {n_targets: 3, distance_range_m: [0.05, 0.15], speed_m_s: 0.4, gap_s: 0.0}
    dr_single: {centres_joint_deg: [[38.0, 113.3]], radii_m: [0.12], angle_intervals_deg: [60.0],
                reach_s: 0.3}
    dr_multi:   # 2 centres x 2 radii x 4 intervals = 16 configurations
      centres_joint_deg: [[38.0, 113.3], [55.0, 105.0]]
      radii_m: [0.08, 0.12]
      angle_intervals_deg: [45.0, 60.0, 90.0, 120.0]
      reach_s: 0.3
  training:
    lr: 1.0e-3                # Adam step size; paper 1e-4 (docs/measurements.md, p1)
    grad_clip: 1.0
    checkpoint_every: 25
    # models of one architecture and budget train together, stacked (registry.training_groups)
    max_group_size: 8
    position_window: after_movement
    muscle_loss: l2
    # Table 2: loss weights per task column
    weights:
      sr: {position: 1.0e+2, hold: 5.0e+2, trajectory: 1.0e+3, velocity: 5.0e+2, jerk: 1.0e+3, muscle: 1.0e-2}
      co: {position: 1.0e+2, hold: 5.0e+2, trajectory: 1.0e+3, velocity: 5.0e+2, jerk: 1.0e+3, muscle: 1.0e-2}
      rtt: {position: 1.0e+2, hold: 0.0, trajectory: 0.0, velocity: 1.0e+2, jerk: 1.0e+4, muscle: 1.0e-2}
      dr: {position: 1.0e+2, hold: 3.0e+2, trajectory: 1.0e+3, velocity: 5.0e+2, jerk: 1.0e+1, muscle: 1.0e-2}
    # Batches and trials per batch per task; the models of one table or figure share them
    # (Table 3 and Fig. 5: grid, co_single, co_multi; Table 4: rtt; Fig. 7: dr_*), so that
    # they differ in what they were trained on, not in how long (paper: 20 000 SR/CO, 5 000
    # RTT, 10 000 DR batches of all grid trials, 80 / 960 CO single / multi, 128 RTT, 30 DR;
    # docs/deviations.md)
    tasks:
      grid: {n_batches: 2000, batch_size: 64}
      co_single: {n_batches: 2000, batch_size: 64}
      co_multi: {n_batches: 2000, batch_size: 64}
      rtt: {n_batches: 1000, batch_size: 64}
      dr_single: {n_batches: 1000, batch_size: 64}
      dr_multi: {n_batches: 1000, batch_size: 64}
  # Models that start from a committed checkpoint this workflow trained with these settings
  # (every model of the stage; workflow/checkpoints/pretrain/README.md: command, time, sha256)
  # and train `pretrained_batches` more. use_pretrained: false trains them here instead.
  use_pretrained: true
  pretrained:
    sr_dense: workflow/checkpoints/pretrain/sr_dense.pt
    sr_moderate: workflow/checkpoints/pretrain/sr_moderate.pt
    sr_sparse: workflow/checkpoints/pretrain/sr_sparse.pt
    sr_dense_n50: workflow/checkpoints/pretrain/sr_dense_n50.pt
    sr_dense_n200: workflow/checkpoints/pretrain/sr_dense_n200.pt
    co_single: workflow/checkpoints/pretrain/co_single.pt
    co_multi: workflow/checkpoints/pretrain/co_multi.pt
    co_tuned: workflow/checkpoints/pretrain/co_tuned.pt
    rtt_sr_dense_s0: workflow/checkpoints/pretrain/rtt_sr_dense_s0.pt
    rtt_sr_moderate_s0: workflow/checkpoints/pretrain/rtt_sr_moderate_s0.pt
    rtt_sr_sparse_s0: workflow/checkpoints/pretrain/rtt_sr_sparse_s0.pt
    rtt_scratch_s0: workflow/checkpoints/pretrain/rtt_scratch_s0.pt
    rtt_sr_dense_s1: workflow/checkpoints/pretrain/rtt_sr_dense_s1.pt
    rtt_sr_moderate_s1: workflow/checkpoints/pretrain/rtt_sr_moderate_s1.pt
    rtt_sr_sparse_s1: workflow/checkpoints/pretrain/rtt_sr_sparse_s1.pt
    rtt_scratch_s1: workflow/checkpoints/pretrain/rtt_scratch_s1.pt
    dr_single_sr_dense: workflow/checkpoints/pretrain/dr_single_sr_dense.pt
    dr_single_sr_moderate: workflow/checkpoints/pretrain/dr_single_sr_moderate.pt
    dr_single_sr_sparse: workflow/checkpoints/pretrain/dr_single_sr_sparse.pt
    dr_single_scratch: workflow/checkpoints/pretrain/dr_single_scratch.pt
    dr_multi_sr_dense: workflow/checkpoints/pretrain/dr_multi_sr_dense.pt
    dr_multi_sr_moderate: workflow/checkpoints/pretrain/dr_multi_sr_moderate.pt
    dr_multi_sr_sparse: workflow/checkpoints/pretrain/dr_multi_sr_sparse.pt
    dr_multi_scratch: workflow/checkpoints/pretrain/dr_multi_scratch.pt
    co_from_dr_single: workflow/checkpoints/pretrain/co_from_dr_single.pt
    co_from_dr_multi: workflow/checkpoints/pretrain/co_from_dr_multi.pt
  pretrained_batches: 0
  sizes: [50, 100, 200]       # Fig. 5 model sizes
  n_seeds: 2                  # Table 4 (paper: 10)
  # Holm's family-wise error rate (P1 §2.3.5), and the flags of decisions whose bootstrap p
  # lies within near_alpha_se Monte-Carlo standard errors of it (tables: near_alpha)
  statistics: {alpha: 0.05, near_alpha_se: 2.0}
  # activity statistics of every model and recorded session (tables/activity_stats.csv; our
  # thresholds, not the paper's): silent below 1 % of the largest unit sd; saturated when half
  # the samples have |state| >= 0.9
  activity_stats: {silent_relative_sd: 0.01, saturation_level: 0.9, saturated_time_fraction: 0.5}
  evaluation:
    n_random: 200               # held-out random reaches
    cartesian_spacing_m: 0.1
    # test trials start 1 s before GO so that the recorded windows fit before movement onset
    timing: {target_on_s: [1.0, 1.0], delay_s: [0.45, 0.45], hold_s: 0.3}
    # activity windows around the first movement onset, as the recordings are preprocessed
    windows_s: {co: [-0.5, 0.5], dr: [-1.3, 1.0]}
    step_s: 0.01
    onset_threshold: 0.1        # movement onset: speed above this fraction of the peak
    rtt_sequences: 16
    # the recorded DR conditions: 8 first targets, second target +-90 deg on the same ring
    dr_conditions: {centre_joint_deg: [38.0, 113.3], radius_m: 0.08, n_directions: 8,
                    separations_deg: [90.0, -90.0], reach_s: 0.3}

musim:
  # P2 (Almani et al., µSim): a controller (FF 256 tanh -> RNN 256 tanh -> muscle excitations)
  # trained by SAC to make a MuJoCo arm's hand track the recorded cycling kinematics.
  # profiles/paper.yaml has the paper's values; each method change below says why.
  session: D_cycling          # the preprocessed cycling session (preprocess.cycling) to track
  env:
    # the paper's macaque arm (38-39 muscles) is not shipped: MotorNet's arm26 geometry in MJCF
    # (a deviation: README, P2; profiles/paper.yaml takes your MJCF, profiles/myoarm.yaml runs
    # MyoSuite's MyoArm). A model is a built-in name or an MJCF path; these optional keys (in
    # the schema, absent here: the committed controllers' metadata lists the block key for key)
    # adapt it to any body: hand (a site or a body; default hand, then fingertip), axes (the
    # task plane, default [0, 1]), centre (3 numbers, or auto: the middle of the reachable
    # workspace; default the home hand), locked_joints, workspace_samples (16384),
    # workspace_seed (0), kinematics_dt_ms (the recordings'), timestep_ms (the model's),
    # max_episode_steps (the whole path).
    model: arm26
    # The reference code's reward (sum over x, y of reward_base^-|d|), not the paper's
    # exp(-w_d |d|): the one the SAC bench tried (docs/measurements.md, musim).
    reward: musim
    w_d: 5.0                  # the paper's exponential reward; used when reward: exponential
    reward_base: 1000.0
    reset_pose: on_path       # the hand starts on the path's first point (reference code)
    # The reference code ends an episode when the hand is more than 8 cm from the target (the
    # paper says nothing: null). Used by the bench (docs/measurements.md, musim).
    terminate_distance: 0.08
    delay_ms: 0.0             # the main experiments; 60 ms is the paper's delay experiment
    frame_skip: 5             # 5 x 2 ms physics steps: 10 ms control, the recordings' bins
    kinematics_units: mm
    scale: 1.0                # the recorded size (40 mm radius); centred on the home hand
    channels:                 # observation channels (P2 §3.6); task: the speed scalar
      muscle_activation: true
      muscle_length: true
      muscle_velocity: true
      joint_angle: true
      joint_velocity: true
      hand_position: true
      hand_velocity: true
      target_position: true
      target_velocity: true
      hand_target_difference: true
      task: true
  task:
    # Indices (condition order = recorded speed order, 0.5 .. 2.6 Hz) of the 4 training speeds
    # (the paper trains 4 of 8 and does not say which): 0.5, 0.8, 1.4, 1.7 Hz. The others are
    # tested: 1.1 Hz lies between training speeds (interpolated), 2.0-2.6 Hz above them
    # (extrapolated); the split of each speed follows from this list.
    train_speeds: [0, 1, 3, 4]
    speeds_hz: null           # speed of each condition (the task scalar); null: synth.layouts
  sac:
    # Sizes and step sizes are ours (default profile); the paper's are in profiles/paper.yaml.
    # What these settings gave: docs/measurements.md (musim).
    n_rounds: 400             # a round: one episode per env, then updates_per_round updates
    n_envs: 4
    updates_per_round: 20
    batch_episodes: 4         # whole episodes per update (reference code 8)
    buffer_episodes: 1000
    gamma: 0.99
    tau: 0.02                 # Polyak rate (reference code 0.005; chosen on the bench)
    lr: 1.0e-3                # Adam (reference code 3e-4)
    init_temperature: 0.05    # initial SAC temperature (reference code 1; chosen on the bench)
    # The reference code's feed-forward twin critic, not the paper's two RNN layers (the bench
    # comparison: docs/measurements.md, musim).
    critic: feedforward
    n_ff: 256
    n_rnn: 256
    critic_hidden: 256
    l2_weight: 0.001          # neural constraints (P2 §3.12): alpha
    rate_weight: 0.01         # beta
    dynamics_weight: 0.1      # zeta
    nusim_weight: 1.0e+4      # ηµSim (§3.13); used only when unit recordings constrain the RNN
    seed: 0
    checkpoint_every: 25
    log_every: 25
    eval_every: 25            # rounds between deterministic evaluations (training curves)
    # The controller kept: the last round's (the paper does not say). Not "best", the evaluated
    # policy with the lowest MSE on the training speeds: those evaluations are the deterministic
    # runs on the training speeds that kinematics.csv and delay.csv report, so the kept number
    # would be the best of many draws of a swinging evaluation (µSim, kept so before: 3.87 cm²,
    # 17.3 the median of its 16 evaluations). The tables give the median and the last
    # evaluations beside the kept one (musim.evaluations).
    keep: last
    critic_input: observation # what the critics read: the policy's observation, or state
    delay_ramp_start: null    # delay curriculum start round; null: the full delay from round 0
    delay_ramp_rounds: 1      # rounds per added control step of delay (delay_ramp_start)
  # The controllers the stage trains, each the musim.env and musim.sac above with these changes:
  # µSim itself, ηµSim (§2.3, §3.13: RNN units follow the recorded neurons, musim.nusim) and the
  # delay experiment (§2.6: the whole observation 60 ms old).
  # The delayed controller does not learn the task when trained like µSim with the delay from
  # the start (docs/measurements.md, musim): its training episodes end after a few steps. It is
  # trained differently, not with another model, task or loss (workflow/checkpoints/musim/README.md
  # has what was tried): its critics read the present, undelayed state (they only train the policy, which sees the 60 ms old
  # observation); a curriculum, µSim's training without delay for 150 rounds, then 10 ms more
  # every 100 rounds up to 60 ms at round 650; episodes end at 25 cm from the target, not 8;
  # 2000 rounds.
  controllers:
    musim: {}
    nusim: {nusim: true}
    musim_delay:
      env: {delay_ms: 60.0, terminate_distance: 0.25}
      sac: {critic_input: state, delay_ramp_start: 150, delay_ramp_rounds: 100, n_rounds: 2000}
  evaluations:
    # Beside each kept controller, kinematics.csv and delay.csv give the median of its training
    # evaluations and the mean of the last last_k; it solved the task when more than half of
    # those last_k are below the hand held still (motorloop.musim.evaluations).
    last_k: 8
  nusim:
    # The recorded neurons (all of the session's, null, or the first n) follow the first RNN units
    # on the training speeds, each scaled to [0, 1] over them (min-max: the RNN's rates are tanh
    # outputs, the recordings in Hz).
    n_units: null
  # The default run loads controllers this workflow trained with exactly these settings
  # (workflow/checkpoints/musim/README.md) instead of training them; use_pretrained: false
  # trains them here.
  use_pretrained: true
  pretrained:
    musim: workflow/checkpoints/musim/musim.pt
    nusim: workflow/checkpoints/musim/nusim.pt
    musim_delay: workflow/checkpoints/musim/musim_delay.pt
  # The policy each committed file holds: µSim's and ηµSim's are their last round's (keep: last);
  # the delayed controller's was kept at its best evaluation on the training speeds (keep: best)
  # and is not retrained with keep: last yet; a run that loads one reports it with this keep,
  # whatever musim.sac.keep says (README there). Its tables give the median and the last
  # evaluations beside the kept one.
  pretrained_keep: {musim: last, nusim: last, musim_delay: best}
  openloop:
    # P2 §2.2 baseline 1: the goal-driven open-loop RNN (refs. [20, 21]) trained to turn the speed
    # scalar (the task input µSim sees, Hz) into the recorded EMG of the training speeds
    # (train_openloop). The paper gives no size or training settings for it: 256 tanh units as
    # the µSim RNN, and the µSim constraints alpha, beta (§3.12, after ref. [21]).
    n_hidden: 256
    # Leaky units (ms); with tau = one bin (a discrete RNN like µSim's) the network did not
    # learn the EMG from a constant input (docs/measurements.md, musim.openloop).
    tau_ms: 50.0
    # Initial recurrent weights N(0, gain^2 / n_hidden). 1.0 rather than 1.5 (a chaotic start)
    # for its better EMG on unseen speeds; the EMG alone decided, the neurons played no part
    # (docs/measurements.md, musim.openloop).
    gain: 1.0
    n_iterations: 1000        # full-batch Adam steps
    lr: 1.0e-3
    grad_clip: 1.0            # gradient-norm clip against exploding gradients over 200 steps
    l2_weight: 0.001          # alpha: L2 on input and output weights
    rate_weight: 0.01         # beta: mean squared rate
    seed: 0
    log_every: 50             # steps between points of the training curve
  analysis:
    # P2 §3.14-3.17, the paper's values: compare_musim, RNN activity vs the recorded neurons
    n_pcs: 10                 # CCA: PCs per side before CCA
    n_reconstructed: 3        # inverse CCA: top recorded PCs reconstructed from the RNN
    ridge_alpha: 5.0e-2       # LRA ridge penalty (leave-one-condition-out over speeds)
    procrustes_equalise: auto # PCA of the RNN to the neurons' count, or zero padding if fewer
    # LRA baselines (§2.2): recorded fields (condition, time, channel) side by side as predictors.
    # The open-loop goal-driven RNN (musim.openloop) is always compared too, as model openloop.
    baselines:
      emg: [emg]
      kinematics: [hand_pos, hand_vel]
  # Movement onset on the time axis of the recordings and of the simulations (which share it):
  # preprocess.cycling aligns every trial on move_onset_time, so onset is t = 0.
  onset_ms: 0.0
  jpca:
    # P2 §3.15, the paper's values and the authors' jPCA script: the top 4 PCs (the paper asks
    # them to hold >= 90 % of the variance: reported per fit, not enforced), fitted from onset to
    # 150 ms and to 620 ms after it, each unit divided by its range + 1, no cross-condition mean.
    # Each window is fitted on every speed alone and on all speeds pooled (jpca_musim).
    n_pcs: 4
    windows_ms: [150, 620]
    subtract_cross_condition_mean: false
    soft_norm_offset: 1.0     # in the units of the rates (RNN: tanh; recordings: Hz)
    min_pc_variance: 0.9      # flag in the table (meets_pc_variance), not a failure
    angle_bins: 24            # histogram of the state-derivative angles over (-pi, pi] (Fig. 2l)
  ellipses:
    # Fig. 2m, stacked elliptical trajectories (Saxena et al. 2022): each speed's complete
    # cycles after onset averaged per phase bin; speed axis = regression of the loop centres on
    # speed, plane = top 2 PCs of the loops around their centres (motorloop.analysis.ellipses).
    # Neither paper gives these numbers: 20 bins keep >= 1 sample per bin at 2.6 Hz and 10 ms.
    phase_bins: 20
    soft_norm_offset: 1.0     # the jPCA's normalisation, so both analyses see the same rates
  ablations:
    # P2 §2.6, Fig. 4 (ablate_musim, plot_p2_fig4): a trained controller run with parts of it
    # removed at test time, on every recorded speed. The paper ablates the ηµSim controller.
    controller: nusim         # results/p2_musim/models/{controller}.pt (musim.controllers)
    # ablation -> what it removes: observation channels (of musim.env.channels), fed 0 in their
    # slots for the whole episode (the paper's "eliminating"; 0 is what the policy gets from a
    # silent input), or `recurrent`: the RNN's W_hh set to 0 (its bias kept: it is a constant
    # drive, not a connection). The intact controller always runs too, as `intact`. Feedback
    # groups (§3.6 "visual and proprioceptive feedback"): proprioception = the muscles'
    # activation, length and velocity and the joints' angle and velocity; vision = the hand's
    # and the target's position and velocity and the hand - target difference.
    removed:
      recurrent: [recurrent]
      task: [task]            # the speed scalar
      proprioception: [muscle_activation, muscle_length, muscle_velocity, joint_angle,
                       joint_velocity]
      vision: [hand_position, hand_velocity, target_position, target_velocity,
               hand_target_difference]
      proprioception_vision: [muscle_activation, muscle_length, muscle_velocity, joint_angle,
                              joint_velocity, hand_position, hand_velocity, target_position,
                              target_velocity, hand_target_difference]
    # jPCA of each ablation: musim.jpca's PCs and windows from musim.onset_ms
    figure_speeds: [1, 6]     # Fig. 4 hand paths: 0.8 Hz (a training speed), 2.3 Hz (extrapolated)
  reaching:
    # P2 Fig. 5: µSim trained on the 8 centre-out reaches of one CO session (the paper's
    # reaching monkey is not the cycling one; here neither is), in the cycling stage's
    # environment (musim.env: model, reward, observation channels), so that the cycling µSim
    # observes the reaches exactly as it observed cycling.
    session: C_co_1           # the preprocessed centre-out session (preprocess.co)
    # The task scalar of every target. The target's path is observed (target position and
    # velocity, hand - target difference), so a reach needs no condition code, and one scalar
    # for 8 directions on a circle (e.g. index / 8) would put neighbouring targets 0 and 7 at
    # its two ends. 0 is the ablated task input (P2 Fig. 4): the cycling µSim, trained with
    # the speed (0.5-1.7 Hz) as its scalar, meets the reaches with its task input removed.
    task_value: 0.0
    # CCA, LRA and Procrustes on the movement period (P2 §3.16: LRA "for the movement period"):
    # s after movement onset, null = to the recordings' end (preprocess.co.window_ms)
    movement_window_s: [0.0, null]
    baselines:                # LRA models of the neurons from recorded fields (§2.3: kinematics)
      kinematics: [hand_pos, hand_vel]
    sac:
      # The sizes of the reaching run; everything else is musim.sac's (the same algorithm,
      # step sizes and widths as the cycling µSim). A reach is 100 steps, half a cycling
      # episode. Its time per round and its MSE at round 170: docs/measurements.md
      # (musim.reaching).
      n_rounds: 170
      # Rounds between deterministic evaluations, and between the policy snapshots kept as
      # further controllers: the sweep from random to trained over which Fig. 5e relates
      # Procrustes disparity to kinematic MSE (the paper trained several controllers).
      eval_every: 10

dtdm:
  # P3 (Mitchell et al. 2021): behaviour §2.4 and §3.1, DTDM §3.2, fMRI betas §2.5 and §3.3.
  # The filter of the lift kinematics is lift_filter (below).
  grasp: unconstrained    # grasp type analysed (lift table column grasp)
  lift: {threshold_mm: 1.0, min_samples: 20, window_s: 0.25, error_deg: 5.0}
  block_trials: 20        # trials per block; the conditions below are trial_in_block ranges
  conditions:
    pre_2_4: {group: pre, trials: [2, 4]}
    pre_5_7: {group: pre, trials: [5, 7]}
    pre_8_10: {group: pre, trials: [8, 10]}
    rot_11: {group: rot, trials: [11, 11]}
    post_12_14: {group: post, trials: [12, 14]}
    post_15_17: {group: post, trials: [15, 17]}
    post_18_20: {group: post, trials: [18, 20]}
  min_trials: {prepost: 3, rot: 2}   # valid trials a subject needs for its own W_i and W_e
  state_histogram_bins: 30
  distance_histogram_bins: 40
  anderson_darling: {n_resamples: 999, n_repeats: 1000}   # permutations; bootstrap resamples
  weibull_gof: {n_mc_samples: 999}
  max_test_samples: 500   # distances per set entering the AD tests of distance distributions
  # intervals of the statistics the paper reports (stats.csv ci_low, ci_high, within_ci):
  # subjects resampled with replacement; not a paper setting (the paper gives no intervals)
  bootstrap: {n_boot: 200, confidence_level: 0.95}
  cvar_alpha: 0.1         # lower tail of the reward = largest 10 % of distances
  seed: 0                 # seeds every resampling of the P3 stage
  betas_source: table     # table: data.betas (or the built-in table); nifti: the images below
  nifti:                  # SPM-style beta images + label atlas; null: the built-in images
    manifest: null        # TSV: subject, run, condition, fir_bin, image[, volume]
    atlas: null           # integer label NIfTI
    labels: null          # TSV: index, name
  betas:
    n_fir_bins: 17
    fir_bin_s: 0.4
    pre_lift_onset_bin: 0   # the FIR window starts with the pre-lift event ...
    lift_onset_bin: 3       # ... and lift onset falls at the start of bin 3
    pre_lift_bins: [0, 1]
    hrf: [6, 16, 1, 1, 6, 0, 32]   # SPM canonical double gamma
    hrf_microtime: 16
    lift_threshold: 0.5     # lift bins: P(lift | bin) above this (paper: bins 15-16)
    n_features: 10          # treelet features K
    pca_fraction: 0.5       # Fig 2: PCs needed for this fraction of the variance
    # ROI labels are "<structure> L" and "<structure> R": every Juelich-atlas sub-area of the
    # paper's eight structures (AIPS, cerebellum, insula, 4a, 4p, parietal operculum, S1, SPL)
    sensorimotor_structures:
      - GM Anterior intra-parietal sulcus hIP1
      - GM Anterior intra-parietal sulcus hIP2
      - GM Anterior intra-parietal sulcus hIP3
      - GM Cerebellum
      - GM Insula Id1
      - GM Insula Ig1
      - GM Insula Ig2
      - GM Primary motor cortex BA4a
      - GM Primary motor cortex BA4p
      - GM Secondary somatosensory cortex / Parietal operculum OP1
      - GM Secondary somatosensory cortex / Parietal operculum OP2
      - GM Secondary somatosensory cortex / Parietal operculum OP3
      - GM Secondary somatosensory cortex / Parietal operculum OP4
      - GM Primary somatosensory cortex BA1
      - GM Primary somatosensory cortex BA2
      - GM Primary somatosensory cortex BA3a
      - GM Primary somatosensory cortex BA3b
      - GM Superior parietal lobule 5Ci
      - GM Superior parietal lobule 5L
      - GM Superior parietal lobule 5M
      - GM Superior parietal lobule 7A
      - GM Superior parietal lobule 7M
      - GM Superior parietal lobule 7P
      - GM Superior parietal lobule 7PC
  relations: {ransac_seed: 0, max_trials: 1000, residual_threshold: null}
  figures:
    fig6: {bins: [0, 15]}   # FIR bins of the Weibull panels
    fig7: {subjects: null}  # two subjects to show; null = nearest the 25th/75th DTDM percentiles
  lift_filter:
    # P3 §2.4: Butterworth low-pass of the lift kinematics (height, roll)
    rate_hz: 150.0    # sampling rate of the lift kinematics (Hz)
    order: 4
    cutoff_hz: 5.0    # Hz
  robot:
    # P3 §2.6, §3.4. Default profile: priors by behaviour cloning (SPEC decision) and fewer trials.
    seed: 0                    # seeds the prior policies
    adaptation_seeds: [0, 1, 2]   # one adaptation run per seed (parallel jobs); mean and CI over them
    confidence_level: 0.95
    env:
      block_half_size_m: [0.12, 0.025, 0.025]   # elongated along x; fingers close along y
      block_mass_kg: 2.0                         # FetchPickAndPlace block
      torsional_friction: 0.005                  # FetchPickAndPlace block
      com_pre_m: 0.0
      com_post_m: 0.08
      obj_range_m: 0.03
      start_offset_m: [-0.04, 0.0]
      lift_height_m: 0.1
      success_height_m: 0.05                     # subjects lift 5 cm
      episode_steps: 30
    priors:
      method: behaviour_cloning                  # paper: ddpg_her (profiles/paper.yaml)
      n_demo_episodes: 80
      demo_noise_std: 0.1
      foreign_fraction: 0.3
      bc_steps: 3000
      bc_batch_size: 256
      bc_lr: 1.0e-3
      hidden: 128
      n_eval_episodes: 20
      ddpg_her:                                  # used by method ddpg_her only; schema defaults
        total_timesteps: 1000000
        learning_starts: 1000
        learning_rate: 1.0e-3
        buffer_size: 1000000
        batch_size: 256
        gamma: 0.95
        tau: 0.05
        train_freq_episodes: 2
        gradient_steps: 40
        n_sampled_goal: 4
        goal_selection_strategy: future
        action_noise_std: 0.2
        net_arch: [256, 256, 256]
        distance_threshold_m: 0.05
        roll_tolerance_deg: 5.0
        norm_episodes: 10
    model: {hidden: 256, n_layers: 3, lr: 1.0e-3, batch_size: 256, buffer_capacity: 1000000}
    mpc: {n_candidates: 500, horizon: 15, lift_weight: 0.5}   # lift_weight 0 = pure |roll| cost
    adaptation:
      n_warmup_trials: 30
      n_pre_trials: 20          # paper: about 400 trials before the switch
      n_post_trials: 30
      updates_per_trial: 30
      arms: [none, mse, dtdm]
      replay: since_switch
      reset_optimizer: true
      reference_trials: 10
      adapt_window: 5
      adapt_tolerance: 0.1

