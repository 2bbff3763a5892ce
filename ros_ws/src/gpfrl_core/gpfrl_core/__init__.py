"""GPFRL: Generalized Probabilistic Fuzzy Reinforcement Learning, as a library with no ROS import.

The modules follow chapter 5 of the dissertation: :mod:`fuzzy` (eq. 5.1, 5.5, 5.6),
:mod:`actor` (eq. 5.2-5.4 and the actor update of the appendices), :mod:`critic` (eq. 5.10,
5.11, 5.19), :mod:`exploration` (eq. 5.7, 5.8 and the code's variants), :mod:`selection` (the
experiments' action selections), :mod:`config` (validated configuration) and :mod:`learner`
(the learner that composes them, with save and load).
"""

from gpfrl_core.config import ConfigError, LearnerConfig, load_config
from gpfrl_core.learner import GPFRL, PolicyFileError

__all__ = ["GPFRL", "ConfigError", "LearnerConfig", "PolicyFileError", "load_config"]
