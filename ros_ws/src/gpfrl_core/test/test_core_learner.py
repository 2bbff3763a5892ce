"""The learner: one step against hand computation, limits, determinism, save and load, the
shipped configurations, and the uncompiled fallback."""

from __future__ import annotations

import copy
import io
import json
import math
import multiprocessing
import os
import signal
import struct
import subprocess
import sys
import time
import tracemalloc
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np
import numpy.lib.format as npformat
import pytest

from gpfrl_core import GPFRL, LearnerConfig, PolicyFileError, load_config
from gpfrl_core.config import ConfigError

LEARNERS = Path(__file__).resolve().parents[1] / "learners"  # the source tree's
E2 = math.exp(-2.0)


def small(**sections: Any) -> dict[str, Any]:
    """One input with far/near shoulders (two rules), one agent, nothing clamped."""
    cfg: dict[str, Any] = {
        "inputs": [
            {
                "name": "d",
                "mfs": [
                    {"shape": "left", "centre": 0.2, "sigma": 0.1},
                    {"shape": "right", "centre": 0.4, "sigma": 0.1},
                ],
            }
        ],
        "agents": ["a"],
        "actor": {"alpha": 1.0, "clamp": None},
        "critic": {"beta": 0.5, "gamma": 0.9, "clamp": None},
        "selection": {"kind": "bang_bang", "low": -1.0, "high": 1.0},
    }
    for key, value in sections.items():
        if isinstance(value, dict) and isinstance(cfg.get(key), dict):
            cfg[key] = {**cfg[key], **value}
        else:
            cfg[key] = value
    return cfg


def S(w: float) -> float:
    return 1.0 / (1.0 + math.exp(-w))


def test_one_step_of_appendix_d_by_hand() -> None:
    learner = GPFRL(small())
    u = learner.reset([0.2])
    np.testing.assert_allclose(learner.M, [1.0, E2])
    assert learner.P[0] == 0.5 and u[0] == -1.0  # 0.5 is not above the 0.5 threshold

    learner.step([0.4], r=-1.0)
    M = np.array([E2, 1.0])  # the state just observed gets the credit (appendix D)
    assert learner.rbar[0] == pytest.approx(-1.0)  # r + gamma * 0 - 0
    np.testing.assert_allclose(learner.w[:, 0], -1.0 * M * 2.0)  # g = (1/0.5) e^0 = 2
    np.testing.assert_allclose(learner.v[:, 0], 0.5 * M)  # v -= beta rbar M
    w = learner.w[:, 0]
    assert learner.P[0] == pytest.approx((E2 * S(w[0]) + S(w[1])) / (E2 + 1.0))

    learner.step([0.4], r=0.0)
    p = float(M @ (0.5 * M))
    assert learner.rbar[0] == pytest.approx(0.9 * p - 0.0)  # eq. 5.10 with p(t-1) = 0


def test_credit_to_the_state_the_action_was_chosen_in() -> None:
    learner = GPFRL(small(credit={"state": "previous"}))
    learner.reset([0.2])
    learner.step([0.4], r=-1.0)
    np.testing.assert_allclose(learner.w[:, 0], -2.0 * np.array([1.0, E2]))


def test_rule_trace_carries_credit_to_earlier_rules() -> None:
    learner = GPFRL(small(credit={"state": "previous", "rule_trace": 0.5}, actor={"alpha": 0.0}))
    learner.reset([0.2])
    learner.step([0.4], r=0.0)
    learner.step([0.4], r=-1.0)
    # e <- 0.5 e + 0.5 M: the reset state's rules, then the observed state's
    expected = 0.5 * (0.5 * np.array([1.0, E2])) + 0.5 * np.array([E2, 1.0])
    np.testing.assert_allclose(learner.state.trace, expected)


