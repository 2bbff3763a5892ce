"""Workspace-wide tests and the test infrastructure (see tests/rosfixtures.py)."""
