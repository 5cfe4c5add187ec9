"""motorloop: goal-driven models of motor control, from raw recordings to figures."""

__version__ = "0.1.0"
