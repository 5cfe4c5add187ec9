"""Figure primitives shared by every paper: the house style, saving, layout checks, and the
recorded sessions' PCA figure."""