def test_actor_trace_decays_apart_from_the_critic_s() -> None:
    """credit.actor_trace: the actor's eligibility decays by its own lambda, the critic's trace
    by rule_trace; unset, both decay by rule_trace, as before the option existed."""
    credit = {"state": "previous", "rule_trace": 0.5}
    rest = {"actor": {"action_credit": "noise"}, "selection": {"kind": "signed"},
            "exploration": {"width": "constant", "sigma0": 1.0}}  # fmt: skip
    learners = [GPFRL(small(credit=credit, **rest))] + [
        GPFRL(small(credit={**credit, "actor_trace": a}, **rest)) for a in (0.5, 0.9)
    ]
    M0, M1 = np.array([1.0, E2]), np.array([E2, 1.0])  # the strengths at 0.2 and at 0.4
    etas = []
    for learner in learners:
        learner.reset([0.2])
        eta0 = float(learner.state.eta[0])
        learner.step([0.4], r=0.0)
        etas.append((eta0, float(learner.state.eta[0])))
        learner.step([0.3], r=-1.0)
    one, same, apart = learners
    np.testing.assert_array_equal(one.w, same.w)  # actor_trace = rule_trace: the same learner
    np.testing.assert_array_equal(one.state.trace, apart.state.trace)  # the critic's trace
    np.testing.assert_allclose(one.state.trace, 0.5 * 0.5 * M0 + 0.5 * M1)
    eta0, eta1 = etas[2]
    np.testing.assert_allclose(apart.state.e[:, 0], 0.9 * (0.1 * M0 * eta0) + 0.1 * M1 * eta1)
    eta0, eta1 = etas[0]
    np.testing.assert_allclose(one.state.e[:, 0], 0.5 * (0.5 * M0 * eta0) + 0.5 * M1 * eta1)


def test_appendix_b_trace_uses_the_previous_steps_factor() -> None:
    learner = GPFRL(small(actor={"trace": "appendix_b"}))
    learner.reset([0.2])
    learner.step([0.4], r=-1.0)
    np.testing.assert_array_equal(learner.w, 0.0)  # no factor yet: the trace starts at 0
    np.testing.assert_allclose(learner.state.g_prev[:, 0], [2.0, 2.0])
    learner.step([0.4], r=-1.0, terminal=True)
    assert learner.w[1, 0] < 0.0
    np.testing.assert_array_equal(learner.state.g_prev, 0.0)  # zeroed at failure


@pytest.mark.parametrize(("terminal", "expected"), [("code", -1.0), ("td", -1.0 - 0.5)])
def test_terminal_step_zeroes_the_predictions(terminal: str, expected: float) -> None:
    learner = GPFRL(small(critic={"terminal": terminal}))
    learner.reset([0.2])
    learner.state.p_old[:] = 0.5
    learner.observe([0.4], r=-1.0, terminal=True)
    assert learner.rbar[0] == pytest.approx(expected)
    assert learner.state.p_old[0] == 0.0  # the next episode starts from no prediction


@pytest.mark.parametrize(("start", "expected"), [("prediction", 0.5 * (1.0 + E2)), ("zero", 0.0)])
def test_episode_start_prediction(start: str, expected: float) -> None:
    learner = GPFRL(small(critic={"start": start}))
    learner.state.v[:] = 0.5
    learner.reset([0.2])
    assert learner.state.p_old[0] == pytest.approx(expected)


def test_zero_firing_gives_no_probability_no_step_and_no_nan() -> None:
    cfg = small()
    cfg["inputs"][0]["mfs"] = [{"shape": "centre", "centre": 0.0, "sigma": 0.01}]
    learner = GPFRL(cfg)
    learner.reset([50.0])
    learner.step([50.0], r=-1.0)
    assert learner.M[0] == 0.0 and learner.P[0] == 0.0
    np.testing.assert_array_equal(learner.w, 0.0)
    assert np.all(np.isfinite(learner.v))


def test_saturated_weights_keep_probabilities_in_range() -> None:
    learner = GPFRL(load_config(LEARNERS / "khepera_appendix_d.yaml"))
    learner.reset([0.0, 0.0, 0.0, 0.0])
    for _ in range(200):
        learner.step([0.5, 0.0, 0.0, 0.0], r=[-1.0, 0.0, 0.0, 0.0])
    assert learner.w.min() >= -5.0 and learner.w.max() <= 5.0
    assert learner.v.min() >= -10.0 and learner.v.max() <= 10.0
    assert np.all((learner.P > 0.0) & (learner.P < 1.0))
    assert learner.P[0] == pytest.approx(1.0 / (1.0 + math.exp(5.0)), rel=0.05)  # forward off


def _trajectory(learner: GPFRL, n: int, seed: int = 7) -> np.ndarray:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        x = rng.uniform(0.0, 0.6, size=learner.n_inputs)
        r = np.where(x >= 0.15, -1.0, 0.0)
        out.append(learner.step(x, r))
    return np.array(out)


