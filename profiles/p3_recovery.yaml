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
# Subjects differ: each subject's pre/post and rotation states are scaled by its own factors
# (prepost_scale_sd, rot_scale_sd: sd 0.3 of their logs, motorloop.synth.lift.subject_state_scales;
# the gamma parameters are calibrated with those factors, so the pooled distances keep the
# paper's Weibulls). Without them the subjects' TDM, CVaR and DTDM errors differ by sampling
# noise only, and the TDM error is then nearly a linear function of the other two (R² 0.98;
# correlations TDM-CVaR 0.91, TDM-DTDM 0.74, CVaR-DTDM 0.43), so no deviation has the paper's
# three R² at once (rho' C^-1 rho = 2.1 > 1). With them the errors share a factor (how large a
# subject's errors are: correlations 0.97, 0.92, 0.87 in this design, rho' C^-1 rho = 0.59).
# The spread also widens the subject-bootstrap intervals of the pooled Weibulls: 7-33 % of the
# value wide (the scales' the widest), against under 15 % without it.
# The betas follow the lift data: each subject's rotation deviation is sized from its errors as
# the P3 stage fits them (from results/p3_dtdm/behaviour/lift_states.nc), so that in these 16
# subjects the sizes have the paper's R² with the TDM, CVaR and DTDM errors (Fig 7: 0.44, 0.46,
# 0.55) and the paper's lift-bin t (§3.3: -8.74; motorloop.synth.betas.deviation_targets).
# rotation_effect (the mean size) is 4x the default so that the noise floor of the measured
# distances (about 0.1 beta units of size) shifts the measured t by ~2.5 % only.
# The pre-lift bins have no deviation: the paper's pre-lift t (-1.57, p 0.14) is not configured.
profile: p3_recovery
synth:
  lift:
    state_model: {weibull_ideal: [1.062, 2.047], weibull_error: [1.504, 4.947], floor_deg: 1.0,
                  state_a2: 89.2, prepost_scale_sd: 0.3, rot_scale_sd: 0.3}
  betas:
    rotation_effect: 4.0
    deviation_model: {r2: {tdm: 0.44, cvar: 0.46, dtdm: 0.55}, t: -8.73572}
dtdm:
  anderson_darling: {n_resamples: 99, n_repeats: 50}
  weibull_gof: {n_mc_samples: 99}
  bootstrap: {n_boot: 200, confidence_level: 0.95}
