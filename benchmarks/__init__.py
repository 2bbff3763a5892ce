"""The benchmarks behind the README's figures, as one importable package.

Each benchmark is a module run from the repository root with the workspace sourced::

    source tools/env.sh && python -m benchmarks.cartpole --all

It takes ``--seed`` and ``--out``, prints its parameters, shows a progress line and writes
``results.json`` and its PNG plots under its results folder (``runs/bench/<name>`` by default;
:mod:`benchmarks.common`). The compiled loops the benchmarks run (:mod:`benchmarks.cartpole_loop`,
:mod:`benchmarks.dc_motor_loop`, :mod:`benchmarks.gridworld_loop`, :mod:`benchmarks.tabular`)
are imported by the repository's tests under ``tests/`` as well.
"""
