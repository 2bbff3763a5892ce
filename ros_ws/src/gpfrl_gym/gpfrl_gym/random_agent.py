"""A random agent on one of the environments, the smallest use of them (docs/gym.md):

    python -m gpfrl_gym.random_agent --env gpfrl/KheperaIR-v0 --world cluttered:3 --steps 200

prints the parameters, then the return, the steps and, for the Khepera, the collisions and the
distance travelled.
"""

from __future__ import annotations

import argparse
import json

import gymnasium

import gpfrl_gym


def run(env_id: str, steps: int, seed: int, **options: object) -> dict[str, object]:
    """``steps`` steps of uniformly random actions (episodes restarted as they end)."""
    env = gymnasium.make(env_id, **options)
    env.action_space.seed(seed)
    _, info = env.reset(seed=seed)
    total, episodes = 0.0, 1
    for _ in range(steps):
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        total += float(reward)
        if terminated or truncated:
            _, info = env.reset()
            episodes += 1
    env.close()
    out: dict[str, object] = {"return": total, "steps": steps, "episodes": episodes}
    if "collisions" in info:
        out |= {"collisions": info["collisions"], "distance_m": info["distance"]}
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="gpfrl/KheperaIR-v0",
                        choices=sorted(gpfrl_gym.ENVIRONMENTS))
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--world", help="Khepera only: a shipped world or character:seed")
    args = parser.parse_args(argv)
    options = {"world": args.world} if args.world else {}
    print(json.dumps({"env": args.env, "steps": args.steps, "seed": args.seed, **options}))
    print(json.dumps(run(args.env, args.steps, args.seed, **options)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
