"""Statistics: bootstrap, rank tests, multiple comparisons, distribution tests."""
