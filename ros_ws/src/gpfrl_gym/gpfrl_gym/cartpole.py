"""``gpfrl/CartPole-v0``: the cart-pole of section 6.3.1 (:mod:`gpfrl_sim.plants.cartpole`, eq.
6.8-6.11 with friction, Euler steps of 0.02 s) under the learning node's cart-pole task
(:class:`gpfrl_core.tasks.CartPoleBalance`).

Observation: the plant's state [x (m), x_dot (m/s), theta (rad, 0 upright, positive leaning
towards +x), theta_dot (rad/s)], float64, exactly as the plant holds it (what ``cartpole_sim``
publishes and the learner's inputs are). Action: the force (N) on the cart, Box(-force_max,
force_max, (1,), float64), limited to +-force_max as the task limits it (the dissertation's
bang-bang controller pushes +-10 N). One step is one Euler step (tau = 0.02 s).

Termination: the task's failure, |x| >= x_limit or |theta| >= theta_limit
(:func:`gpfrl_core.cartpole_limits.failed`; 2.4 m and 12 degrees). Reward: the task's, -1 on
the failing step, else 0. Truncation after ``max_steps`` steps (10,000: 200 s, what
``make demo ARGS='--task cartpole'`` counts as balanced). Every episode starts at rest upright
at 0, the dissertation's start, unless ``spread`` > 0: then each component is drawn uniformly
in +-spread from the environment's ``np_random`` (seeded by ``reset(seed=...)``).
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from gpfrl_core import cartpole_limits
from gpfrl_core.tasks import PLAUSIBLE_CARTPOLE, CartPoleBalance, CartPoleTaskConfig
from gpfrl_gym import options as opt
from gpfrl_sim.plants.cartpole import CartPole, CartPoleParams

#: What reset and step return.
Reset = tuple[NDArray[np.float64], dict[str, Any]]
Step = tuple[NDArray[np.float64], float, bool, bool, dict[str, Any]]
ENV_ID = "gpfrl/CartPole-v0"


class CartPoleEnv(gymnasium.Env[NDArray[np.float64], NDArray[np.float64]]):
    """The cart-pole under the task's failure and reward (the module docstring).

    Observation space: Box of [x, x_dot, theta, theta_dot] within +-[2 x_limit,
    PLAUSIBLE_CARTPOLE, 2 theta_limit, PLAUSIBLE_CARTPOLE] (a failing state lies past a limit
    by one step at most; the speeds never come near gpfrl_core.tasks' plausible bound).
    """

    metadata = {"render_modes": []}  # noqa: RUF012 (gymnasium's class attribute)

    def __init__(self, force_max: float = cartpole_limits.FORCE_MAX,
                 x_limit: float = cartpole_limits.X_LIMIT,
                 theta_limit_deg: float = cartpole_limits.THETA_LIMIT_DEG,
                 spread: float = 0.0, max_steps: int = 10_000,
                 render_mode: str | None = None) -> None:  # fmt: skip
        opt.no_render(ENV_ID, render_mode)
        force_max = opt.number(ENV_ID, "force_max", force_max, above=0.0)
        x_limit = opt.number(ENV_ID, "x_limit", x_limit, above=0.0)
        theta_limit_deg = opt.number(ENV_ID, "theta_limit_deg", theta_limit_deg, above=0.0,
                                     maximum=90.0)  # fmt: skip
        theta_limit = cartpole_limits.to_radians(theta_limit_deg)
        self.spread = opt.number(ENV_ID, "spread", spread, minimum=0.0)
        if self.spread >= min(x_limit, theta_limit):
            raise opt.refuse(ENV_ID, "spread", f"a start within +-{self.spread:g} could fail at "
                             f"once (x_limit {x_limit:g} m, theta_limit {theta_limit:.4g} rad)")
        self.max_steps = opt.integer(ENV_ID, "max_steps", max_steps, 1)
        self.render_mode = render_mode
        self.task = CartPoleBalance(CartPoleTaskConfig(x_limit, theta_limit_deg, force_max))
        self.plant = CartPole(CartPoleParams(force_max=force_max, x_limit=x_limit,
                                             theta_limit=theta_limit))  # fmt: skip
        self.action_space = spaces.Box(-force_max, force_max, (1,), np.float64)
        bound = np.array([2.0 * x_limit, PLAUSIBLE_CARTPOLE, 2.0 * theta_limit,
                          PLAUSIBLE_CARTPOLE])  # fmt: skip
        self.observation_space = spaces.Box(-bound, bound, dtype=np.float64)
        self._steps: int | None = None  # None: reset() first
        self._over = False

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> Reset:  # fmt: skip
        """A new trial: at rest upright at 0 (or within +-spread of it)."""
        super().reset(seed=seed)
        opt.reset_options(ENV_ID, options, ())
        start = self.np_random.uniform(-self.spread, self.spread, 4) if self.spread else None
        state = self.plant.reset(start)
        self.task.reset()
        self._steps, self._over = 0, False
        return state, {"force": 0.0}

    def step(self, action: NDArray[np.float64]) -> Step:
        """One Euler step of tau s under the force ``action`` [N]."""
        if self._steps is None or self._over:
            raise RuntimeError(f"{ENV_ID}: call reset() before step() (after a failure too)")
        a = opt.action(ENV_ID, action, 1, "force (N)")
        force = self.task.force(a)
        state, _ = self.plant.step(force)
        terminated = self.task.failed(state)
        reward = self.task.reward(state)
        self._steps += 1
        truncated = not terminated and self._steps >= self.max_steps
        self._over = terminated
        return state, reward, terminated, truncated, {"force": force}


__all__ = ["ENV_ID", "CartPoleEnv"]
