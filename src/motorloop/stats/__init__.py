"""Statistics: bootstrap, rank tests, multiple comparisons, distribution tests, robust lines.

Modules (import the functions from them):

- :mod:`motorloop.stats.bootstrap`: session-level percentile bootstrap, vectorised over a whole
  table (``bootstrap_mean``, ``paired_bootstrap``, ``unpaired_bootstrap``, ``bootstrap_p_value``),
  plus the input checks the other modules share.
- :mod:`motorloop.stats.rank_tests`: Friedman with the Iman-Davenport F (``friedman``,
  ``iman_davenport``), Holm-Bonferroni (``holm``), Kruskal-Wallis (``kruskal_wallis``), k-sample
  Anderson-Darling with permutation p (``anderson_darling``, ``anderson_darling_resampled``),
  two-parameter Weibull fit and goodness of fit (``weibull_goodness_of_fit``).
- :mod:`motorloop.stats.regression`: RANSAC line fit with R² (``ransac_line``).

Every function validates its inputs (``ValueError`` naming what was expected), takes explicit
seeds, and returns an :class:`xarray.Dataset` with named dimensions.
"""
