"""TEXPLORE: the randomized trees, UCT over a known model, and episodes on the toy map."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rfseek.agents import TexploreAgent, make_agent
from rfseek.agents.base import EpochResult
from rfseek.agents.texplore import fit_tree_table, uct_plan
from rfseek.agents.texplore_plan import (
    MAX_TABLE_ROLLOUTS,
    ucb_table,
    uct_plan_reference,
    uct_plan_with,
)
from rfseek.engine import EpisodeSpec
from rfseek.errors import ConfigError
from rfseek.world import builtin_map

from .test_bayes import assert_beats_random_walk, assert_flies_free_space, assert_repeats_exactly

TOY = builtin_map("toy")


def test_tree_learns_a_reward_that_depends_on_the_action() -> None:
    rng = np.random.default_rng(0)
    a = rng.integers(0, 8, size=400)
    s = rng.integers(0, 10, size=400)
    y = np.where(a == 3, 2.0, -1.0) + 0.01 * rng.standard_normal(400)
    mean, leaf = fit_tree_table(np.column_stack((s, a)), y, 10, min_leaf=2, split_fraction=1.0,
                                rng=rng)  # fmt: skip
    np.testing.assert_allclose(mean[:, 3], 2.0, atol=0.05)
    np.testing.assert_allclose(np.delete(mean, 3, axis=1), -1.0, atol=0.05)
    assert leaf.shape == (10, 8)


def test_tree_splits_on_the_state_too() -> None:
    rng = np.random.default_rng(1)
    s = rng.integers(0, 10, size=300)
    a = rng.integers(0, 8, size=300)
    y = np.where(s <= 4, 1.0, 0.0)
    mean, _ = fit_tree_table(np.column_stack((s, a)), y, 10, min_leaf=2, split_fraction=1.0,
                             rng=rng)  # fmt: skip
    np.testing.assert_allclose(mean[:5], 1.0)
    np.testing.assert_allclose(mean[5:], 0.0)


def test_tree_without_samples_predicts_zero() -> None:
    mean, leaf = fit_tree_table(np.empty((0, 2), dtype=np.int64), np.empty(0), 1, min_leaf=2,
                                split_fraction=0.6, rng=np.random.default_rng(0))  # fmt: skip
    assert np.all(mean == 0.0) and np.all(leaf == 0)


def test_uct_finds_the_best_action_of_a_known_model() -> None:
    reward = np.zeros((1, 8))
    reward[0, 5] = 1.0
    cdf = np.ones((1, 8, 1))
    q = uct_plan(reward, cdf, 0, 300, 5, 0.99, 1.0, 0.05, np.random.default_rng(0))
    assert int(np.argmax(q)) == 5


def test_uct_plans_through_the_state_model() -> None:
    # Two states: action 1 moves 0 → 1 (no reward), then any action in 1 pays 1 per step;
    # action 0 pays 0.2 now and stays in 0. A planner that looks ahead takes action 1.
    reward = np.zeros((2, 8))
    reward[0, 0] = 0.2
    reward[1, :] = 1.0
    nxt = np.zeros((2, 8, 2))
    nxt[0, :, 0] = 1.0
    nxt[0, 1] = (0.0, 1.0)
    nxt[1, :, 1] = 1.0
    q = uct_plan(reward, np.cumsum(nxt, axis=2), 0, 2000, 6, 0.99, 0.5, 0.05,
                 np.random.default_rng(3))  # fmt: skip
    assert int(np.argmax(q)) == 1


def test_ucb_table_holds_the_bonus_the_planner_computes() -> None:
    table = ucb_table(50)
    assert table.shape == (51 * 51,)
    for big, small in ((1, 1), (8, 1), (8, 8), (37, 5), (50, 50)):
        assert table[big * 51 + small] == math.sqrt(math.log(float(big)) / float(small))
    assert ucb_table(MAX_TABLE_ROLLOUTS + 1).shape == (0,)  # above it: computed in place


@pytest.mark.parametrize(("n_states", "n_rollouts", "depth"), [(1, 100, 10), (10, 300, 4)])
def test_uct_plan_with_its_table_equals_the_bonus_computed(
    n_states: int, n_rollouts: int, depth: int
) -> None:
    rng = np.random.default_rng(8)
    for trial in range(5):
        reward = rng.normal(size=(n_states, 8))
        nxt = rng.random((n_states, 8, n_states))
        cdf = np.cumsum(nxt / nxt.sum(axis=2, keepdims=True), axis=2)
        cdf[..., -1] = 1.0
        args = (reward, cdf, n_states // 2, n_rollouts, depth, 0.99, 3.0, 0.05)
        r_table, r_plain = np.random.default_rng(trial), np.random.default_rng(trial)
        tabled = uct_plan_with(*args, r_table, ucb_table(n_rollouts))
        computed = uct_plan_with(*args, r_plain, np.empty(0))
        np.testing.assert_array_equal(tabled, computed)
        assert r_table.random() == r_plain.random()  # the same draws, as many
        np.testing.assert_array_equal(uct_plan(*args, np.random.default_rng(trial)), tabled)


@pytest.mark.parametrize("n_states", [1, 2, 10])
def test_uct_plan_with_is_the_reference_planner_bit_for_bit(n_states: int) -> None:
    # The fast planner (one state: its first A rollouts by their untried lists, the rest
    # along diagonals, 8 actions as one vector, their uniforms skipped by one jump; more
    # states: flat integer counts) against the loop as first written:
    # the same values, bit for bit, and the same draws, on models with ties, a zero model
    # (the stay model), a −0 model, fewer rollouts than actions, depth 1, and an untabled bonus.
    rng = np.random.default_rng(21)
    for trial in range(24):
        kind = trial % 4
        reward = rng.normal(size=(n_states, 8))
        if kind == 1:
            reward = np.round(reward)  # ties between actions
        elif kind == 2:
            reward = np.zeros((n_states, 8))
        elif trial % 8 == 3:
            reward = np.full((n_states, 8), -0.0)  # signed zeros in the values
        nxt = rng.random((n_states, 8, n_states))
        cdf = np.cumsum(nxt / nxt.sum(axis=2, keepdims=True), axis=2)
        cdf[..., -1] = 1.0
        n_rollouts = int(rng.choice([3, 8, 9, 100, 250]))
        depth = int(rng.choice([1, 2, 10]))
        bound = float(rng.choice([1e-9, 0.5, 4.0]))
        lam, gamma = float(rng.choice([0.0, 0.05, 1.0])), float(rng.choice([0.9, 0.99]))
        s0 = int(rng.integers(0, n_states))
        args = (reward, cdf, s0, n_rollouts, depth, gamma, bound, lam)
        for bonus in (ucb_table(n_rollouts), np.empty(0)):
            for jumps in (True, False):  # uniforms skipped by a jump of the stream, or drawn
                r_fast, r_ref = np.random.default_rng(trial), np.random.default_rng(trial)
                fast = uct_plan_with(*args, r_fast, bonus, jumps)
                ref = uct_plan_reference(*args, r_ref, bonus)
                assert fast.tobytes() == ref.tobytes(), (trial, kind, n_rollouts, depth)
                # the same draws, as many: the whole generator state, its half word too
                assert r_fast.bit_generator.state == r_ref.bit_generator.state


def _result(state: int, heading: int, reward_db: float, first: bool = False) -> EpochResult:
    return EpochResult(
        time_s=1.0, x_m=5.0, y_m=1.75, heading_chosen=heading, heading_flown=heading,
        flown_m=1.0, redraws=0, rss_avg_dbm=-60.0, state=state, reward_db=reward_db,
        samples_dbm=np.zeros(1), first=first,
    )  # fmt: skip


@pytest.mark.parametrize("states", ["single", "table1"])
def test_texplore_learns_the_rewarding_heading(states: str) -> None:
    agent = TexploreAgent(states=states, refit_every=1)
    view = EpisodeSpec(plan=TOY, agent=agent).navigator_view
    nav = agent.navigator(view, np.random.default_rng(0))
    rng = np.random.default_rng(4)
    nav.observe(_result(3, 0, 0.0, first=True), rng)
    for k in range(80):
        heading = k % 8
        nav.observe(_result(3, heading, 3.0 if heading == 6 else -1.0), rng)
    assert nav.reward.shape == (agent.n_states, 8)
    picks = [nav.choose(rng) for _ in range(5)]
    assert picks == [6] * 5


def test_texplore_validates_and_registers() -> None:
    assert make_agent("texplore") == TexploreAgent(states="single")
    assert make_agent("texplore-table1").label == "texplore-table1"
    assert TexploreAgent().n_trees == 5 and TexploreAgent().sample_prob == 0.55
    assert TexploreAgent().gamma == 0.99
    with pytest.raises(ConfigError, match="sample_prob"):
        TexploreAgent(sample_prob=0.0)
    with pytest.raises(ConfigError, match="n_trees"):
        make_agent("texplore", n_trees=0)


@pytest.mark.parametrize("states", ["single", "table1"])
def test_texplore_never_enters_a_wall(states: str) -> None:
    spec = EpisodeSpec(plan=TOY, agent=TexploreAgent(states=states), speed_mps=2.0,
                       window_s=1.0, t_max_s=150.0)  # fmt: skip
    for seed in (0, 1):
        assert_flies_free_space(spec, seed)


@pytest.mark.parametrize("states", ["single", "table1"])
def test_texplore_beats_random_walk(states: str) -> None:
    assert_beats_random_walk(TexploreAgent(states=states))


@pytest.mark.parametrize("states", ["single", "table1"])
def test_texplore_repeats_exactly(states: str) -> None:
    assert_repeats_exactly(TexploreAgent(states=states))
