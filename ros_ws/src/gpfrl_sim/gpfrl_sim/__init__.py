"""Simulation for the GPFRL experiments."""