def _noisy_khepera(seed: int = 3) -> LearnerConfig:
    return load_config(LEARNERS / "khepera_appendix_d.yaml").replace(
        exploration={"width": "text"}, seed=seed
    )


def test_same_seed_same_learning_and_another_seed_another() -> None:
    a = GPFRL(_noisy_khepera(3))
    b = GPFRL(_noisy_khepera(3))
    c = GPFRL(_noisy_khepera(4))
    for learner in (a, b, c):
        learner.reset(np.zeros(4))
    ta, tb, tc = _trajectory(a, 100), _trajectory(b, 100), _trajectory(c, 100)
    np.testing.assert_array_equal(ta, tb)
    np.testing.assert_array_equal(a.w, b.w)
    assert not np.array_equal(ta, tc)


def test_save_and_load_continue_exactly(tmp_path: Path) -> None:
    learner = GPFRL(_noisy_khepera())
    learner.reset(np.zeros(4))
    _trajectory(learner, 50, seed=1)
    path = tmp_path / "policies" / "khepera.npz"
    learner.save(path)
    assert [p.name for p in path.parent.iterdir()] == ["khepera.npz"]  # no temporary left
    expected = _trajectory(learner, 50, seed=2)

    loaded = GPFRL.load(path)
    assert loaded.config == learner.config
    np.testing.assert_array_equal(_trajectory(loaded, 50, seed=2), expected)
    np.testing.assert_array_equal(loaded.w, learner.w)

    learner.save(path)  # overwriting replaces the file whole
    np.testing.assert_array_equal(GPFRL.load(path).w, learner.w)


def test_loading_what_is_not_a_policy_fails_clearly(tmp_path: Path) -> None:
    with pytest.raises(PolicyFileError, match="cannot load"):
        GPFRL.load(tmp_path / "missing.npz")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a policy")
    with pytest.raises(PolicyFileError, match=r"junk\.npz"):
        GPFRL.load(junk)
    other = tmp_path / "other.npz"
    np.savez(other, a=np.zeros(3))
    with pytest.raises(PolicyFileError, match="not a GPFRL policy"):
        GPFRL.load(other)
    learner = GPFRL(small())
    good = tmp_path / "good.npz"
    learner.save(good)
    torn = tmp_path / "torn.npz"
    torn.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    with pytest.raises(PolicyFileError):
        GPFRL.load(torn)


def _members(policy: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(policy) as zf:
        return {name: zf.read(name) for name in zf.namelist()}


def _npy(array: np.ndarray, allow_pickle: bool = False) -> bytes:
    buf = io.BytesIO()
    np.save(buf, array, allow_pickle=allow_pickle)
    return buf.getvalue()


#: A zip member as :func:`_zip` writes it: name, stored bytes, method, CRC-32, size inflated.
Member = tuple[str, bytes, int, int, int]


def _zip(members: list[Member]) -> bytes:
    """A zip archive written by hand: (name, stored bytes, method, CRC-32, size inflated) per
    member, so that a member can be deflated data that zipfile would take minutes to make."""
    out, central = bytearray(), bytearray()
    for name, data, method, crc, size in members:
        offset, raw = len(out), name.encode()
        out += struct.pack("<IHHHHHIIIHH", 0x04034B50, 20, 0, method, 0, 0x21, crc, len(data),
                           size, len(raw), 0) + raw + data  # fmt: skip
        central += struct.pack("<IHHHHHHIIIHHHHHII", 0x02014B50, 20, 20, 0, method, 0, 0x21, crc,
                               len(data), size, len(raw), 0, 0, 0, 0, 0, offset) + raw  # fmt: skip
    return bytes(out + central + struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, len(members),
                                             len(members), len(central), len(out), 0))  # fmt: skip


def _stored(members: dict[str, bytes]) -> list[Member]:
    return [(n, d, zipfile.ZIP_STORED, zlib.crc32(d), len(d)) for n, d in members.items()]


