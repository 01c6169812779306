"""sfc-verify: check the sufficient stability conditions of the sectorial-fuzzy + adaptive-NN
tracking controller (Pizarro-Lerma et al., Mathematics 2025, 13, 977) for a given arm, gains and
trajectory, and validate the verdict by closed-loop simulation."""

__version__ = "0.1.0"
