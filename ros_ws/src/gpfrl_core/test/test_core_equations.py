"""Each equation kernel against values worked out by hand for small cases, and its limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gpfrl_core import actor, critic, exploration, fuzzy, selection

INF = math.inf
NO_MIRROR = np.zeros(0, dtype=np.int64)  # no weights tied


# --- eq. 5.1 ------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("x", "shape", "expected"),
    [
        (0.1, fuzzy.LEFT_SHOULDER, 1.0),  # at or below the centre: 1
        (0.2, fuzzy.LEFT_SHOULDER, 1.0),
        (0.28, fuzzy.LEFT_SHOULDER, math.exp(-0.5)),  # one sigma above
        (0.36, fuzzy.LEFT_SHOULDER, math.exp(-2.0)),  # two sigmas above
        (0.12, fuzzy.CENTRE, math.exp(-0.5)),  # the centre shape is symmetric
        (0.28, fuzzy.CENTRE, math.exp(-0.5)),
        (0.2, fuzzy.CENTRE, 1.0),
        (0.12, fuzzy.RIGHT_SHOULDER, math.exp(-0.5)),  # one sigma below
        (0.2, fuzzy.RIGHT_SHOULDER, 1.0),  # at or above the centre: 1
        (0.9, fuzzy.RIGHT_SHOULDER, 1.0),
    ],
)
def test_membership_eq_5_1(x: float, shape: int, expected: float) -> None:
    assert fuzzy.membership(x, 0.2, 0.08, shape) == pytest.approx(expected, rel=1e-12)


def test_fuzzify_reads_each_functions_own_input() -> None:
    x = np.array([0.0, 1.0])
    mf_input = np.array([0, 0, 1, 1])
    centres = np.array([0.0, 1.0, 0.0, 1.0])
    sigmas = np.ones(4)
    shapes = np.array([fuzzy.LEFT_SHOULDER, fuzzy.RIGHT_SHOULDER] * 2)
    mu = np.zeros(4)
    fuzzy.fuzzify(x, mf_input, centres, sigmas, shapes, mu)
    np.testing.assert_allclose(mu, [1.0, math.exp(-0.5), math.exp(-0.5), 1.0])


# --- rule grid and eq. 5.5 / 5.6 --------------------------------------------------------------
def test_rule_grid_orders_the_first_input_slowest() -> None:
    np.testing.assert_array_equal(fuzzy.rule_grid([2, 2]), [[0, 2], [0, 3], [1, 2], [1, 3]])
    grid = fuzzy.rule_grid([2, 3, 2])
    assert grid.shape == (12, 3)
    assert grid[0].tolist() == [0, 2, 5] and grid[-1].tolist() == [1, 4, 6]
    assert len({tuple(r) for r in grid}) == 12  # every combination once
    assert fuzzy.rule_grid([2, 2, 2, 2]).shape == (16, 4)  # the dissertation's 16 rules


def test_rule_grid_refuses_an_input_without_functions() -> None:
    with pytest.raises(ValueError, match="at least one"):
        fuzzy.rule_grid([2, 0])


def test_firing_product_and_minimum_eq_5_5() -> None:
    mu = np.array([0.5, 0.25, 0.8, 0.1])
    rules = fuzzy.rule_grid([2, 2])
    M = np.zeros(4)
    fuzzy.firing_strengths(mu, rules, fuzzy.PRODUCT, 0.0, M)
    np.testing.assert_allclose(M, [0.4, 0.05, 0.2, 0.025])
    fuzzy.firing_strengths(mu, rules, fuzzy.MINIMUM, 0.0, M)
    np.testing.assert_allclose(M, [0.5, 0.1, 0.25, 0.1])
    fuzzy.firing_strengths(mu, rules, fuzzy.MINIMUM, 0.3, M)  # appendix B's floor
    np.testing.assert_allclose(M, [0.5, 0.3, 0.3, 0.3])


def test_basis_functions_eq_5_6_sum_to_one_and_survive_zero_firing() -> None:
    out = np.zeros(3)
    fuzzy.normalise_basis(np.array([1.0, 3.0, 0.0]), out)
    np.testing.assert_allclose(out, [0.25, 0.75, 0.0])
    fuzzy.normalise_basis(np.zeros(3), out)
    np.testing.assert_array_equal(out, np.zeros(3))


# --- eq. 5.2 - 5.4 ------------------------------------------------------------------------------
def test_s_functions_eq_5_3_and_signed() -> None:
    assert actor.s_function(0.0, actor.LOGISTIC) == 0.5
    assert actor.s_function(math.log(3.0), actor.LOGISTIC) == pytest.approx(0.75)
    assert actor.s_function(0.0, actor.SIGNED) == 0.0
    assert actor.s_function(math.log(3.0), actor.SIGNED) == pytest.approx(0.5)
    assert actor.s_function(-800.0, actor.LOGISTIC) == 0.0  # saturates, no overflow error
    assert actor.s_function(800.0, actor.SIGNED) == 1.0


def test_success_probabilities_eq_5_2_with_and_without_normalisation() -> None:
    w = np.array([[0.0, math.log(3.0)], [math.log(3.0), math.log(3.0)]])
    rho = np.zeros((2, 2))
    actor.success_probabilities(w, actor.LOGISTIC, False, rho)
    np.testing.assert_allclose(rho, [[0.5, 0.75], [0.75, 0.75]])
    actor.success_probabilities(w, actor.LOGISTIC, True, rho)
    np.testing.assert_allclose(rho, [[0.4, 0.5], [0.6, 0.5]])  # each agent's column sums to 1


def test_action_probabilities_eq_5_4() -> None:
    P = np.zeros(2)
    rho = np.array([[0.2, 1.0], [0.6, 0.0]])
    actor.action_probabilities(np.array([1.0, 3.0]), rho, P)
    np.testing.assert_allclose(P, [(0.2 + 1.8) / 4.0, 0.25])
    # equal memberships: P is the plain mean of the rules' probabilities
    actor.action_probabilities(np.array([0.7, 0.7]), rho, P)
    np.testing.assert_allclose(P, [0.4, 0.5])
    # no rule fires: no probability, and no NaN
    actor.action_probabilities(np.zeros(2), rho, P)
    np.testing.assert_array_equal(P, [0.0, 0.0])
    # a rule that does not fire adds nothing, even a broken (NaN) one
    actor.action_probabilities(np.array([0.0, 2.0]), np.array([[math.nan], [0.3]]), P[:1])
    assert P[0] == pytest.approx(0.3)


# --- actor step factors and update ------------------------------------------------------------
def _factors(w: list[float], s_kind: int, kind: int, guard: float = 0.0) -> np.ndarray:
    wa = np.array(w, dtype=float).reshape(-1, 1)
    rho = np.zeros_like(wa)
    actor.success_probabilities(wa, s_kind, False, rho)
    g = np.zeros_like(wa)
    actor.gradient_factors(wa, rho, s_kind, kind, guard, g)
    return g[:, 0]


def test_gradient_factor_of_appendix_d() -> None:
    # (1 / rho) e^-w with rho = S(w): at w = 0 that is 2; at w = ln 3: (4/3)(1/3) = 4/9
    np.testing.assert_allclose(
        _factors([0.0, math.log(3.0)], actor.LOGISTIC, actor.GRAD_CODE), [2.0, 4.0 / 9.0]
    )


def test_gradient_factor_is_lopsided() -> None:
    """docs/gpfrl.md#lopsided-actor-factor"""
    g = _factors([-3.0, 3.0], actor.LOGISTIC, actor.GRAD_CODE)
    assert g[0] > 400.0 * g[1]  # negative weights get large steps, positive ones almost none


