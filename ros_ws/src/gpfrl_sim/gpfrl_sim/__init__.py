"""Simulation for the GPFRL experiments."""

from gpfrl_core import jit

# The plants' and the robot's kernels inline gpfrl_core's: their compiled cache is keyed on
# this package's sources as well (gpfrl_core.jit).
jit.register_package("gpfrl_sim")
