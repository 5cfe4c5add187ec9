# The values Mitchell et al. 2021 (P3) report (§3.1, §3.3, Fig 2 and 7), printed next to ours in
# results/p3_dtdm/tables/stats.csv (motorloop.dtdm.summary.summary_table).
# result: {quantity: value}, the result and quantity names of the table's rows.
states_prepost_vs_rot: {A2: 89.21431}
distances_error_vs_ideal: {A2: 60.66115}
weibull_ideal: {shape: 1.062, scale: 2.047, gof_A2: 1.184024}
weibull_error: {shape: 1.504, scale: 4.947, gof_A2: 1.72791}
beta_ttest_pre_lift: {t: -1.572965}
beta_ttest_lift: {t: -8.73572}
tdm_vs_beta_deviation: {r2_all: 0.44}
cvar_vs_beta_deviation: {r2_all: 0.46}
dtdm_vs_beta_deviation: {r2_all: 0.55}
pca_global: {n_pcs_min: 30, n_pcs_max: 40}