def test_gradient_factor_of_appendix_a_multiplies_by_the_sum_of_s() -> None:
    w = [0.0, math.log(3.0)]
    expected = np.array([2.0, 4.0 / 9.0]) * (0.5 + 0.75)
    np.testing.assert_allclose(_factors(w, actor.LOGISTIC, actor.GRAD_SUM_S), expected)


def test_bounded_gradient_factor_is_the_derivative_of_s() -> None:
    np.testing.assert_allclose(_factors([0.0], actor.LOGISTIC, actor.GRAD_S_DERIVATIVE), [0.25])
    np.testing.assert_allclose(_factors([0.0], actor.SIGNED, actor.GRAD_S_DERIVATIVE), [0.5])
    assert np.all(_factors([-40.0, 40.0], actor.LOGISTIC, actor.GRAD_S_DERIVATIVE) < 1e-12)


def test_signed_s_at_zero_weight_gives_an_infinite_factor_unless_guarded() -> None:
    # appendix B: rho = 2/(1+e^0) - 1 = 0, so (1/rho) e^0 is infinite
    # (docs/gpfrl.md#infinite-actor-factor-and-nan-in-appendix-b)
    assert _factors([0.0], actor.SIGNED, actor.GRAD_CODE)[0] == INF
    np.testing.assert_allclose(_factors([0.0], actor.SIGNED, actor.GRAD_CODE, 0.01), [100.0])