def _deflated_zeros(name: str, shape: tuple[int, ...], mib: int) -> Member:
    """A member ``name``: an .npy header declaring float64 ``shape`` and ``mib`` MiB of zeros,
    deflated to about 1 KiB a MiB (one full-flushed block of zeros, repeated)."""
    buf = io.BytesIO()
    npformat.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False, "shape": shape})
    header, zeros = buf.getvalue(), bytes(1 << 20)
    deflate = zlib.compressobj(9, zlib.DEFLATED, -15)
    data = deflate.compress(header) + deflate.flush(zlib.Z_FULL_FLUSH)
    block = deflate.compress(zeros) + deflate.flush(zlib.Z_FULL_FLUSH)
    data += block * mib + deflate.flush()
    crc = zlib.crc32(header)
    for _ in range(mib):
        crc = zlib.crc32(zeros, crc)
    return name, data, zipfile.ZIP_DEFLATED, crc, len(header) + mib * len(zeros)


def test_a_small_policy_file_that_declares_a_huge_array_is_refused_before_it_is_inflated(
    tmp_path: Path,
) -> None:
    """A 1 MiB file whose actor weights inflate to 1 GiB: the header says so, and the file is
    refused from it, without allocating or inflating the array (well under a second)."""
    good = tmp_path / "good.npz"
    GPFRL(small()).save(good)
    members = _members(good)
    del members["state_w.npy"]
    bomb = tmp_path / "bomb.npz"
    bomb.write_bytes(_zip([*_stored(members), _deflated_zeros("state_w.npy", (1 << 27,), 1024)]))
    assert bomb.stat().st_size < 2 << 20
    with zipfile.ZipFile(bomb) as zf:  # a well-formed archive: what it declares is true
        assert zf.getinfo("state_w.npy").file_size > 1 << 30 and zf.testzip() is None

    tracemalloc.start()
    started = time.perf_counter()
    try:
        with pytest.raises(PolicyFileError, match=r"has shape \(134217728,\)"):
            GPFRL.load(bomb)
        elapsed = time.perf_counter() - started
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert elapsed < 0.5 and peak < 20 << 20, (elapsed, peak)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"extra.npy": _npy(np.zeros(3))}, "unexpected member 'extra.npy'"),
        ({"state_w.npy": _npy(np.array([{"a": 1}], dtype=object), allow_pickle=True)},
         "state_w.npy holds objects or records"),
        ({"state_w.npy": _npy(np.zeros((2, 1), dtype=np.float32))},
         "state_w.npy holds float32, expected float64"),
        ({"state_v.npy": _npy(np.zeros((2, 1), dtype=[("a", "<f8")]))},
         "state_v.npy holds objects or records"),
        ({"config.npy": _npy(np.array("x" * ((1 << 20) + 1)))}, "declares 1048577 characters"),
        ({"state_counters.npy": _npy(np.array([-5, 0, 0]))}, "negative step counts"),
        ({"state_M.npy": _npy(np.ones(2))[:-4]}, "state_M.npy: its data is not the 16 bytes"),
        ({"state_M.npy": _npy(np.ones(3))}, r"state_M.npy has shape \(3,\), expected \(2,\)"),
    ],
)  # fmt: skip
def test_a_policy_file_is_checked_member_by_member(
    tmp_path: Path, change: dict[str, bytes], message: str
) -> None:
    good = tmp_path / "good.npz"
    GPFRL(small()).save(good)
    bad = tmp_path / "bad.npz"
    bad.write_bytes(_zip(_stored({**_members(good), **change})))
    with pytest.raises(PolicyFileError, match=message):
        GPFRL.load(bad)


def test_a_policy_file_whose_learner_is_huge_is_refused_before_it_is_built(
    tmp_path: Path,
) -> None:
    """A configuration of 20 inputs with 3 functions each (3.5e9 rules) in a small file."""
    good = tmp_path / "good.npz"
    GPFRL(small()).save(good)
    cfg = LearnerConfig.from_dict(small()).to_dict()
    cfg["inputs"] = [{**cfg["inputs"][0], "name": f"d{i}", "mfs": cfg["inputs"][0]["mfs"]
                      + [{"shape": "centre", "centre": 0.3, "sigma": 0.1}]}
                     for i in range(20)]  # fmt: skip
    LearnerConfig.from_dict(cfg)  # a valid configuration
    members = {**_members(good), "config.npy": _npy(np.array(json.dumps(cfg)))}
    bad = tmp_path / "bad.npz"
    bad.write_bytes(_zip(_stored(members)))
    started = time.perf_counter()
    with pytest.raises(PolicyFileError, match="3486784401 weights, more than 1048576"):
        GPFRL.load(bad)
    assert time.perf_counter() - started < 0.5


