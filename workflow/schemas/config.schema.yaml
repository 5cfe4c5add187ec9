$schema: "https://json-schema.org/draft/2020-12/schema"
title: motorloop configuration
description: >
  Configuration of the motorloop workflow. config.yaml holds the default run; profiles/tiny.yaml
  and profiles/paper.yaml overlay it. Unknown keys are errors, so a typo cannot pass silently.
type: object
additionalProperties: false
required: [seed, device, data, synth, preprocess, analysis, figures, pretrain, musim, dtdm]

$defs:
  epoch:
    description: "[start, stop] in ms around the alignment event; null = the whole window"
    oneOf:
      - {type: "null"}
      - {type: array, items: {type: [number, "null"]}, minItems: 2, maxItems: 2}
  range:
    type: array
    items: {type: number}
    minItems: 2
    maxItems: 2
  joint_centres:
    type: array
    minItems: 1
    description: centres as [shoulder, elbow] joint angles (deg)
    items: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
  positive_list:
    type: array
    minItems: 1
    items: {type: number, exclusiveMinimum: 0}
  loss_weights:
    type: object
    additionalProperties: false
    description: weights of the composite loss terms (one Table 2 column)
    required: [position, hold, trajectory, velocity, jerk, muscle]
    properties:
      position: {type: number, minimum: 0, description: L1 distance to the target after each reach}
      hold: {type: number, minimum: 0, description: L1 distance to the start before GO}
      trajectory: {type: number, minimum: 0, description: MSE to the minimum-jerk position}
      velocity: {type: number, minimum: 0, description: MSE to the minimum-jerk velocity}
      jerk: {type: number, minimum: 0, description: squared second difference of the velocity}
      muscle: {type: number, minimum: 0, description: squared forces and force changes}
  training_block:
    type: object
    additionalProperties: false
    required: [n_batches, batch_size]
    properties:
      n_batches: {type: integer, minimum: 0, description: optimiser steps}
      batch_size: {type: [integer, "null"], minimum: 1, description: "trials per batch; null = every condition once (SR: all grid trials)"}
  co_layout:
    type: object
    additionalProperties: false
    description: centre-out targets around one or more centres (P1 §2.2)
    required: [centres_joint_deg, radii_m, n_directions, reach_s]
    properties:
      centres_joint_deg: {$ref: "#/$defs/joint_centres", description: "centres of the target rings as [shoulder, elbow] joint angles (deg)"}
      radii_m: {$ref: "#/$defs/positive_list", description: target distances from the centre (m)}
      n_directions: {type: integer, minimum: 2, description: targets per ring}
      reach_s: {type: number, exclusiveMinimum: 0, description: reach duration (s)}
  dr_layout:
    type: object
    additionalProperties: false
    description: double-reach configurations (P1 §2.2)
    required: [centres_joint_deg, radii_m, angle_intervals_deg, reach_s]
    properties:
      centres_joint_deg: {$ref: "#/$defs/joint_centres", description: "centres of the target rings as [shoulder, elbow] joint angles (deg)"}
      radii_m: {$ref: "#/$defs/positive_list", description: ring radii (m)}
      angle_intervals_deg: {$ref: "#/$defs/positive_list", description: "angle between neighbouring targets; divides 360"}
      reach_s: {type: number, exclusiveMinimum: 0, description: duration of each of the two reaches (s)}
  session_counts:
    type: object
    additionalProperties: false
    description: Sessions of one subject and their unit and trial counts (mean, sd; drawn per session).
    required: [n_sessions, units_mean, units_sd, trials_mean, trials_sd]
    properties:
      n_sessions: {type: integer, minimum: 0, description: number of sessions}
      units_mean: {type: number, minimum: 10, description: mean number of recorded units}
      units_sd: {type: number, minimum: 0, description: sd of the unit count across sessions}
      trials_mean: {type: number, minimum: 1, description: mean number of trials}
      trials_sd: {type: number, minimum: 0, description: sd of the trial count across sessions}
  subjects_of_task:
    type: object
    description: subject name -> session counts
    additionalProperties: {$ref: "#/$defs/session_counts"}
  preprocess_block:
    type: object
    additionalProperties: false
    description: Spike preprocessing of one task (P1 §2.3.1).
    required: [bin_ms, align_event, condition_column, window_ms]
    properties:
      bin_ms: {type: number, exclusiveMinimum: 0, description: spike-count bin width (ms)}
      align_event: {type: string, description: trial column with the alignment time (s)}
      condition_column: {type: string, description: trial column with the condition label}
      window_ms:
        type: array
        minItems: 2
        maxItems: 2
        items: {type: [number, "null"]}
        description: window around the event (ms); stop null = crop to the shortest trial (RTT)
      smooth_sigma_ms: {type: number, minimum: 0, description: "Gaussian smoothing kernel sd (ms; P1 50, P2 cycling 20)"}
      sqrt: {type: boolean, description: "square-root transform of the rates (P1 yes, P2 cycling no)"}
      min_rate_hz: {type: number, minimum: 0, default: 1.0, description: drop units whose mean rate over the session is under this (Hz)}
      resample_ms: {type: [number, "null"], exclusiveMinimum: 0, description: "cubic-spline resampling step (ms; P1 CO 10); null = keep the bins"}
      average: {type: boolean, description: trial-average per condition (false keeps trials)}
      n_reaches: {type: [integer, "null"], minimum: 1, description: "keep trials with exactly this many reaches (P1 RTT 4); null = all"}
      soft_norm_offset_hz: {type: [number, "null"], minimum: 0, description: "soft normalisation f / (range + offset) (Hz; P1 5); null = off"}
      mean_centre: {type: boolean, description: subtract each unit's mean after the normalisation}
      only_successful: {type: boolean, default: true, description: exclude trials whose success column is false}
      behavior:
        type: array
        items: {type: string}
        description: /processing/behavior series averaged like the rates (the cycling session also emg)

properties:
  profile:
    type: string
    minLength: 1
    default: default
    description: >
      name of the settings a run used (default, tiny, paper, or your overlay's), shown in the
      captions of snakemake --report; no rule reads it
  seed: {type: integer, minimum: 0, description: seeds every built-in data generator (each item gets its own stream)}
  device: {type: string, pattern: "^(cpu|cuda(:[0-9]+)?)$", default: cpu,
           description: "torch device of the P1 rules that run a model (train_model, evaluate_behaviour,
             simulate_activity): cpu, cuda or cuda:N; results do not depend on it (random draws on
             the CPU, checkpoints saved on the CPU)"}
  data:
    type: object
    additionalProperties: false
    description: Where the raw data come from; empty/null means the built-in generators.
    properties:
      nwb:
        type: object
        default: {}
        description: "session name (e.g. C_co_1) -> NWB file (NLB dandiset layout) replacing that built-in session"
        additionalProperties: {type: string}
      extra_sessions:
        type: object
        default: {}
        description: "further sessions of your own: name -> {path: NWB file, task, subject}"
        additionalProperties:
          type: object
          additionalProperties: false
          required: [path, task, subject]
          properties:
            path: {type: string, description: the session's NWB file}
            task: {type: string, enum: [co, rtt, dr, cycling], description: "the task, which picks its preprocess block (co, rtt, dr, cycling)"}
            subject: {type: string, description: subject name (as in the session counts of synth.sessions)}
      betas: {type: [string, "null"], default: null, description: "P3 tidy FIR beta table (TSV/CSV: subject, run, condition, fir_bin, roi, beta); null = built-in"}
      lift: {type: [string, "null"], default: null, description: "P3 tidy lift kinematics table (TSV/CSV, 150 Hz traces with trial metadata); null = built-in"}
      musim:
        type: object
        additionalProperties: false
        description: "P2 on µSim's own data format instead of the built-in cycling session (motorloop.io.musim_data): 'train' conditions are trained, 'test' ones tested; kinematics and neural null = the cycling session musim.session"
        properties:
          kinematics: {type: [string, "null"], minLength: 1, default: null, description: "pickle {'marker_names': [...], 'train': {condition: array (n_markers, 3, T)}, 'test': {...}}, each axis normalised to [-1, 1], an unused axis all NaN (null: not used)"}
          neural: {type: [string, "null"], minLength: 1, default: null, description: "pickle {'train': {condition: array (T, n_units)}, 'test': {...}}: firing rates on the kinematics' time base (null: not used)"}
          marker: {type: [string, "null"], default: null, description: "the marker the hand tracks (null: the first of marker_names)"}
          scale_mm: {type: number, exclusiveMinimum: 0, default: 40.0, description: "mm per normalised unit: [-1, 1] spans 8 cm at 40, the built-in cycling circles"}
          time_step_s: {type: number, exclusiveMinimum: 0, default: 0.01, description: "the files' time base, s per sample (µSim's 10 ms control step)"}
          units: {type: [array, "null"], items: {type: integer, minimum: 0}, minItems: 1, default: null, description: "recorded units kept (indices into n_units; null: all): the ones ηµSim is constrained by and the comparisons use"}
          task_values: {type: [object, "null"], additionalProperties: {type: number}, default: null, description: "condition -> the task scalar the controller sees (null: the condition's name if every name is a number, else its index, train conditions first)"}
  synth:
    type: object
    additionalProperties: false
    description: Built-in data generators (ground truth known).
    properties:
      latent:
        type: object
        additionalProperties: false
        description: latent dynamics of the synthetic populations
        properties:
          rotation_hz: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 1, description: rotation frequency of each latent plane}
          decay_per_s: {type: number, minimum: 0, description: "decay rate of the rotation after it starts (1/s)"}
          prep_tau_s: {type: number, exclusiveMinimum: 0, description: "time constant of the approach to the preparatory state (s)"}
          lead_s: {type: number, minimum: 0, description: "how long before movement onset the rotation starts (s)"}
          prep_radius: {type: number, exclusiveMinimum: 0, description: "norm of the preparatory state in each plane (latent units)"}
          cis_amplitude: {type: number, minimum: 0, description: "peak of the condition-invariant signal around movement onset (latent units)"}
      population:
        type: object
        additionalProperties: false
        description: unit rates and tuning
        properties:
          median_rate_hz: {type: number, exclusiveMinimum: 0, description: "median baseline firing rate of the units (Hz; log-normal across units)"}
          rate_log_sd: {type: number, minimum: 0, description: "sd of the log baseline rate across units"}
          loading_scale: {type: number, minimum: 0, description: "scale of the random loadings of the units on the latents (rates = baseline x exp(loadings z))"}
          low_rate_fraction: {type: number, minimum: 0, maximum: 1, description: "fraction of untuned units firing at low_rate_hz (dropped by preprocess min_rate_hz)"}
          low_rate_hz: {type: number, minimum: 0, description: "rate of those untuned units (Hz)"}
      sessions:
        type: object
        additionalProperties: false
        description: task -> subject -> session counts
        properties:
          co: {$ref: "#/$defs/subjects_of_task", description: "centre-out sessions (P1 §2.3.1: monkeys C and M, 5 sessions each): subject -> session counts"}
          rtt: {$ref: "#/$defs/subjects_of_task", description: "random-target-touch sessions (P1: 1 session, 61 units, 140 trials): subject -> session counts"}
          dr: {$ref: "#/$defs/subjects_of_task", description: "double-reach sessions (P1: 118 units, 739 trials): subject -> session counts"}
          cycling: {$ref: "#/$defs/subjects_of_task", description: "cycling sessions (P2 §3.1.1): subject -> session counts"}
      layouts:
        type: object
        additionalProperties: false
        description: trial layout of each task
        properties:
          co:
            type: object
            additionalProperties: false
            properties:
              n_targets: {type: integer, minimum: 1, description: "targets evenly spaced on the circle"}
              radius_mm: {type: number, exclusiveMinimum: 0, description: "target distance from the centre (mm)"}
              reach_s: {type: number, exclusiveMinimum: 0, description: "reach duration (s)"}
              pre_s: {type: number, minimum: 0, description: "time from trial start to target onset (s)"}
              delay_s: {$ref: "#/$defs/range", description: "[min, max] of the uniform target-to-GO delay (s)"}
              reaction_s: {$ref: "#/$defs/range", description: "[min, max] of the uniform GO-to-movement-onset time (s)"}
              post_s: {type: number, minimum: 0, description: "time from movement onset to trial end (s)"}
          rtt:
            type: object
            additionalProperties: false
            properties:
              workspace_mm: {type: number, exclusiveMinimum: 0, description: "side of the square workspace the targets stay in (mm)"}
              target_distance_mm: {$ref: "#/$defs/range", description: "[min, max] distance of each target from the previous position (mm)"}
              reaches_per_trial: {type: array, items: {type: integer, minimum: 1}, minItems: 1, description: "possible numbers of reaches in a trial"}
              reaches_probability: {type: array, items: {type: number, minimum: 0}, minItems: 1, description: "probability of each entry of reaches_per_trial (sums to 1)"}
              reach_s: {type: number, exclusiveMinimum: 0, description: "duration of each reach (s)"}
              pre_s: {type: number, minimum: 0, description: "time from trial start to the first target (s)"}
              reaction_s: {$ref: "#/$defs/range", description: "[min, max] of the uniform target-to-movement-onset time of each reach (s)"}
              post_s: {type: number, minimum: 0, description: "time from the last reach to trial end (s)"}
          dr:
            type: object
            additionalProperties: false
            properties:
              n_directions: {type: integer, minimum: 1, description: "first-reach directions evenly spaced on the circle"}
              separations_deg: {type: array, items: {type: number}, minItems: 1, description: "angle of the second reach relative to the first (deg); configurations = n_directions x these"}
              radius_mm: {type: number, exclusiveMinimum: 0, description: "length of each reach (mm)"}
              reach_s: {type: number, exclusiveMinimum: 0, description: "duration of each of the two reaches (s)"}
              pause_s: {$ref: "#/$defs/range", description: "[min, max] of the uniform pause between the two reaches (s)"}
              pre_s: {type: number, minimum: 0, description: "time from trial start to target onset (s)"}
              delay_s: {$ref: "#/$defs/range", description: "[min, max] of the uniform target-to-GO delay (s)"}
              reaction_s: {$ref: "#/$defs/range", description: "[min, max] of the uniform GO-to-first-movement time (s)"}
              post_s: {type: number, minimum: 0, description: "time from the second movement onset to trial end (s)"}
          cycling:
            type: object
            additionalProperties: false
            properties:
              speeds_hz: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 1, description: "cycling speed of each condition (Hz; P2: 8 speeds)"}
              radius_mm: {type: number, exclusiveMinimum: 0, description: "radius of the hand circle (mm)"}
              cycle_duration_s: {type: number, exclusiveMinimum: 0, description: "duration of the cycling in each trial (s)"}
              pre_s: {type: number, minimum: 0, description: "time from trial start to the earliest movement onset (s)"}
              reaction_s: {$ref: "#/$defs/range", description: "[min, max] of the uniform extra delay of movement onset (s)"}
              post_s: {type: number, minimum: 0, description: "time from the end of cycling to trial end (s)"}
              n_muscles: {type: integer, minimum: 1, description: "EMG channels recorded (behaviour series emg)"}
      subjects:
        type: object
        additionalProperties: false
        description: P3 subjects and their ground-truth adaptation
        properties:
          n_subjects: {type: integer, minimum: 1, description: "P3 subjects (paper 16)"}
          n_runs: {type: integer, minimum: 1, description: "scanned runs per subject (paper 6)"}
          jump_deg: {$ref: "#/$defs/range", description: "[min, max] of the uniform per-subject roll error after a centre-of-mass switch (deg)"}
          decay_trials: {$ref: "#/$defs/range", description: "[min, max] of the uniform per-subject decay of that error (trials)"}
          baseline_deg: {$ref: "#/$defs/range", description: "[min, max] of the uniform per-subject sd of the roll noise (deg)"}
      betas:
        type: object
        additionalProperties: false
        description: synthetic FIR betas
        properties:
          n_structures: {type: integer, minimum: 1, maximum: 62, description: "atlas structures simulated, sensorimotor ones first (Juelich: 62 bilateral)"}
          n_fir_bins: {type: integer, minimum: 1, description: "FIR bins per beta series (paper 17)"}
          fir_bin_s: {type: number, exclusiveMinimum: 0, description: "FIR bin width (s; paper 0.4)"}
          lift_bin: {type: integer, minimum: 0, description: "FIR bin at whose start lift onset falls"}
          reach_before_lift_s: {type: number, minimum: 0, description: "time from the reach response to lift onset (s)"}
          lift_amplitude: {type: number, description: "amplitude of the lift response (beta units)"}
          reach_amplitude: {type: number, description: "amplitude of the reach response (beta units)"}
          subject_sd: {type: number, minimum: 0, description: "sd of each subject's offset per ROI (beta units)"}
          noise_sd: {type: number, minimum: 0, description: "sd of the noise of each beta (beta units)"}
          rotation_effect: {type: number, description: "size of the extra response on rotation trials for a subject with the mean roll jump (beta units; with deviation_model: the subjects' mean size)"}
          deviation_model:
            description: "null (default): each subject's rotation deviation is proportional to its roll jump (synth.subjects); set (profiles/p3_recovery.yaml): it is sized from the subject's TDM, CVaR and DTDM errors, fitted as the P3 stage fits them from its lift states (results/p3_dtdm/behaviour/lift_states.nc, so the betas follow the lift data), so that the sizes have the given squared correlation with each error and mean / sd x sqrt(n_subjects) = |t| (motorloop.synth.betas.deviation_targets), a parameter-recovery design"
            default: null
            oneOf:
              - type: "null"
              - type: object
                additionalProperties: false
                required: [r2, t]
                properties:
                  r2:
                    type: object
                    additionalProperties: false
                    minProperties: 1
                    description: "error -> R² in [0, 1) of its relation to the sizes (paper §3.3, Fig 7: tdm 0.44, cvar 0.46, dtdm 0.55), reached exactly in the sample of subjects; an error left out gets the R² that its correlations with the others imply, and R² that the errors' own correlations rule out are refused"
                    properties:
                      tdm: {type: number, minimum: 0, exclusiveMaximum: 1}
                      cvar: {type: number, minimum: 0, exclusiveMaximum: 1}
                      dtdm: {type: number, minimum: 0, exclusiveMaximum: 1}
                  t: {type: number, exclusiveMaximum: 0, description: "paired t (ideal minus error) of the sizes across subjects, negative (paper §3.3: lift bins -8.74)"}
      lift:
        type: object
        additionalProperties: false
        description: synthetic lift kinematics
        properties:
          trials_per_run: {type: integer, minimum: 1, description: "trials per scanned run (paper 40)"}
          rate_hz: {type: number, exclusiveMinimum: 0, description: "sampling rate of the kinematics (Hz; paper 150)"}
          trial_duration_s: {type: number, exclusiveMinimum: 0, description: "length of each trial's traces (s)"}
          lift_onset_s: {$ref: "#/$defs/range", description: "[min, max] of the uniform lift onset within a trial (s)"}
          lift_height_mm: {type: number, exclusiveMinimum: 0, description: "height the object is lifted to (mm)"}
          no_lift_fraction: {type: number, minimum: 0, maximum: 1, description: "fraction of trials without a lift (excluded by the lift-onset rule and counted)"}
          state_model:
            description: "null (default): each subject's states follow its roll jump and adaptation (synth.subjects); set (profiles/p3_recovery.yaml): every state is drawn from distributions calibrated so that the ideal and error distances have the given Weibulls (motorloop.synth.lift.calibrate_state_model), a parameter-recovery design"
            default: null
            oneOf:
              - type: "null"
              - type: object
                additionalProperties: false
                required: [weibull_ideal, weibull_error, floor_deg]
                properties:
                  weibull_ideal: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 2, maxItems: 2, description: "(shape, scale) of the ideal distances (paper §3.1: 1.062, 2.047)"}
                  weibull_error: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 2, maxItems: 2, description: "(shape, scale) of the error distances (paper §3.1: 1.504, 4.947)"}
                  floor_deg: {type: number, minimum: 0, description: "smallest state (deg), above the measurement noise"}
                  state_a2: {type: ["number", "null"], exclusiveMinimum: 0, default: null, description: "null: no subject offsets; set: the A² of the pooled pre/post vs rotation states (paper §3.1: 89.2), reached by offsetting each subject's states by its own amount, solved at generator time (motorloop.synth.lift.calibrate_subject_offset)"}
                  prepost_scale_sd: {type: number, minimum: 0, default: 0.0, description: "spread (sd of the log) of the subjects' pre/post state scales: each subject's pre/post gamma draw is multiplied by exp(sd z_i), z_i evenly spaced normal quantiles (motorloop.synth.lift.subject_state_scales); 0: one scale for all. Subjects that differ in how variable their lifts are make their TDM, CVaR and DTDM errors less collinear"}
                  rot_scale_sd: {type: number, minimum: 0, default: 0.0, description: "the same for the rotation states: subjects that differ in the size of their errors after a switch"}
  preprocess:
    type: object
    additionalProperties: false
    description: spike preprocessing per task
    properties:
      co: {$ref: "#/$defs/preprocess_block", description: "centre-out sessions (P1 §2.3.1: 30 ms bins, -500 .. 500 ms around movement onset)"}
      rtt: {$ref: "#/$defs/preprocess_block", description: "random-target-touch sessions (P1 §2.3.1: 10 ms bins, four-reach trials)"}
      dr: {$ref: "#/$defs/preprocess_block", description: "double-reach sessions (P1 §2.3.1: 10 ms bins, -1300 .. 1000 ms)"}
      cycling: {$ref: "#/$defs/preprocess_block", description: "cycling sessions (P2 §3.1.1: 20 ms smoothing, trial average per speed)"}
  analysis:
    type: object
    additionalProperties: false
    description: population analyses (P1 §2.3.2-2.3.5); the same options drive `motorloop compare`
    properties:
      jpca:
        type: object
        additionalProperties: false
        properties:
          n_pcs: {type: integer, minimum: 2, multipleOf: 2, default: 12, description: "PCs the dynamics are fitted in (P1 12, Fig. 4 jPCA)"}
          epoch_ms: {$ref: "#/$defs/epoch", description: "[start, stop] around the alignment event (ms; P1 -280 .. 220 around movement onset); null = the whole window"}
          subtract_cross_condition_mean: {type: boolean, default: false, description: "remove the mean over conditions before PCA (P1: false, the mean is kept)"}
          soft_normalise: {type: boolean, default: false, description: "soft-normalise each unit again before jPCA (false: the preprocessing already did)"}
      cca:
        type: object
        additionalProperties: false
        properties:
          n_components: {type: integer, minimum: 1, default: 10, description: "PCs per dataset before CCA, and canonical correlations reported (P1 10; Fig. 4, 5, 7, Table 3)"}
          epoch_ms: {$ref: "#/$defs/epoch", description: "[start, stop] around the alignment event (ms); null = the whole window"}
      dsa:
        type: object
        additionalProperties: false
        properties:
          n_delays: {type: integer, minimum: 1, default: 5, description: "delays of the delay embedding (P1 Table 4 DSA: 5)"}
          delay_interval: {type: integer, minimum: 1, default: 2, description: "time bins between successive delays (2)"}
          rank: {type: integer, minimum: 1, default: 10, description: "rank of the DMD operator (10)"}
          score_method: {type: string, enum: [angular, euclidean], default: angular, description: "Procrustes distance over vector fields: angular (the authors' numbers) or euclidean"}
          seed: {type: integer, minimum: 0, default: 0, description: seed of the alignment's random starts}
          epoch_ms: {$ref: "#/$defs/epoch", description: "[start, stop] around the alignment event (ms); null = the whole window"}
      bootstrap:
        type: object
        additionalProperties: false
        properties:
          n_boot: {type: integer, minimum: 100, default: 10000, description: "session-level bootstrap resamples (P1 10 000; Tables 3, 4)"}
          confidence_level: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.95, description: "level of the percentile confidence intervals (P1 0.95)"}
          seed: {type: integer, minimum: 0, default: 0, description: seeds the bootstrap resampling}
  figures:
    type: object
    additionalProperties: false
    description: figures of the recorded sessions (results/neural/figures)
    properties:
      pca_trajectories:
        type: object
        additionalProperties: false
        description: PCA trajectories of each recorded session's condition averages
        properties:
          n_components: {type: integer, minimum: 2, default: 2, description: leading PCs drawn}
  cross_paradigm:
    type: object
    additionalProperties: false
    default: {}
    description: >-
      One table across P1 and P2 (results/cross_paradigm): every model of both papers on the
      recordings its paper scores, with CCA (analysis.cca), DSA (analysis.dsa), Procrustes and
      ridge LRA (musim.analysis), beside each recording's split-half ceiling and the untrained
      networks
    properties:
      windows_s:
        type: object
        additionalProperties: false
        default: {}
        description: >-
          per recorded task, the time window of every row on its recordings, [start, stop] in s
          on the recording's time axis (null = its first / last time point)
        properties:
          co:
            type: array
            items: {type: [number, "null"]}
            minItems: 2
            maxItems: 2
            default: [null, null]
            description: centre-out recordings (aligned to movement onset)
          cycling:
            type: array
            items: {type: [number, "null"]}
            minItems: 2
            maxItems: 2
            default: [null, null]
            description: the cycling recording that µSim tracks (musim.session)
      lra_mode:
        enum: [leave_one_condition_out, per_condition]
        default: leave_one_condition_out
        description: ridge LRA scored on held-out conditions, or fitted and scored per condition
      untrained_of:
        type: string
        default: sr_dense
        description: the P1 model whose initial weights (its own seed) give the untrained E/I RNN
      alpha:
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 1
        default: 0.05
        description: Holm's family-wise error rate over the family pairs of a metric
  pretrain:
    type: object
    additionalProperties: false
    description: P1 (Bu et al. 2026) pretrained E/I RNN controllers of MotorNet's arm26.
    required: [seed, model, tasks, training, pretrained, sizes, n_seeds, evaluation]
    properties:
      seed: {type: integer, minimum: 0, description: base seed of every model's weights and batches}
      model:
        type: object
        additionalProperties: false
        description: E/I RNN, task net and arm (P1 §2.1, Table 1)
        properties:
          n_units: {type: integer, minimum: 10, default: 100, description: RNN units N (80 % E)}
          frac_exc: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.8, description: "fraction of excitatory units (P1 0.8)"}
          tau_s: {type: number, exclusiveMinimum: 0, default: 0.05, description: unit time constant (s)}
          dt_s: {type: number, exclusiveMinimum: 0, default: 0.01, description: Euler step of RNN and arm (s)}
          sigma_rec: {type: number, minimum: 0, default: 0.15, description: recurrent noise sd in training}
          noise_scaling: {type: string, enum: [song, authors], default: authors, description: "recurrent-noise scaling: song, sqrt(2/alpha) (paper text), or authors, sqrt(2 alpha) (authors' code)"}
          feedback_noise: {type: number, minimum: 0, default: 0.01, description: "feedback noise sd in training (paper 0.10, authors' code 0.01)"}
          spectral_radius: {type: number, exclusiveMinimum: 0, default: 1.5, description: radius W_rec is rescaled to at init}
          b_out_init: {type: number, default: -5.0, description: "initial readout bias (paper 0.6; -5 is MotorNet's policy default)"}
          h0_std: {type: number, minimum: 0, default: 0.1, description: sd of the initial state in training}
          enforce_dale: {type: boolean, default: true, description: "project onto Dale's law after every step (false: at init only, as the authors' code)"}
          task_hidden: {type: integer, minimum: 1, default: 64, description: task-net hidden units}
          task_outputs: {type: integer, minimum: 1, default: 12, description: task-net outputs into the RNN}
      tasks:
        type: object
        additionalProperties: false
        description: reaching tasks (P1 §2.2)
        properties:
          speeds_m_s: {$ref: "#/$defs/positive_list", default: [0.25, 0.4, 0.5], description: motor-vigor levels (mean reach speed)}
          distance_range_m: {$ref: "#/$defs/range", default: [0.05, 0.35], description: start-target distances kept (m)}
          shoulder_range_deg: {$ref: "#/$defs/range", default: [10.0, 120.0], description: "[min, max] shoulder angle of the joint-space grid (deg; authors' code)"}
          elbow_range_deg: {$ref: "#/$defs/range", default: [20.0, 140.0], description: "[min, max] elbow angle of the joint-space grid (deg; authors' code)"}
          densities:
            type: object
            description: "SR model name suffix -> joint-grid step (deg); must include dense"
            additionalProperties: {type: number, exclusiveMinimum: 0}
            default: {dense: 15.0, moderate: 20.0, sparse: 25.0}
          catch_fraction: {type: number, minimum: 0, maximum: 1, default: 0.1, description: trials without GO}
          timing:
            type: object
            additionalProperties: false
            properties:
              target_on_s: {$ref: "#/$defs/range", default: [0.1, 0.3], description: target onset range (s)}
              delay_s: {$ref: "#/$defs/range", default: [0.3, 0.6], description: target-to-GO delay range (s)}
              hold_s: {type: number, minimum: 0, default: 0.1, description: hold after the last reach (s)}
          co_single: {$ref: "#/$defs/co_layout", description: "CO Single: one centre, one radius"}
          co_multi: {$ref: "#/$defs/co_layout", description: "CO Multi: 4 centres x 3 distances (P1 §2.2)"}
          rtt:
            type: object
            additionalProperties: false
            properties:
              n_targets: {type: integer, minimum: 1, default: 3, description: "targets per training trial (P1 3)"}
              distance_range_m: {$ref: "#/$defs/range", default: [0.05, 0.15], description: "[min, max] distance between consecutive targets (m; P1 0.05-0.15)"}
              speed_m_s: {type: number, exclusiveMinimum: 0, default: 0.4, description: "mean reach speed (m/s)"}
              gap_s: {type: number, minimum: 0, default: 0.0, description: pause between reaches (s)}
          dr_single: {$ref: "#/$defs/dr_layout", description: "DR Single: one configuration"}
          dr_multi: {$ref: "#/$defs/dr_layout", description: "DR Multi: 16 task configurations (P1 §2.2)"}
      training:
        type: object
        additionalProperties: false
        description: Adam with gradient clipping and the composite loss (P1 §2.2.4, Table 2)
        properties:
          lr: {type: number, exclusiveMinimum: 0, default: 1.0e-3, description: "Adam step size (paper 1e-4)"}
          grad_clip: {type: number, exclusiveMinimum: 0, default: 1.0, description: "gradient-norm clip (paper 1.0)"}
          checkpoint_every: {type: integer, minimum: 1, default: 25, description: batches between checkpoints (resume after interruption)}
          max_group_size: {type: integer, minimum: 1, default: 8, description: "most models trained together in one job (stacked training: one rollout, a model axis on every weight); a group of K at 64 trials per batch needs about 1 GB + 0.5 GB per model"}
          position_window: {type: string, enum: [after_movement, after_go], default: after_movement, description: "window of the position loss: the hold after each reach (authors' code) or from GO on (paper text)"}
          muscle_loss: {type: string, enum: [l2, l1_newton], default: l2, description: "muscle loss: l2, f^2 + df^2 of the normalised forces (paper text), or l1_newton, the mean force in N (authors' code)"}
          weights:
            type: object
            additionalProperties: false
            required: [sr, co, rtt, dr]
            properties:
              sr: {$ref: "#/$defs/loss_weights"}
              co: {$ref: "#/$defs/loss_weights"}
              rtt: {$ref: "#/$defs/loss_weights"}
              dr: {$ref: "#/$defs/loss_weights"}
          tasks:
            type: object
            additionalProperties: false
            required: [grid, co_single, co_multi, rtt, dr_single, dr_multi]
            properties:
              grid: {$ref: "#/$defs/training_block"}
              co_single: {$ref: "#/$defs/training_block"}
              co_multi: {$ref: "#/$defs/training_block"}
              rtt: {$ref: "#/$defs/training_block"}
              dr_single: {$ref: "#/$defs/training_block"}
              dr_multi: {$ref: "#/$defs/training_block"}
      use_pretrained: {type: boolean, default: true, description: "start the models of `pretrained` from their checkpoints (false: train them here)"}
      pretrained:
        type: object
        description: "model name -> the checkpoint it starts from (config.yaml: every model, trained by this workflow with the default settings; workflow/checkpoints/pretrain/README.md)"
        additionalProperties: {type: string}
      pretrained_batches: {type: integer, minimum: 0, default: 0, description: batches trained on top of a pretrained checkpoint}
      sizes: {type: array, items: {type: integer, minimum: 10}, minItems: 1, default: [50, 100, 200], description: model sizes of Fig 5}
      n_seeds: {type: integer, minimum: 2, default: 2, description: "fine-tuning seeds per RTT row (Table 4; paper 10)"}
      statistics:
        type: object
        additionalProperties: false
        description: hypothesis tests of the P1 tables (§2.3.5)
        default: {alpha: 0.05, near_alpha_se: 2.0}
        properties:
          alpha: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.05, description: "family-wise error rate of the Holm corrections (P1 0.05), and the level the near_alpha flags refer to"}
          near_alpha_se: {type: number, minimum: 0, default: 2.0, description: "a decision is flagged near_alpha when its bootstrap p lies within this many Monte-Carlo standard errors of alpha (another seed could flip it)"}
      activity_stats:
        type: object
        additionalProperties: false
        description: "activity statistics of every model and recorded session (results/p1_pretrain/tables/activity_stats.csv; motorloop.analysis.activity_stats); not in the paper"
        default: {silent_relative_sd: 0.01, saturation_level: 0.9, saturated_time_fraction: 0.5}
        properties:
          silent_relative_sd: {type: number, minimum: 0, maximum: 1, default: 0.01, description: "a unit is silent when its sd over conditions and times is below this fraction of the largest unit's"}
          saturation_level: {type: number, exclusiveMinimum: 0, default: 0.9, description: "|state| counted as saturated (a tanh unit's state is bounded by 1)"}
          saturated_time_fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.5, description: "a unit is saturated when it spends at least this fraction of its samples at |state| >= saturation_level"}
      evaluation:
        type: object
        additionalProperties: false
        description: noise-free test rollouts
        properties:
          n_random: {type: integer, minimum: 1, default: 200, description: "held-out random start-target pairs (Fig. 3)"}
          cartesian_spacing_m: {type: number, exclusiveMinimum: 0, default: 0.1, description: "spacing of the Cartesian test grid (m; Fig. 3)"}
          timing:
            type: object
            additionalProperties: false
            properties:
              target_on_s: {$ref: "#/$defs/range", default: [1.0, 1.0], description: "[min, max] target onset of the test trials (s)"}
              delay_s: {$ref: "#/$defs/range", default: [0.45, 0.45], description: "[min, max] target-to-GO delay of the test trials (s)"}
              hold_s: {type: number, minimum: 0, default: 0.3, description: "hold after the last reach (s)"}
          windows_s:
            type: object
            additionalProperties: false
            properties:
              co: {$ref: "#/$defs/range", default: [-0.5, 0.5], description: "activity window around movement onset of the CO tests (s; as preprocess.co, Fig. 4)"}
              dr: {$ref: "#/$defs/range", default: [-1.3, 1.0], description: "activity window around the first movement onset of the DR tests (s; as preprocess.dr, Fig. 7)"}
          step_s: {type: number, exclusiveMinimum: 0, default: 0.01, description: "bin width of the saved model activity (s; the recordings' 10 ms)"}
          onset_threshold: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.1, description: "movement onset: hand speed above this fraction of its peak"}
          rtt_sequences: {type: integer, minimum: 2, default: 16, description: "RTT test sequences (Fig. 6)"}
          dr_conditions:
            type: object
            additionalProperties: false
            properties:
              centre_joint_deg: {type: array, items: {type: number}, minItems: 2, maxItems: 2, default: [38.0, 113.3], description: "ring centre as [shoulder, elbow] joint angles (deg)"}
              radius_m: {type: number, exclusiveMinimum: 0, default: 0.08, description: "ring radius (m)"}
              n_directions: {type: integer, minimum: 2, default: 8, description: "first-reach directions"}
              separations_deg: {type: array, items: {type: number}, minItems: 1, default: [90.0, -90.0], description: "angle of the second reach relative to the first (deg)"}
              reach_s: {type: number, exclusiveMinimum: 0, default: 0.3, description: "duration of each reach (s)"}
  musim:
    type: object
    additionalProperties: false
    description: P2 µSim (§2.1, §3.2-3.13), a SAC-trained controller tracking the recorded cycling kinematics
    required: [session, env, task, sac, evaluations, openloop, analysis, controllers, onset_ms, jpca, ellipses, ablations, reaching]
    properties:
      session: {type: string, minLength: 1, description: the cycling session whose preprocessed hand_pos the hand tracks}
      evaluations:
        type: object
        additionalProperties: false
        required: [last_k]
        description: "what kinematics.csv and delay.csv report of each controller's training evaluations (eval_mse on the training speeds every musim.sac.eval_every rounds) beside the kept one (motorloop.musim.evaluations)"
        properties:
          last_k: {type: integer, minimum: 1, default: 8, description: "the last k evaluations: their mean MSE is reported, and a controller solved the task when more than half of them are below holding still"}
      env:
        type: object
        additionalProperties: false
        description: the MuJoCo environment (motorloop.envs.musim.MuSimConfig)
        required: [model, reward, terminate_distance, reset_pose, delay_ms, channels]
        properties:
          model: {type: string, minLength: 1, default: arm26, description: "built-in model (arm26, elbow2; myoarm, myoelbow from the installed myo-sim package) or the path of an MJCF file with muscle actuators"}
          # The keys below have no default here on purpose: a default would be filled into the
          # env block, which the committed controllers' metadata must match key for key.
          hand:
            oneOf:
              - {type: string, minLength: 1}
              - {type: array, items: {type: string, minLength: 1}, minItems: 1}
            description: "the end effector: a site name, or a body name (its origin), or names tried in order; absent: hand, then fingertip"
          locked_joints:
            type: array
            items: {type: string, minLength: 1}
            description: "joint names or fnmatch patterns (mcp*) removed from the model before it is compiled: their bodies stay welded at the joint's reference angle, every muscle keeps the length range of the unlocked model; absent: none"
          axes:
            type: array
            items: {type: integer, enum: [0, 1, 2]}
            minItems: 1
            maxItems: 3
            uniqueItems: true
            description: "the task plane: the world axis (0 x, 1 y, 2 z) each recorded hand_pos column maps onto, in order; absent: [0, 1]"
          centre:
            oneOf:
              - {type: "null"}
              - {type: string, enum: [auto]}
              - {type: array, items: {type: number}, minItems: 1, maxItems: 3}
            description: "model coordinates (m) the recorded paths' midpoint maps to: 3 numbers, or one per tracked axis (the others the home hand's); auto: the centre of the hand's reachable workspace in the task plane, from workspace_samples random joint poses; absent or null: the hand at the model's first keyframe (else qpos0)"
          workspace_samples: {type: integer, minimum: 16, description: "random joint poses (uniform within the joint limits) whose hand positions are the sampled workspace: centre auto, restarts of the start-pose IK, the reach an out-of-reach error reports; absent: 16384"}
          workspace_seed: {type: integer, minimum: 0, description: "seed of those poses; absent: 0"}
          kinematics_dt_ms: {type: number, exclusiveMinimum: 0, description: "time step (ms) of the recorded hand paths, resampled to the control step; absent: the recordings' own time step"}
          timestep_ms: {type: number, exclusiveMinimum: 0, description: "physics time step (ms); the control step is timestep_ms x frame_skip; absent: the model's (arm26 2, MyoArm 2)"}
          max_episode_steps: {type: integer, minimum: 1, description: "episode length cap in control steps (training, evaluation and simulation alike); absent: the whole path"}
          reward: {type: string, enum: [exponential, musim], description: "exponential: exp(-w_d |d|) (paper); musim: sum over axes of reward_base^-|d| (reference code)"}
          w_d: {type: number, exclusiveMinimum: 0, default: 5.0, description: distance weight of the exponential reward (paper 5)}
          reward_base: {type: number, exclusiveMinimum: 1, default: 1000.0, description: base of the musim reward}
          reset_pose: {type: string, enum: [on_path, home], description: "start pose: the hand on the path's first point, or the model's home pose"}
          terminate_distance: {type: [number, "null"], exclusiveMinimum: 0, description: "end a training episode when the hand is this far (m) from the target; null: never"}
          delay_ms: {type: number, minimum: 0, maximum: 1000, description: sensory delay of the whole observation (paper's delay experiment 60)}
          frame_skip: {type: integer, minimum: 1, default: 5, description: physics steps per control step}
          kinematics_units: {type: string, enum: [m, cm, mm], default: mm, description: units of the recorded hand_pos}
          scale: {type: number, exclusiveMinimum: 0, default: 1.0, description: size factor of the recorded paths in the model}
          channels:
            type: object
            additionalProperties: false
            minProperties: 1
            description: observation channels switched on (true) or off (P2 §3.6)
            properties:
              muscle_activation: {type: boolean, description: "observe the muscles' activations"}
              muscle_length: {type: boolean, description: "observe the muscles' lengths"}
              muscle_velocity: {type: boolean, description: "observe the muscles' velocities"}
              joint_angle: {type: boolean, description: "observe the joint angles"}
              joint_velocity: {type: boolean, description: "observe the joint velocities"}
              hand_position: {type: boolean, description: "observe the hand position"}
              hand_velocity: {type: boolean, description: "observe the hand velocity"}
              target_position: {type: boolean, description: "observe the target position"}
              target_velocity: {type: boolean, description: "observe the target velocity"}
              hand_target_difference: {type: boolean, description: "observe hand minus target position"}
              task: {type: boolean, description: the condition's speed (Hz) as the task scalar}
      task:
        type: object
        additionalProperties: false
        required: [train_speeds]
        properties:
          train_speeds:
            type: array
            items: {type: integer, minimum: 0}
            minItems: 1
            uniqueItems: true
            description: indices (condition order) of the recorded speeds to train on; the others are tested (interpolated inside their range, extrapolated outside)
          speeds_hz:
            type: [array, "null"]
            items: {type: number, exclusiveMinimum: 0}
            minItems: 1
            default: null
            description: the cycling speed (Hz) of each recorded condition, the controller's task scalar; null = the built-in layout's (synth.layouts.cycling.speeds_hz)
      sac:
        type: object
        additionalProperties: false
        description: SAC settings (motorloop.train.sac.SACSettings)
        required: [n_rounds, n_envs, updates_per_round, batch_episodes, buffer_episodes, gamma, tau, lr, init_temperature, critic, seed]
        properties:
          n_rounds: {type: integer, minimum: 1, description: rounds of one episode per env then updates_per_round updates}
          n_envs: {type: integer, minimum: 1, description: environment copies stepped in lockstep}
          updates_per_round: {type: integer, minimum: 1, description: "gradient updates after each round's episodes"}
          batch_episodes: {type: integer, minimum: 1, description: whole episodes per update}
          buffer_episodes: {type: integer, minimum: 1, description: replay capacity in episodes (>= batch_episodes)}
          gamma: {type: number, minimum: 0, maximum: 1, description: discount (paper 0.99)}
          tau: {type: number, exclusiveMinimum: 0, maximum: 1, description: Polyak rate of the target critics (reference code 0.005)}
          lr: {type: number, exclusiveMinimum: 0, description: "Adam step size of critic, policy and temperature"}
          init_temperature: {type: number, exclusiveMinimum: 0, description: initial SAC temperature alpha}
          critic: {type: string, enum: [rnn, feedforward], description: "twin critic kind: rnn (paper, two RNN layers) or feedforward (reference code)"}
          n_ff: {type: integer, minimum: 1, default: 256, description: policy feed-forward width (paper 256)}
          n_rnn: {type: integer, minimum: 1, default: 256, description: "policy RNN width, the model of motor cortex (paper 256)"}
          critic_hidden: {type: integer, minimum: 1, default: 256, description: critic width (paper 256)}
          critic_input: {type: string, enum: [observation, state], default: observation, description: "what the critics read beside the action: the policy's (delayed) observation (reference code) or the present, undelayed state"}
          delay_ramp_start: {type: [integer, "null"], minimum: 0, default: null, description: "curriculum: the training envs run without delay before this round, then gain one control step of delay every delay_ramp_rounds rounds up to musim.env.delay_ms; null: the full delay from the start"}
          delay_ramp_rounds: {type: integer, minimum: 1, default: 1, description: rounds per added control step of delay (delay_ramp_start)}
          l2_weight: {type: number, minimum: 0, default: 0.001, description: "L2 on input/output weights (paper alpha 0.001)"}
          rate_weight: {type: number, minimum: 0, default: 0.01, description: firing-rate penalty (paper beta 0.01)}
          dynamics_weight: {type: number, minimum: 0, default: 0.1, description: simple-dynamics term (paper zeta 0.1)}
          nusim_weight: {type: number, minimum: 0, default: 10000.0, description: ηµSim loss weight (paper 1e4)}
          seed: {type: integer, minimum: 0, description: initial weights and every random draw of the run}
          checkpoint_every: {type: integer, minimum: 1, default: 25, description: rounds between resume checkpoints}
          log_every: {type: integer, minimum: 1, default: 25, description: rounds between progress lines in the log}
          eval_every: {type: integer, minimum: 0, default: 25, description: rounds between deterministic evaluations (0 never)}
          keep: {type: string, enum: [last, best], default: last, description: "the controller kept: the last round's policy (default), or the evaluated one with the lowest MSE on the training speeds (needs eval_every; that evaluation is the one kinematics.csv reports on the training speeds, so best is selected on a reported number)"}
      controllers:
        type: object
        description: "the controllers trained: name -> changes to musim.env and musim.sac; nusim: true constrains RNN units to the recorded neurons (ηµSim, musim.nusim)"
        required: [musim]
        propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
        additionalProperties:
          type: object
          additionalProperties: false
          properties:
            env: {type: object, description: changed musim.env settings}
            sac: {type: object, description: changed musim.sac settings}
            nusim: {type: boolean, default: false, description: "ηµSim: the first RNN units follow the recorded neurons on the training speeds (P2 §3.13)"}
      nusim:
        type: object
        additionalProperties: false
        default: {n_units: null}
        description: ηµSim's constrained units (P2 §3.13)
        properties:
          n_units: {type: [integer, "null"], minimum: 1, default: null, description: "the first n recorded neurons follow the first n RNN units (null: all); each neuron is scaled to [0, 1] over the training speeds"}
      use_pretrained: {type: boolean, default: true, description: "load the controllers listed in musim.pretrained (trained by this workflow with the same settings) instead of training them"}
      pretrained:
        type: object
        default:
          musim: workflow/checkpoints/musim/musim.pt
          nusim: workflow/checkpoints/musim/nusim.pt
          musim_delay: workflow/checkpoints/musim/musim_delay.pt
        description: "controller name -> committed model file (workflow/checkpoints/musim/)"
        additionalProperties: {type: string, minLength: 1}
      pretrained_keep:
        type: object
        default: {musim: last, nusim: last, musim_delay: best}
        description: "controller name -> the keep (last or best) its committed file was kept with; a run that loads the file uses it instead of musim.sac.keep (absent: musim.sac.keep)"
        additionalProperties: {type: string, enum: [last, best]}
      openloop:
        type: object
        additionalProperties: false
        description: "train_openloop: the open-loop goal-driven RNN, speed scalar -> recorded EMG (P2 §2.2 baseline 1; motorloop.train.openloop.OpenLoopSettings)"
        required: [n_hidden, tau_ms, n_iterations, lr, seed]
        properties:
          n_hidden: {type: integer, minimum: 1, default: 256, description: tanh units (the paper gives none; 256 as the µSim RNN)}
          tau_ms: {type: number, exclusiveMinimum: 0, default: 50.0, description: "unit time constant (at least the recordings' bin; one bin = a discrete-time RNN)"}
          gain: {type: number, minimum: 0, default: 1.0, description: "initial recurrent weights N(0, gain^2 / n_hidden)"}
          n_iterations: {type: integer, minimum: 1, description: full-batch Adam steps on the training speeds}
          lr: {type: number, exclusiveMinimum: 0, description: Adam step size}
          grad_clip: {type: [number, "null"], exclusiveMinimum: 0, default: 1.0, description: "gradient-norm clip; null: none"}
          l2_weight: {type: number, minimum: 0, default: 0.001, description: "L2 on input and output weights (µSim's alpha 0.001)"}
          rate_weight: {type: number, minimum: 0, default: 0.01, description: "mean squared rate penalty (µSim's beta 0.01)"}
          seed: {type: integer, minimum: 0, description: initial weights}
          log_every: {type: integer, minimum: 1, default: 50, description: steps between points of the training curve}
      analysis:
        type: object
        additionalProperties: false
        description: "compare_musim: the RNN activity vs the recorded cycling neurons (P2 §3.14-3.17)"
        required: [n_pcs, n_reconstructed, ridge_alpha, procrustes_equalise, baselines]
        properties:
          n_pcs: {type: integer, minimum: 1, default: 10, description: "CCA: principal components per side before CCA (paper 10)"}
          n_reconstructed: {type: integer, minimum: 1, default: 3, description: "inverse CCA: top recorded PCs reconstructed from the network (paper 3; at most n_pcs)"}
          ridge_alpha: {type: number, exclusiveMinimum: 0, default: 0.05, description: "LRA ridge penalty, leave-one-condition-out (paper 5e-2)"}
          procrustes_equalise: {type: string, enum: [auto, pca, zero], default: auto, description: "Procrustes unit counts: auto (paper: PCA of the network to the neurons' count, zero padding when it has fewer), pca or zero on whichever side"}
          baselines:
            type: object
            default: {emg: [emg], kinematics: [hand_pos, hand_vel]}
            description: "LRA baselines: name -> recorded (condition, time, channel) fields used side by side as predictors of the neurons"
            additionalProperties:
              type: array
              items: {type: string, minLength: 1}
              minItems: 1
      onset_ms: {type: number, default: 0.0, description: "movement onset on the time axis of the cycling recordings and simulations (ms; 0 = the alignment event of preprocess.cycling)"}
      jpca:
        type: object
        additionalProperties: false
        description: "jpca_musim: rotational dynamics of a controller's RNN and of the recorded neurons (P2 §3.15, Fig. 2k-l)"
        required: [n_pcs, windows_ms, subtract_cross_condition_mean, soft_norm_offset, min_pc_variance, angle_bins]
        properties:
          n_pcs: {type: integer, minimum: 2, multipleOf: 2, default: 4, description: "PCs the dynamics are fitted in (paper 4)"}
          windows_ms:
            type: array
            items: {type: number, exclusiveMinimum: 0}
            minItems: 1
            uniqueItems: true
            default: [150, 620]
            description: "each window runs from onset to onset + this (ms; paper 150 and 620)"
          subtract_cross_condition_mean: {type: boolean, default: false, description: "subtract the mean over speeds before the pooled fits (authors' script: false)"}
          soft_norm_offset: {type: [number, "null"], exclusiveMinimum: 0, default: 1.0, description: "divide each unit by its range + this before jPCA (authors' script 1); null: no normalisation"}
          min_pc_variance: {type: number, minimum: 0, maximum: 1, default: 0.9, description: "variance share the top PCs should hold (paper >= 0.9): flagged in the table, not enforced"}
          angle_bins: {type: integer, minimum: 2, default: 24, description: "bins of the state-derivative angle histograms over (-pi, pi]"}
      ellipses:
        type: object
        additionalProperties: false
        description: "ellipses_musim: stacked elliptical trajectories across speeds (P2 Fig. 2m, Saxena et al. 2022)"
        required: [phase_bins, soft_norm_offset]
        properties:
          phase_bins: {type: integer, minimum: 3, default: 20, description: "phase bins per cycle of the cycle averages (each needs a sample at every speed)"}
          soft_norm_offset: {type: [number, "null"], exclusiveMinimum: 0, default: 1.0, description: "divide each unit by its range + this first; null: raw rates"}
      ablations:
        type: object
        additionalProperties: false
        description: "ablate_musim, plot_p2_fig4: test-time ablations of a trained controller (P2 §2.6, Fig. 4)"
        required: [controller, removed, figure_speeds]
        properties:
          controller: {type: string, pattern: "^[A-Za-z0-9_]+$", description: "the controller ablated: results/p2_musim/models/{controller}.pt (paper: the ηµSim controller)"}
          removed:
            type: object
            minProperties: 1
            description: "ablation name -> what it removes: observation channels of musim.env.channels (fed 0) and/or recurrent (the RNN's W_hh = 0); the intact controller always runs as intact"
            propertyNames: {pattern: "^[A-Za-z0-9_]+$", not: {const: intact}}
            additionalProperties:
              type: array
              items: {type: string, minLength: 1}
              minItems: 1
              uniqueItems: true
          figure_speeds:
            type: array
            items: {type: integer, minimum: 0}
            minItems: 1
            maxItems: 4
            uniqueItems: true
            description: "condition indices of the speeds whose hand paths Fig. 4 draws"
      reaching:
        type: object
        additionalProperties: false
        description: "P2 Fig. 5: µSim trained on centre-out reaching, the cycling and a random µSim tested on it (musim_reaching.smk)"
        required: [session, task_value, movement_window_s, baselines, sac]
        properties:
          session: {type: string, minLength: 1, description: the centre-out session whose preprocessed hand_pos the hand tracks and whose rates the RNN is compared with}
          task_value: {type: number, description: "the task scalar of every target (0: the ablated task input; see config.yaml)"}
          movement_window_s:
            type: array
            description: "[start, end] (s, the recordings' time; end null = their end) of the period CCA, LRA and Procrustes compare"
            prefixItems: [{type: number}, {type: [number, "null"]}]
            minItems: 2
            maxItems: 2
          baselines:
            type: object
            description: "LRA models of the neurons: name -> recorded (condition, time, channel) fields used side by side as predictors (paper: the kinematics)"
            additionalProperties:
              type: array
              items: {type: string, minLength: 1}
              minItems: 1
          sac:
            type: object
            additionalProperties: false
            description: "the reaching run's sizes; every other SAC setting is musim.sac's"
            required: [n_rounds, eval_every]
            properties:
              n_rounds: {type: integer, minimum: 1, description: rounds of one episode per env then updates_per_round updates}
              eval_every: {type: integer, minimum: 0, description: "rounds between deterministic evaluations and between the policy snapshots scored as further controllers (0: none)"}
              n_envs: {type: integer, minimum: 1, description: "optional, unset = musim.sac's: environment copies stepped in lockstep"}
              updates_per_round: {type: integer, minimum: 1, description: "optional, unset = musim.sac's: gradient updates after each round's episodes"}
              batch_episodes: {type: integer, minimum: 1, description: "optional, unset = musim.sac's: whole episodes per update"}
              buffer_episodes: {type: integer, minimum: 1, description: "optional, unset = musim.sac's: replay capacity in episodes (>= batch_episodes)"}
              seed: {type: integer, minimum: 0, description: "optional, unset = musim.sac's: initial weights and every random draw of the run (also the random µSim's weights)"}
              checkpoint_every: {type: integer, minimum: 1, description: "optional, unset = musim.sac's: rounds between resume checkpoints"}
              log_every: {type: integer, minimum: 1, description: "optional, unset = musim.sac's: rounds between progress lines in the log"}
  dtdm:
    type: object
    additionalProperties: false
    description: >
      P3 (Mitchell et al. 2021): lift states, Weibull/DTDM errors, FIR-beta deviations and their
      relation. The lift kinematics filter is dtdm.lift_filter.
    properties:
      grasp: {type: string, default: unconstrained, description: grasp type analysed (lift table column grasp)}
      lift:
        type: object
        additionalProperties: false
        description: lift onset and state per trial (P3 §2.4)
        properties:
          threshold_mm: {type: number, default: 1.0, description: height that counts as lifted (mm)}
          min_samples: {type: integer, minimum: 1, default: 20, description: samples the height must stay above the threshold}
          window_s: {type: number, exclusiveMinimum: 0, default: 0.25, description: "state = max |roll| within this window after lift onset (s)"}
          error_deg: {type: number, minimum: 0, default: 5.0, description: a trial is an error when its state exceeds this (deg)}
      block_trials: {type: integer, minimum: 2, default: 20, description: trials per block (two centre-of-mass rotations)}
      conditions:
        type: object
        description: "condition name (as in the beta table) -> {group: pre|rot|post, trials: [first, last] trial_in_block}"
        minProperties: 2
        additionalProperties:
          type: object
          additionalProperties: false
          required: [group, trials]
          properties:
            group: {type: string, enum: [pre, rot, post], description: "the condition's group: pre- or post-rotation, or the rotation trial"}
            trials:
              type: array
              items: {type: integer, minimum: 1}
              minItems: 2
              maxItems: 2
              description: "[first, last] trial_in_block of the condition (P3: 2-4, 5-7, 8-10, 11, 12-14, 15-17, 18-20)"
      min_trials:
        type: object
        additionalProperties: false
        description: valid trials a subject needs to enter the per-subject analyses (others are logged and counted)
        properties:
          prepost: {type: integer, minimum: 2, default: 3, description: valid pre/post trials}
          rot: {type: integer, minimum: 1, default: 2, description: valid rotation trials}
      state_histogram_bins: {type: integer, minimum: 2, default: 30, description: bins of the state histograms (Fig 4)}
      distance_histogram_bins: {type: integer, minimum: 2, default: 40, description: "bins of the distance histograms (Fig 5, 7)"}
      anderson_darling:
        type: object
        additionalProperties: false
        description: "k-sample Anderson-Darling tests of the state distributions, pre/post vs rot (P3 §3.1, Fig. 4)"
        properties:
          n_resamples: {type: integer, minimum: 9, default: 999, description: permutations of the k-sample Anderson-Darling p-values}
          n_repeats: {type: integer, minimum: 1, default: 1000, description: bootstrap resamples of pre/post to the rotation sample size}
      weibull_gof:
        type: object
        additionalProperties: false
        description: "goodness of fit of the Weibull fits to the distances (P3 §3.1, Fig. 5)"
        properties:
          n_mc_samples: {type: integer, minimum: 9, default: 999, description: Monte-Carlo samples of the Weibull Anderson-Darling goodness of fit}
      max_test_samples: {type: integer, minimum: 10, default: 500, description: "distances per set (drawn without replacement) in the goodness-of-fit and error-vs-ideal tests; the fits use all"}
      bootstrap:
        type: object
        additionalProperties: false
        description: "confidence intervals of the statistics the paper reports (stats.csv ci_low, ci_high, within_ci): percentile intervals over resamples of the subjects (A², Weibull shape and scale, t); R² gets the Fisher-z interval of its correlation"
        default: {n_boot: 200, confidence_level: 0.95}
        properties:
          n_boot: {type: integer, minimum: 2, default: 200, description: "subject resamples per interval"}
          confidence_level: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.95, description: "level of the intervals"}
      cvar_alpha: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.1, description: CVaR tail probability (fraction of largest distances)}
      seed: {type: integer, minimum: 0, default: 0, description: seeds every resampling of the P3 stage}
      betas_source: {type: string, enum: [table, nifti], default: table, description: "where the P3 betas come from: the tidy table (data.betas or built-in) or beta images (dtdm.nifti)"}
      nifti:
        type: object
        additionalProperties: false
        description: SPM-style beta images and a label atlas, local files; all null = the built-in images
        properties:
          manifest: {type: [string, "null"], default: null, description: "TSV/CSV subject, run, condition, fir_bin, image[, volume]; image paths relative to its folder"}
          atlas: {type: [string, "null"], default: null, description: integer label NIfTI (0 = background)}
          labels: {type: [string, "null"], default: null, description: "TSV/CSV index, name: the ROI label of each atlas index"}
      betas:
        type: object
        additionalProperties: false
        description: FIR betas (P3 §2.5, §3.3)
        properties:
          n_fir_bins: {type: integer, minimum: 2, default: 17, description: FIR bins the betas must have}
          fir_bin_s: {type: number, exclusiveMinimum: 0, default: 0.4, description: FIR bin width (s)}
          pre_lift_onset_bin: {type: integer, minimum: 0, default: 0, description: bin of the pre-lift event (window start)}
          lift_onset_bin: {type: integer, minimum: 1, default: 3, description: bin at whose start lift onset falls}
          pre_lift_bins:
            type: array
            items: {type: integer, minimum: 0}
            minItems: 1
            default: [0, 1]
            description: bins before lift onset (t-test)
          hrf:
            type: array
            items: {type: number}
            minItems: 1
            maxItems: 7
            default: [6, 16, 1, 1, 6, 0, 32]
            description: SPM canonical HRF parameters (delays, dispersions, ratio, onset, length)
          hrf_microtime: {type: integer, minimum: 1, default: 16, description: SPM microtime resolution}
          lift_threshold: {type: number, minimum: 0, exclusiveMaximum: 1, default: 0.5, description: "lift bins: P(lift | bin) above this"}
          n_features: {type: integer, minimum: 1, default: 10, description: treelet features K}
          pca_fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.5, description: fraction of variance whose PC count Fig 2 reports}
          sensorimotor_structures:
            type: array
            items: {type: string}
            minItems: 1
            description: "atlas structures of the sensorimotor set; ROI labels read '<structure> L' / '<structure> R'"
      relations:
        type: object
        additionalProperties: false
        description: RANSAC lines of the errors against the mean beta deviation (Fig 7)
        properties:
          ransac_seed: {type: integer, minimum: 0, default: 0, description: "seeds the RANSAC line fits (Fig. 7)"}
          max_trials: {type: integer, minimum: 1, default: 1000, description: random minimal subsets RANSAC tries}
          residual_threshold: {type: [number, "null"], exclusiveMinimum: 0, default: null, description: "largest inlier residual; null = the median absolute deviation of y"}
      figures:
        type: object
        additionalProperties: false
        description: options of the P3 figures
        properties:
          fig6:
            type: object
            additionalProperties: false
            properties:
              bins: {type: array, items: {type: integer, minimum: 0}, minItems: 1, default: [0, 15], description: FIR bins of the Weibull panels}
          fig7:
            type: object
            additionalProperties: false
            properties:
              subjects:
                type: [array, "null"]
                items: {type: string}
                minItems: 2
                maxItems: 2
                default: null
                description: two subjects shown; null = those nearest the 25th and 75th percentiles of the DTDM error
      lift_filter:
        type: object
        additionalProperties: false
        description: Butterworth low-pass of the lift kinematics (P3 §2.4)
        properties:
          rate_hz: {type: number, exclusiveMinimum: 0, default: 150.0, description: "sampling rate of the kinematics (Hz; P3 150)"}
          order: {type: integer, minimum: 1, default: 4, description: "filter order (P3 4)"}
          cutoff_hz: {type: number, exclusiveMinimum: 0, default: 5.0, description: "cut-off frequency (Hz; P3 5)"}
      robot:
        type: object
        additionalProperties: false
        description: P3 robot lift with a shifting centre of mass (§2.6, §3.4)
        properties:
          seed: {type: integer, minimum: 0, description: "seeds the prior policies"}
          adaptation_seeds: {type: array, items: {type: integer, minimum: 0}, minItems: 1, uniqueItems: true, default: [0, 1, 2], description: "one adaptation run (its own Snakemake job) per seed: it seeds the dynamics model, mini-batches, MPC noise and block placements; the tables and Fig. 8 report the mean and CI over them"}
          confidence_level: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.95, description: "level of the Student-t intervals over seeds (robot_summary.csv, Fig. 8)"}
          env:
            type: object
            additionalProperties: false
            description: FetchPickAndPlace with an elongated block whose centre of mass moves
            properties:
              block_half_size_m: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 3, maxItems: 3, description: "half-extents (x long axis, y grasp axis, z)"}
              block_mass_kg: {type: number, exclusiveMinimum: 0, description: "block mass (kg; FetchPickAndPlace 2)"}
              torsional_friction: {type: number, minimum: 0, description: torsional friction (m) of the block's contacts}
              com_pre_m: {type: number, description: centre-of-mass offset along x before the switch}
              com_post_m: {type: number, description: centre-of-mass offset along x after the switch}
              obj_range_m: {type: number, minimum: 0, maximum: 0.15, description: random block placement range}
              start_offset_m: {type: array, items: {type: number}, minItems: 2, maxItems: 2, description: gripper start relative to the block}
              lift_height_m: {type: number, exclusiveMinimum: 0, description: "height above rest the task asks for, the goal (m)"}
              success_height_m: {type: number, exclusiveMinimum: 0, description: height that counts as lifted}
              episode_steps: {type: integer, minimum: 1, description: steps per trial}
          priors:
            type: object
            additionalProperties: false
            description: the two stochastic prior policies (centred / off-centre)
            properties:
              method: {type: string, enum: [behaviour_cloning, ddpg_her], description: "how the priors are trained: behaviour_cloning (SPEC decision, default and tiny profiles) or ddpg_her (the paper's DDPG + HER, stable-baselines3; settings in ddpg_her)"}
              n_demo_episodes: {type: integer, minimum: 1, description: "behaviour cloning: scripted demonstrations per prior"}
              demo_noise_std: {type: number, minimum: 0, description: "sd of the Gaussian noise on every demonstration action"}
              foreign_fraction: {type: number, minimum: 0, maximum: 1, description: demonstrations starting from the other prior's grasp}
              bc_steps: {type: integer, minimum: 1, description: "behaviour cloning: Adam steps per prior"}
              bc_batch_size: {type: integer, minimum: 1, description: "behaviour cloning: transitions per step"}
              bc_lr: {type: number, exclusiveMinimum: 0, description: "behaviour cloning: Adam step size"}
              hidden: {type: integer, minimum: 1, description: "width of the two hidden layers of each prior policy"}
              n_eval_episodes: {type: integer, minimum: 1, description: "episodes of the lift-rate check of each prior"}
              ddpg_her:
                type: object
                additionalProperties: false
                default: {}
                description: >
                  DDPG + HER (method ddpg_her, stable-baselines3 DDPG and HerReplayBuffer) on the lift
                  as a goal task: reach the block lifted straight up with no roll. Defaults are the
                  paper profile's: OpenAI baselines' HER defaults (the paper's "defaults"), gamma from
                  the SB3 zoo's Fetch settings.
                properties:
                  total_timesteps: {type: integer, minimum: 1, default: 1000000, description: environment steps per prior (pick-and-place needs about 1e6)}
                  learning_starts: {type: integer, minimum: 1, default: 1000, description: "random-action steps before the first update (>= episode_steps)"}
                  learning_rate: {type: number, exclusiveMinimum: 0, default: 1.0e-3, description: Adam step size of actor and critic (baselines 1e-3)}
                  buffer_size: {type: integer, minimum: 1, default: 1000000, description: replay capacity in transitions (baselines 1e6)}
                  batch_size: {type: integer, minimum: 1, default: 256, description: transitions per update (baselines 256)}
                  gamma: {type: number, minimum: 0, maximum: 1, default: 0.95, description: discount (SB3 zoo Fetch + HER 0.95)}
                  tau: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.05, description: soft target update (baselines polyak 0.95)}
                  train_freq_episodes: {type: integer, minimum: 1, default: 2, description: episodes between updates (baselines 2 rollouts per cycle)}
                  gradient_steps: {type: integer, minimum: 1, default: 40, description: gradient steps per update (baselines n_batches 40)}
                  n_sampled_goal: {type: integer, minimum: 1, default: 4, description: relabelled goals per transition (baselines replay_k 4)}
                  goal_selection_strategy: {type: string, enum: [future, final, episode], default: future, description: where HER takes its goals from (baselines future)}
                  action_noise_std: {type: number, exclusiveMinimum: 0, default: 0.2, description: "sd of the Gaussian exploration noise (baselines noise_eps 0.2); also the prior's std under MPC"}
                  net_arch: {type: array, items: {type: integer, minimum: 1}, minItems: 1, default: [256, 256, 256], description: hidden widths of actor and critic (baselines 3 x 256)}
                  distance_threshold_m: {type: number, exclusiveMinimum: 0, default: 0.05, description: goal position tolerance (FetchPickAndPlace 0.05 m)}
                  roll_tolerance_deg: {type: number, exclusiveMinimum: 0, default: 5.0, description: goal roll tolerance (the subjects' error cue 5 deg)}
                  norm_episodes: {type: integer, minimum: 1, default: 10, description: random-action episodes whose states standardise the networks' input}
          model:
            type: object
            additionalProperties: false
            description: dynamics model (paper MLP 3 x 256, Adam 1e-3, batch 256, replay 1e6)
            properties:
              hidden: {type: integer, minimum: 1, description: "hidden width of the dynamics MLP (paper 256)"}
              n_layers: {type: integer, minimum: 1, description: "hidden layers of the dynamics MLP (paper 3)"}
              lr: {type: number, exclusiveMinimum: 0, description: "Adam step size of the dynamics model (paper 1e-3)"}
              batch_size: {type: integer, minimum: 1, description: "transitions per update of the dynamics model (paper 256)"}
              buffer_capacity: {type: integer, minimum: 1, description: "replay capacity in transitions (paper 1e6)"}
          mpc:
            type: object
            additionalProperties: false
            description: zeroth-order random-shooting MPC (paper 500 rollouts of 15 steps)
            properties:
              n_candidates: {type: integer, minimum: 1, description: "action sequences sampled from the priors per MPC step (paper 500)"}
              horizon: {type: integer, minimum: 1, description: "steps of each sampled rollout (paper 15)"}
              lift_weight: {type: number, minimum: 0, description: "rad per m of height shortfall added to sum |roll| (0 = paper's cost)"}
          adaptation:
            type: object
            additionalProperties: false
            description: the switch experiment
            properties:
              n_warmup_trials: {type: integer, minimum: 1, description: "trials driven by the priors alone before MPC, centred centre of mass"}
              n_pre_trials: {type: integer, minimum: 1, description: "MPC trials before the switch (paper about 400 in all; Fig. 8)"}
              n_post_trials: {type: integer, minimum: 1, description: "MPC trials per arm after the switch (Fig. 8)"}
              updates_per_trial: {type: integer, minimum: 1, description: "Adam steps of the dynamics model after each trial"}
              arms: {type: array, items: {type: string, enum: [none, mse, dtdm]}, minItems: 1, description: "arms run after the switch: none (model frozen), mse (paper eq. 8), dtdm (paper eq. 7)"}
              replay: {type: string, enum: [since_switch, all], description: "transitions the post-switch updates sample uniformly: since_switch (default deviation, docs/deviations.md) or all (the paper's uniform replay over the whole buffer, profiles/paper.yaml)"}
              reset_optimizer: {type: boolean, description: "start each updating arm with a fresh Adam instead of the pre-switch moments"}
              reference_trials: {type: integer, minimum: 1, description: "last pre-switch trials that define W_i, the pre-switch error level and the trials-to-adapt threshold (at least adapt_window)"}
              adapt_window: {type: integer, minimum: 1, description: "trials over which the median error (the windowed error) decides trials-to-adapt"}
              adapt_tolerance: {type: number, minimum: 0, description: "trials-to-adapt: the first post-switch trial from which the windowed error stays at or below the largest windowed error of the reference trials x (1 + this)"}
