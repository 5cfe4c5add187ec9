# P3 parameter RECOVERY (not reproduction): the built-in lift kinematics and FIR betas are
# generated from the statistics the paper reports, and the P3 stage is run on them to show that
# it recovers them within its confidence intervals (results/p3_dtdm/tables/stats.csv: ci_low,
# ci_high, within_ci). Run the P3 statistics only:
#   snakemake --configfile profiles/p3_recovery.yaml --cores 2 results/p3_dtdm/tables/stats.csv
# The paper's design (16 subjects, 6 runs of 40 trials) is config.yaml's; the generator's states
# follow the paper's distance Weibulls (§3.1: W_i shape 1.062, scale 2.047; W_e shape 1.504,
# scale 4.947) and its pre/post vs rotation A² (§3.1: 89.2): each subject's states are offset
# by its own amount, solved at generator time so that the pooled states' A² is the paper's
# (motorloop.synth.lift.calibrate_subject_offset; the within-subject distances, and so the
# Weibulls, do not change).
# The betas follow the lift data: each subject's rotation deviation is sized from its errors as
# the P3 stage fits them (from results/p3_dtdm/behaviour/lift_states.nc), so that in these 16
# subjects the sizes have the paper's R² with the TDM and DTDM errors (Fig 7: 0.44, 0.55) and
# the paper's lift-bin t (§3.3: -8.74; motorloop.synth.betas.deviation_targets).
# The paper's CVaR R² (0.46) is not configured: it cannot be had together with the other two.
# Here the TDM error is almost a linear function of the CVaR and DTDM errors (R² 0.98; their
# correlations over the 16 subjects: TDM-CVaR 0.91, TDM-DTDM 0.74, CVaR-DTDM 0.43), so R² of
# 0.46 and 0.55 with CVaR and DTDM force one of about 0.6 with TDM (rho' C^-1 rho = 2.1 > 1 for
# all three); the CVaR R² follows from the errors (least squares 0.21 in stats.csv).
# rotation_effect (the mean size) is 4x the default so that the noise floor of the measured
# distances (about 0.1 beta units of size) shifts the measured t by ~2.5 % only.
# The pre-lift bins have no deviation: the paper's pre-lift t (-1.57, p 0.14) is not configured.
profile: p3_recovery
synth:
  lift:
    state_model: {weibull_ideal: [1.062, 2.047], weibull_error: [1.504, 4.947], floor_deg: 1.0,
                  state_a2: 89.2}
  betas:
    rotation_effect: 4.0
    deviation_model: {r2: {tdm: 0.44, dtdm: 0.55}, t: -8.73572}
dtdm:
  anderson_darling: {n_resamples: 99, n_repeats: 50}
  weibull_gof: {n_mc_samples: 99}
  bootstrap: {n_boot: 200, confidence_level: 0.95}
