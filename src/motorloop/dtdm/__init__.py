"""P3, distributional adaptation (Mitchell et al. 2021), with its robot experiment: the lift
states, Weibull error fits, beta distances and relations, the summary statistics with the
paper's values, and the figures. It uses the generic layers; nothing but the steps uses it."""
