# P3 parameter RECOVERY (not reproduction): the built-in lift kinematics are generated from the
# statistics the paper reports, and the P3 stage is run on them to show that it recovers them
# within its confidence intervals (results/p3_dtdm/tables/stats.csv: ci_low, ci_high,
# within_ci). Run the P3 statistics only:
#   snakemake --configfile profiles/p3_recovery.yaml --cores 2 results/p3_dtdm/tables/stats.csv
# The paper's design (16 subjects, 6 runs of 40 trials) is config.yaml's; the generator's states
# follow the paper's distance Weibulls (§3.1: W_i shape 1.062, scale 2.047; W_e shape 1.504,
# scale 4.947) and its pre/post vs rotation A² (§3.1: 89.2): each subject's states are offset
# by its own amount, solved at generator time so that the pooled states' A² is the paper's
# (motorloop.synth.lift.calibrate_subject_offset; the within-subject distances, and so the
# Weibulls, do not change). The betas keep the default generator, so the beta t-values and the
# relation R² are not configured from the paper here (README, P3 section).
profile: p3_recovery
synth:
  lift:
    state_model: {weibull_ideal: [1.062, 2.047], weibull_error: [1.504, 4.947], floor_deg: 1.0,
                  state_a2: 89.2}
dtdm:
  anderson_darling: {n_resamples: 99, n_repeats: 50}
  weibull_gof: {n_mc_samples: 99}
  bootstrap: {n_boot: 200, confidence_level: 0.95}
