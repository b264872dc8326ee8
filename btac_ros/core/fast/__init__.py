"""Numba kernels and the sweep driver for the puddle-world experiment (paper sec. 4)."""