@pytest.mark.parametrize(
    ("name", "value"), [("w", math.inf), ("v", -math.inf), ("p_old", math.nan)]
)
def test_a_policy_that_is_not_finite_is_refused_at_load(
    tmp_path: Path, name: str, value: float
) -> None:
    """Weights or a state that diverged would send zeros, or fail the next step: refused."""
    learner = GPFRL(load_config(LEARNERS / "khepera_appendix_d.yaml"))
    learner.reset(np.zeros(4))
    learner.step(np.zeros(4), r=0.0)
    getattr(learner.state, name).flat[0] = value
    path = tmp_path / "diverged.npz"
    learner.save(path)
    with pytest.raises(PolicyFileError, match=f"{name} holds values that are not finite"):
        GPFRL.load(path)


def _save_forever(path: Path) -> None:
    """A child process: learn and save to ``path`` until it is killed."""
    learner = GPFRL(_noisy_khepera())
    learner.reset(np.zeros(4))
    while True:
        learner.step(np.full(4, 0.2), r=0.0)
        learner.save(path)


def test_a_save_killed_half_way_leaves_the_previous_policy_and_a_temporary_removed_later(
    tmp_path: Path,
) -> None:
    """SIGKILL at random times during back-to-back saves: the policy always loads (the last
    save that finished), and the temporaries left are exactly what ``remove_temporary_files``
    removes, nothing else next to it."""
    from gpfrl_core.learner import remove_temporary_files, temporary_files

    path = tmp_path / "policy.npz"
    GPFRL(_noisy_khepera()).save(path)
    others = [tmp_path / ".policy.npz.tmp", tmp_path / ".other.npz.abcd1234.tmp",
              tmp_path / "policy.npz.abcd1234.tmp", tmp_path / ".policy.npz.abcd1234.tmp.keep"]
    for other in others:  # fmt: skip
        other.write_text("not a temporary of a save to policy.npz\n")
    rng = np.random.default_rng(0)
    fork = multiprocessing.get_context("fork")
    left = 0
    for _ in range(12):
        child = fork.Process(target=_save_forever, args=(path,))
        child.start()
        time.sleep(rng.uniform(0.05, 0.15))
        os.kill(child.pid, signal.SIGKILL)
        child.join()
        assert GPFRL.load(path).steps >= 0  # complete: the previous policy or the new one
        leftovers = temporary_files(path)
        left += len(leftovers)
        assert remove_temporary_files(path) == leftovers  # as the next start does
        assert temporary_files(path) == []
    assert sorted(tmp_path.iterdir()) == sorted([path, *others])
    print(f"{left} of 12 kills left a temporary")


def test_inputs_and_rewards_are_checked() -> None:
    learner = GPFRL(load_config(LEARNERS / "khepera_appendix_d.yaml"))
    learner.reset(np.zeros(4))
    with pytest.raises(ValueError, match="expected 4 inputs"):
        learner.step([0.1, 0.2], r=0.0)
    with pytest.raises(ValueError, match="finite"):
        learner.step([0.1, math.nan, 0.0, 0.0], r=0.0)
    with pytest.raises(ValueError, match="one reward or 4"):
        learner.step(np.zeros(4), r=[0.0, 1.0])
    with pytest.raises(ValueError, match="finite"):
        learner.step(np.zeros(4), r=math.inf)


@pytest.mark.parametrize("name", ["khepera_appendix_d", "cartpole_appendix_b"])
def test_shipped_configurations_load(name: str) -> None:
    cfg = load_config(LEARNERS / f"{name}.yaml")
    assert cfg.n_rules == 16
    learner = GPFRL(cfg)
    u = learner.reset(np.zeros(4))
    assert u.shape == (cfg.selection.n_outputs,)