def test_actor_update_by_hand_and_clamped() -> None:
    w = np.zeros((2, 1))
    g = np.full((2, 1), 2.0)
    e = np.array([[1.0], [0.5]])
    actor.actor_update(w, 1.0, np.array([-1.0]), e, g, -5.0, 5.0, NO_MIRROR)
    np.testing.assert_allclose(w[:, 0], [-2.0, -1.0])  # w += alpha rbar M g
    actor.actor_update(w, 7.0, np.array([-1.0]), e, g, -5.0, 5.0, NO_MIRROR)
    np.testing.assert_allclose(w[:, 0], [-5.0, -5.0])  # appendix D's clamp
    actor.actor_update(w, 7.0, np.array([-1.0]), e, g, -5.0, 5.0, NO_MIRROR)
    np.testing.assert_allclose(w[:, 0], [-5.0, -5.0])  # saturated weights stay at the clamp


def test_actor_update_leaves_nan_as_the_c_code_does() -> None:
    w = np.zeros((1, 1))
    g = np.array([[INF]])
    actor.actor_update(w, 1.0, np.array([0.0]), np.ones((1, 1)), g, -10.0, 10.0, NO_MIRROR)
    assert math.isnan(w[0, 0])  # 0 * inf: NaN, not hidden by the clamp


def test_tied_weights_take_their_partners_step_too() -> None:
    w = np.zeros((2, 2))
    e = np.array([[1.0, 0.0], [0.0, 0.0]])  # rule 0, agent 0 alone was eligible
    mirror = np.array([3, -1, -1, 0], dtype=np.int64)  # (0, 0) and (1, 1) tied
    actor.actor_update(w, 1.0, np.array([2.0, 2.0]), e, np.ones((2, 2)), -5.0, 5.0, mirror)
    np.testing.assert_allclose(w, [[2.0, 0.0], [0.0, 2.0]])
    v = np.zeros((2, 2))
    critic.critic_update(v, 0.5, critic.TD, np.array([1.0, 0.0]), np.array([1.0, 0.0]), -10,
                         10, mirror)  # fmt: skip
    np.testing.assert_allclose(v, [[0.5, 0.0], [0.0, 0.5]])


# --- eq. 5.10, 5.11, 5.19 ----------------------------------------------------------------------
def test_prediction_eq_5_11() -> None:
    p = np.zeros(2)
    critic.predictions(np.array([1.0, 0.5]), np.array([[2.0, -1.0], [4.0, 1.0]]), p)
    np.testing.assert_allclose(p, [4.0, -0.5])


def test_internal_reinforcement_eq_5_10_and_appendix_c() -> None:
    rbar = np.zeros(1)
    r, p, p_old = np.array([-1.0]), np.array([2.0]), np.array([0.5])
    critic.internal_reinforcement(r, p, p_old, 0.9, critic.TD_TEXT, rbar)
    assert rbar[0] == pytest.approx(-1.0 + 0.9 * 2.0 - 0.5)
    critic.internal_reinforcement(r, p, p_old, 0.9, critic.TD_APPENDIX_C, rbar)
    assert rbar[0] == pytest.approx(-1.0 + 0.9 * (2.0 - 0.5))


