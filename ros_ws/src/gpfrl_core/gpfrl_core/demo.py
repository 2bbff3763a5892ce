"""The core's quickest demonstration: appendix D's learner on synthetic IR region readings.

Each step draws four region readings (front, back, left, right; each near an obstacle 30% of
the time), rewards agent k with -1 when its own region reads >= 0.15 (appendix D), and learns.
It prints the learned success probabilities rho_jk of the all-far rule and of the four rules
with one region near, twice: for the learner as appendix D prints it, whose critic step climbs
so that every probability drifts towards 1 whatever the state, and for the same learner with
the temporal-difference critic and the bounded actor step, whose table does depend on which
region is near (seed 0: forward off when the front is near, turn_left off when the left is
near). The readings do not depend on the actions, so this shows the learning rules at work,
not control; the robot graph replaces this demonstration once the simulator and the learning
node exist.

Run: ``python -m gpfrl_core.demo [--steps N] [--seed S]``.
"""

from __future__ import annotations

import argparse

import numpy as np

from gpfrl_core import GPFRL, LearnerConfig, load_config
from gpfrl_core.config import shipped_config

#: Rule index of each one-near state: inputs front, back, left, right, the first slowest.
RULES = {"all far": 0, "front near": 8, "back near": 4, "left near": 2, "right near": 1}


def learn(cfg: LearnerConfig, steps: int, seed: int) -> np.ndarray:
    """Learn for ``steps`` synthetic readings; returns the rule probability table."""
    learner = GPFRL(cfg)
    rng = np.random.default_rng(seed)
    learner.reset(np.zeros(4))
    for step in range(1, steps + 1):
        x = rng.uniform(0.0, 0.6, size=4) * (rng.random(4) < 0.3)
        learner.step(x, np.where(x >= 0.15, -1.0, 0.0))
        if step % max(1, steps // 10) == 0 or step == steps:
            print(f"\r  step {step}/{steps}", end="", flush=True)
    print()
    return learner.rule_probabilities()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="learning steps (2000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the readings (0)")
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error("--steps must be at least 1")

    printed = load_config(shipped_config("khepera_avoidance"))
    variants = {
        "as appendix D prints it": printed,
        "TD critic, bounded actor step": printed.replace(
            critic={"direction": "td"}, actor={"gradient": "s_derivative"}
        ),
    }
    print(f"{printed.n_rules} rules, agents {', '.join(printed.agents)}, {args.steps} steps")
    for title, cfg in variants.items():
        print(f"\n{title}:")
        rho = learn(cfg, args.steps, args.seed)
        print(f"  {'rule':<12}" + "".join(f"{a:>12}" for a in cfg.agents))
        for name, j in RULES.items():
            print(f"  {name:<12}" + "".join(f"{p:>12.3f}" for p in rho[j]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
