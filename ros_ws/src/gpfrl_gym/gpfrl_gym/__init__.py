"""Gymnasium environments of the GPFRL plants, registered on import (docs/gym.md):

* ``gpfrl/KheperaIR-v0``: the simulated Khepera III seen through its IR ring
  (:class:`gpfrl_gym.khepera.KheperaIREnv`);
* ``gpfrl/CartPole-v0``: the cart-pole of section 6.3.1 (:class:`gpfrl_gym.cartpole.CartPoleEnv`);
* ``gpfrl/DCMotor-v0``: the DC motor of section 6.3.2 (:class:`gpfrl_gym.dc_motor.DCMotorEnv`).

>>> import gymnasium, gpfrl_gym
>>> env = gymnasium.make("gpfrl/CartPole-v0")

(``gymnasium.make("gpfrl_gym:gpfrl/CartPole-v0")`` imports this package itself.) No ROS here,
and no node imports this package: gymnasium stays out of the nodes' runtime path.
"""

from __future__ import annotations

import gymnasium

from gpfrl_gym.options import OptionError

#: The environments: id -> entry point.
ENVIRONMENTS = {
    "gpfrl/KheperaIR-v0": "gpfrl_gym.khepera:KheperaIREnv",
    "gpfrl/CartPole-v0": "gpfrl_gym.cartpole:CartPoleEnv",
    "gpfrl/DCMotor-v0": "gpfrl_gym.dc_motor:DCMotorEnv",
}


def register() -> None:
    """Register the environments with gymnasium (done on import; again is a no-op)."""
    for env_id, entry_point in ENVIRONMENTS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry_point)


register()

__all__ = ["ENVIRONMENTS", "OptionError", "register"]