def test_critic_update_eq_5_19_printed_and_td_directions() -> None:
    v = np.zeros((2, 1))
    critic.critic_update(v, 0.1, critic.PRINTED, np.array([-1.0]), np.array([1.0, 0.5]), -10, 10,
                         NO_MIRROR)
    np.testing.assert_allclose(v[:, 0], [0.1, 0.05])  # v -= beta rbar M: climbs on a failure
    v[:] = 0.0
    critic.critic_update(v, 0.1, critic.TD, np.array([-1.0]), np.array([1.0, 0.5]), -10, 10,
                         NO_MIRROR)
    np.testing.assert_allclose(v[:, 0], [-0.1, -0.05])
    critic.critic_update(v, 100.0, critic.TD, np.array([-1.0]), np.array([1.0, 0.5]), -10, 10,
                         NO_MIRROR)
    np.testing.assert_allclose(v[:, 0], [-10.0, -10.0])  # appendix D's clamp


# --- eq. 5.7, 5.8 ------------------------------------------------------------------------------
def test_noise_widths_at_zero_and_their_direction() -> None:
    w = exploration.noise_width
    assert w(exploration.NOISE_TEXT, 0.0, 0.0, 0.0) == 0.5
    assert w(exploration.NOISE_TABLE, 0.0, 0.0, 0.0) == 0.0
    assert w(exploration.NOISE_TABLE, 0.0, 0.5, 0.0) == pytest.approx(math.tanh(0.5))
    assert w(exploration.NOISE_GRID, 0.0, 0.0, 0.0) == 0.0
    assert w(exploration.NOISE_GRID, 1.0, 0.0, 0.0) == pytest.approx(math.tanh(0.5))
    assert w(exploration.NOISE_CARTPOLE, 0.0, 0.0, 0.0) == 0.5
    # appendix B: the width shrinks as the prediction grows
    assert w(exploration.NOISE_CARTPOLE, 2.0, 0, 0) < w(exploration.NOISE_CARTPOLE, 0.0, 0, 0)
    assert w(exploration.NOISE_CONSTANT, 3.0, 3.0, 0.2) == 0.2
    assert w(exploration.NOISE_NONE, 3.0, 3.0, 0.2) == 0.0
    # fades where the critic predicts no failure, widest where it predicts certain failure
    assert w(exploration.NOISE_PREDICTED_FAILURE, 0.0, 0.0, 0.2) == 0.0
    assert w(exploration.NOISE_PREDICTED_FAILURE, -0.5, 0.0, 0.2) == pytest.approx(0.1)
    assert w(exploration.NOISE_PREDICTED_FAILURE, -3.0, 0.0, 0.2) == 0.2
    assert w(exploration.NOISE_PREDICTED_FAILURE, 0.7, 0.0, 0.2) == 0.0
    # with a baseline it explores where the prediction falls below it (progress stopped)
    assert w(exploration.NOISE_PREDICTED_FAILURE, 1.0, 0.0, 0.2, 1.5) == pytest.approx(0.1)
    assert w(exploration.NOISE_PREDICTED_FAILURE, 2.0, 0.0, 0.2, 1.5) == 0.0


def test_noise_scale_and_clip() -> None:
    assert exploration.noise(0.5, 2.0, 0.1, INF) == pytest.approx(0.1)  # appendix B: /10
    assert exploration.noise(0.8, 3.0, 1.0, 1.0) == 1.0  # appendix A: clipped at +-1
    assert exploration.noise(0.8, -3.0, 1.0, 1.0) == -1.0


def test_correlated_noise_keeps_part_of_the_last_deviation() -> None:
    assert exploration.correlated(0.4, -0.2, 0.0, INF) == -0.2  # 0: eq. 5.7's fresh draw
    c = 0.8
    assert exploration.correlated(0.5, 0.1, c, INF) == pytest.approx(0.4 + 0.6 * 0.1)
    assert exploration.correlated(0.9, 0.9, c, 1.0) == 1.0  # the clip still holds
    # an AR(1) process: a constant width keeps its spread, and a deviation lasts
    rng = np.random.default_rng(3)
    eta, seq = 0.0, []
    for z in rng.standard_normal(20000):
        eta = exploration.correlated(eta, 0.3 * z, 0.95, INF)
        seq.append(eta)
    arr = np.asarray(seq)
    assert arr.std() == pytest.approx(0.3, rel=0.1)
    assert np.corrcoef(arr[:-1], arr[1:])[0, 1] == pytest.approx(0.95, abs=0.02)


