"""Population analyses: pure functions from arrays to xarray results (no file I/O)."""
