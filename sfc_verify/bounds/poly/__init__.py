"""The arm's dynamics as polynomials on the cos/sin lift, and their evaluators (NumPy, compiled
C)."""
