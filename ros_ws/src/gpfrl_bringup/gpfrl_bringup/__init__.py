"""Launch files and recording for the GPFRL experiments."""