# --- action selections -------------------------------------------------------------------------
def _select(kind: int, P: list[float], eta: list[float] | None = None, **kw: float) -> tuple:
    Pa = np.array(P, dtype=float)
    etaa = np.zeros_like(Pa) if eta is None else np.array(eta, dtype=float)
    behaviours = np.array(kw.pop("behaviours", np.zeros((len(P), 1))), dtype=float)
    args = {"gain": 1.0, "limit": INF, "epsilon": 0.0, "threshold": 0.5, "low": -1.0,
            "high": 1.0, "uniform": 0.0}  # fmt: skip
    args.update(kw)
    u = np.zeros(behaviours.shape[1])
    chosen = selection.select_action(
        kind, Pa, etaa, behaviours, args["gain"], args["limit"], args["epsilon"],
        args["threshold"], args["low"], args["high"], args["uniform"], u,
    )  # fmt: skip
    return chosen, u


def test_argmax_of_table_5_1_adds_the_noise() -> None:
    assert _select(selection.ARGMAX, [0.2, 0.5, 0.4])[0] == 1
    assert _select(selection.ARGMAX, [0.2, 0.5, 0.4], [0.0, 0.0, 0.2])[0] == 2


def test_argmax_threshold_of_appendix_a_picks_at_random_on_ties_or_below_epsilon() -> None:
    A = selection.ARGMAX_THRESHOLD
    assert _select(A, [0.2, 0.5, 0.4, 0.1], epsilon=0.01, uniform=0.9)[0] == 1
    assert _select(A, [0.5, 0.5, 0.4, 0.1], epsilon=0.01, uniform=0.9)[0] == 3  # tie
    assert _select(A, [0.5, 0.5, 0.4, 0.1], epsilon=0.01, uniform=0.3)[0] == 1
    assert _select(A, [0.001, 0.0, 0.0, 0.0], epsilon=0.01, uniform=0.6)[0] == 2  # below eps


def test_argmax_skips_nan_as_matlab_max_does() -> None:
    nan = math.nan
    assert _select(selection.ARGMAX, [nan, 0.2, 0.5, 0.4])[0] == 2
    assert _select(selection.ARGMAX_THRESHOLD, [nan, 0.2, 0.5], epsilon=0.01)[0] == 2
    assert _select(selection.ARGMAX_THRESHOLD, [nan, nan], uniform=0.7)[0] == 1  # all NaN


def test_behaviour_mix_of_appendix_d() -> None:
    behaviours = [[2.5, 2.5], [-1.0, -1.0], [-1.0, 1.0], [1.0, -1.0]]
    chosen, u = _select(
        selection.BEHAVIOUR_MIX, [1.0, 0.0, 0.5, 0.0], behaviours=behaviours, gain=12000.0
    )
    assert chosen == -1
    np.testing.assert_allclose(u, [12000.0 * (2.5 - 0.5), 12000.0 * (2.5 + 0.5)])
    _, u = _select(selection.BEHAVIOUR_MIX, [1.0, 0.0, 0.0, 0.0], behaviours=behaviours,
                   gain=12000.0, limit=20000.0)  # fmt: skip
    np.testing.assert_allclose(u, [20000.0, 20000.0])


def test_signed_output_of_appendix_b_and_bang_bang_of_appendix_c() -> None:
    _, u = _select(selection.SIGNED_OUTPUT, [0.3], [0.05], gain=10.0, limit=10.0)
    assert u[0] == pytest.approx(3.5)
    _, u = _select(selection.SIGNED_OUTPUT, [0.9], [0.5], gain=10.0, limit=10.0)
    assert u[0] == 10.0
    _, u = _select(selection.BANG_BANG, [0.6], low=-24.0, high=24.0)
    assert u[0] == 24.0
    _, u = _select(selection.BANG_BANG, [0.6], [-0.2], low=-24.0, high=24.0)
    assert u[0] == -24.0