def test_the_uncompiled_fallback_learns_identically(tmp_path: Path) -> None:
    """On a machine without numba (a stock ROS image) the same functions run as Python."""
    script = tmp_path / "run.py"
    script.write_text(
        "import json, sys\n"
        "import numpy as np\n"
        "from gpfrl_core import GPFRL, jit, load_config\n"
        f"cfg = load_config({str(LEARNERS / 'khepera_appendix_d.yaml')!r})\n"
        "cfg = cfg.replace(exploration={'width': 'text'}, seed=11)\n"
        "learner = GPFRL(cfg)\n"
        "learner.reset(np.zeros(4))\n"
        "rng = np.random.default_rng(5)\n"
        "for _ in range(30):\n"
        "    x = rng.uniform(0.0, 0.6, size=4)\n"
        "    learner.step(x, np.where(x >= 0.15, -1.0, 0.0))\n"
        "json.dump({'jit': jit.JIT_ENABLED, 'w': learner.w.tolist()}, sys.stdout)\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    runs = {}
    for flag in ("0", "1"):
        out = subprocess.run(
            [sys.executable, str(script)], env={**env, "GPFRL_NO_JIT": flag},
            capture_output=True, text=True, check=True, timeout=120,
        )  # fmt: skip
        runs[flag] = json.loads(out.stdout)
    assert runs["1"]["jit"] is False
    np.testing.assert_allclose(runs["0"]["w"], runs["1"]["w"], rtol=1e-12, atol=1e-12)


# --- configuration errors ----------------------------------------------------------------------
def _with(path: str, value: Any) -> dict[str, Any]:
    cfg = copy.deepcopy(small())
    node: Any = cfg
    keys = path.replace("]", "").replace("[", ".").split(".")
    for key in keys[:-1]:
        node = node[int(key)] if key.isdigit() else node.setdefault(key, {})
    last = keys[-1]
    if value is _DELETE:
        del node[last]
    else:
        node[int(last) if last.isdigit() else last] = value
    return cfg


_DELETE = object()


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        ("actor.alpa", 1.0, r"actor\.alpa: unknown key"),
        ("colour", "red", r"colour: unknown key"),
        ("actor.alpha", "fast", r"actor\.alpha: expected a number"),
        ("actor.alpha", True, r"actor\.alpha: expected a number"),
        ("actor.alpha", -1.0, r"actor\.alpha: must be >= 0"),
        ("critic.gamma", 1.5, r"critic\.gamma: must be in \[0, 1\]"),
        ("actor.clamp", [5.0, -5.0], r"actor\.clamp: needs \[lo, hi\]"),
        ("actor.clamp", [1.0], r"actor\.clamp: expected 2 values"),
        ("firing.tnorm", "max", r"firing\.tnorm: 'max' is not one of product, min"),
        ("inputs[0].mfs[1].sigma", 0.0, r"inputs\[0\]\.mfs\[1\]\.sigma: must be > 0"),
        ("inputs[0].mfs[1].shape", "middle", r"inputs\[0\]\.mfs\[1\]\.shape"),
        ("inputs[0].mfs", [], r"inputs\[0\]\.mfs: needs at least one"),
        ("inputs[0].name", _DELETE, r"inputs\[0\]\.name: missing"),
        ("selection", _DELETE, r"selection: missing"),
        ("agents", ["a", "b"], r"selection\.kind: bang_bang needs exactly one agent"),
        ("selection.behaviours", [[1.0, 1.0]], r"selection\.behaviours: only used by"),
        ("seed", 1.5, r"seed: expected an integer"),
        ("critic.beta", math.nan, r"critic\.beta: must be finite"),
        ("credit.actor_trace", 1.0, r"credit\.actor_trace: must be in \[0, 1\) or null"),
        ("credit.actor_trace", "long", r"credit\.actor_trace: expected a number"),
    ],
)
def test_configuration_errors_name_the_key(path: str, value: Any, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        LearnerConfig.from_dict(_with(path, value))


def test_behaviour_vectors_must_match_the_agents() -> None:
    cfg = small(agents=["a", "b"])
    cfg["selection"] = {"kind": "behaviour_mix", "behaviours": [[1.0, 1.0]]}
    with pytest.raises(ValueError, match=r"selection\.behaviours: needs one vector per agent"):
        LearnerConfig.from_dict(cfg)


def test_yaml_file_errors_name_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("actor: {alpha: [\n")
    with pytest.raises(ValueError, match=r"bad\.yaml: not valid YAML"):
        load_config(bad)
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text("inputs: []\n")
    with pytest.raises(ValueError, match=r"wrong\.yaml: .*agents: missing"):
        load_config(wrong)
    with pytest.raises(ValueError, match="cannot read"):
        load_config(tmp_path / "absent.yaml")


def test_configuration_round_trips_through_plain_data() -> None:
    cfg = load_config(LEARNERS / "cartpole_appendix_b.yaml")
    assert LearnerConfig.from_dict(json.loads(json.dumps(cfg.to_dict()))) == cfg


def test_a_frozen_policy_acts_without_learning() -> None:
    learner = GPFRL(load_config(LEARNERS / "khepera_appendix_d.yaml"))
    learner.reset(np.zeros(4))
    for _ in range(20):
        learner.step([0.5, 0.0, 0.0, 0.0], r=[-1.0, 0.0, 0.0, 0.0])
    w, v = learner.w.copy(), learner.v.copy()
    u_near = learner.exploit([0.5, 0.0, 0.0, 0.0])
    u_far = learner.exploit([0.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(learner.w, w)
    np.testing.assert_array_equal(learner.v, v)
    assert u_near.sum() < u_far.sum()  # forward is switched off where the front was near


def test_correlated_exploration_carries_the_noise_over_and_is_validated() -> None:
    def noise(correlation: float) -> np.ndarray:
        cfg = small(exploration={"width": "constant", "sigma0": 0.3,
                                 "correlation": correlation})  # fmt: skip
        learner = GPFRL(cfg)
        learner.reset([0.2])
        out = []
        for _ in range(3000):
            learner.step([0.2], r=0.0)
            out.append(learner.state.eta[0])
        return np.asarray(out)

    for correlation in (0.0, 0.9):
        eta = noise(correlation)
        lag1 = np.corrcoef(eta[:-1], eta[1:])[0, 1]
        assert lag1 == pytest.approx(correlation, abs=0.05)
        assert eta.std() == pytest.approx(0.3, rel=0.15)
    with pytest.raises(ConfigError, match=r"exploration\.correlation"):
        GPFRL(small(exploration={"width": "constant", "sigma0": 0.3, "correlation": 1.0}))
    with pytest.raises(ConfigError, match=r"exploration\.correlation"):
        GPFRL(small(actor={"alpha": 1.0, "clamp": None, "action_credit": "sign"},
                    exploration={"width": "constant", "sigma0": 0.3, "correlation": 0.5}))


def test_exploration_credit_multiplies_the_step_by_the_noise_taken() -> None:
    cfg = small(
        credit={"state": "previous"},
        actor={"action_credit": "noise"},
        exploration={"width": "constant", "sigma0": 0.3},
    )
    learner = GPFRL(cfg)
    learner.reset([0.2])
    eta = learner.state.eta[0]
    assert eta != 0.0
    learner.step([0.4], r=-1.0)
    np.testing.assert_allclose(learner.w[:, 0], -1.0 * np.array([1.0, E2]) * eta * 2.0)
    np.testing.assert_allclose(learner.state.e[:, 0], np.array([1.0, E2]) * eta)


def test_a_mirrored_learner_learns_each_state_s_image_too() -> None:
    """``mirror``: what is learned with an obstacle ahead-left is learned ahead-right too;
    the held reflex (turn right where the front is near) stays, and its image learns apart."""
    reflex = load_config(LEARNERS / "khepera_reflex.yaml").to_dict()
    pair = [["front_left", "front_right"], ["turn_left", "turn_right"]]
    cfg = {**reflex, "actor": {**reflex["actor"], "prior": []}, "mirror": pair}
    plain = {**cfg, "mirror": []}
    learners = [GPFRL(c) for c in (cfg, plain, {**reflex, "mirror": pair})]
    rng = np.random.default_rng(3)
    for learner in learners:
        learner.reset(np.zeros(4))
    for _ in range(200):  # obstacles on the left only; turning left there collides
        x = np.array([rng.uniform(0.0, 0.05), 0.0, rng.uniform(0.0, 0.3), 0.0])
        r = [0.1, 0.0, -1.0 if x[2] > 0.15 else 0.1, 0.1]
        for learner in learners:
            learner.step(x, r)
    mirrored, untied, held = learners
    left = np.array([0.0, 0.0, 0.25, 0.0])
    right = left[[0, 1, 3, 2]]  # front_left and front_right swapped
    u_left, u_right = mirrored.exploit(left), mirrored.exploit(right)
    np.testing.assert_allclose(u_right, u_left[::-1])  # [left, right] wheels swap
    assert u_left[1] < u_left[0]  # it turns away from the left, to the right
    p_left, p_right = untied.exploit(left), untied.exploit(right)
    assert not np.allclose(p_right, p_left[::-1])  # untied, the right side learned nothing
    # with the reflex: held where declared, and the other weights still tied
    front_near = GPFRL(reflex).w[:, 3] == 1.0  # the held turn-right weights
    np.testing.assert_array_equal(held.w[front_near, 3], 1.0)
    tied = held.params.mirror_w
    pairs = [(a, b) for a, b in enumerate(tied) if b > a]
    assert pairs and all(held.w.flat[a] == held.w.flat[b] for a, b in pairs)
    assert any(held.w.flat[a] != 0.0 for a, _ in pairs)  # they learned, and alike
    for bad, message in (([["front_left", "turn_left"]], "not two inputs nor two agents"),
                         ([["front_left", "front_left"]], "two different names"),
                         ([["front_left", "back"], ["back", "front"]], "'back' is paired twice")):
        with pytest.raises(ConfigError, match=f"mirror.*{message}"):
            LearnerConfig.from_dict({**cfg, "mirror": bad})
    uneven = copy.deepcopy(cfg)
    uneven["inputs"][3]["mfs"] = uneven["inputs"][3]["mfs"][:1]
    with pytest.raises(ConfigError, match="as many membership functions"):
        LearnerConfig.from_dict(uneven)


def test_mirror_rules_symmetric_ties_only_within_the_rules_that_are_their_own_image() -> None:
    """``mirror_rules: symmetric``: where the robot sees the same on both sides (front_left
    and front_right on one function) its two turns learn as one; a rule that sees one side
    near learns apart from its image."""
    reflex = load_config(LEARNERS / "khepera_reflex.yaml").to_dict()
    pair = [["front_left", "front_right"], ["turn_left", "turn_right"]]
    cfg = {**reflex, "actor": {**reflex["actor"], "prior": []}, "mirror": pair,
           "mirror_rules": "symmetric"}  # fmt: skip
    learner = GPFRL(cfg)
    learner.reset(np.zeros(4))
    rng = np.random.default_rng(4)
    for _ in range(200):  # obstacles on the left only; turning left collides, right pays
        x = np.array([0.0, 0.0, rng.uniform(0.0, 0.3), 0.0])
        learner.step(x, [0.1, 0.0, -1.0 if x[2] > 0.15 else 0.1, 0.1])
    w = learner.w  # rule j = 8 front + 4 back + 2 front_left + front_right (0: far, 1: near)
    assert w[0, 2] == w[0, 3] != 0.0  # nothing near: the two turns learned alike
    assert w[2, 2] != w[1, 3]  # near ahead-left, and its image ahead-right: apart
    left = np.array([0.0, 0.0, 0.25, 0.0])
    u_left, u_right = learner.exploit(left), learner.exploit(left[[0, 1, 3, 2]])
    assert u_left[1] < u_left[0]  # learned: turn away from the left
    assert not np.allclose(u_right, u_left[::-1])  # its image, one side near, learned apart
    partners = learner.params.mirror_w.reshape(learner.w.shape)
    assert (partners >= 0).sum() == 16  # 8 rules of 16 symmetric, two turning agents each
    with pytest.raises(ConfigError, match="mirror_rules: 'images' is not one of all, symmetric"):
        LearnerConfig.from_dict({**cfg, "mirror_rules": "images"})


def test_the_exploration_scale_widens_or_narrows_each_agent_s_noise() -> None:
    cfg = load_config(LEARNERS / "khepera_reflex.yaml").to_dict()
    cfg["exploration"] = {"width": "constant", "sigma0": 0.2}
    learner = GPFRL(cfg)
    learner.reset(np.zeros(4))
    np.testing.assert_allclose(learner.state.sigma, 0.2)  # 1: as configured
    learner.exploration_scale = 0.0
    quiet = learner.exploit(np.zeros(4))
    np.testing.assert_array_equal(learner.state.sigma, 0.0)
    np.testing.assert_array_equal(quiet, GPFRL({**cfg, "exploration": {"width": "none"}})
                                  .exploit(np.zeros(4)))  # no noise at all  # fmt: skip
    learner.exploration_scale = [0.0, 0.0, 2.0, 2.0]
    learner.step(np.zeros(4), [0.0] * 4)
    np.testing.assert_allclose(learner.state.sigma, [0.0, 0.0, 0.4, 0.4])
    for bad in (-1.0, float("nan"), [1.0, 1.0], "wide"):
        with pytest.raises(ValueError, match="exploration_scale"):
            learner.exploration_scale = bad
    np.testing.assert_array_equal(learner.exploration_scale, [0.0, 0.0, 2.0, 2.0])  # kept
