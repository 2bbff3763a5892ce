"""A small learning check on the cart-pole: GPFRL with the named changes learns to balance,
and the same learner with its actor frozen does not (fails when learning breaks)."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import cartpole as bench  # benchmarks/cartpole.py


def _outcomes(alpha: float, seeds: range) -> list[str]:
    variant = bench.VARIANTS["improved"]  # config/cartpole_improved.yaml
    return [bench.run_one(variant, seed, 150, 10_000, alpha=alpha)["outcome"] for seed in seeds]


def test_improved_gpfrl_learns_to_balance_and_a_frozen_actor_does_not() -> None:
    seeds = range(2000, 2006)  # not the tuning seeds, not the evaluation seeds
    learned = _outcomes(100.0, seeds)
    assert learned.count("balanced") >= 5, learned  # 10,000 steps within 150 trials
    assert _outcomes(0.0, seeds).count("balanced") == 0


def test_printed_appendix_b_diverges_to_nan_as_the_notes_say() -> None:
    result = bench.run_one(bench.VARIANTS["printed"], 0, 10, 10_000)
    assert result["outcome"] == "diverged (NaN)" and result["trials"] == 1
    guarded = bench.run_one(bench.VARIANTS["guarded"], 0, 50, 10_000)
    assert guarded["outcome"] == "failed"  # a finite guard: every trial fails
