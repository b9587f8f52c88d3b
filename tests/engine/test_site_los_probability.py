"""``los_rule = "probability"``: the LOS condition drawn per episode (38.901 Table 7.4.2-1)."""

from __future__ import annotations

import numpy as np
import pytest

from rfseek.engine import EpisodeSpec, run_batch
from rfseek.engine.site import build_site
from rfseek.errors import ConfigError
from rfseek.radio import Channel, PathLoss
from rfseek.radio.building import Building
from rfseek.radio.propagation import inh_los_probability
from rfseek.world import builtin_map, load_map

ROOMS = load_map("office-rooms-120x75", source_m=(60.25, 43.25))
FREE = ~np.asarray(ROOMS.walls)


def _channel(rule: str = "probability", **building: object) -> Channel:
    return Channel(
        pathloss=PathLoss(model="3gpp-38.901-inh"), building=Building(los_rule=rule, **building)
    )


def test_site_los_probability_fraction_matches_the_standard_over_the_floor() -> None:
    site = build_site(ROOMS, _channel())
    assert site.los_draw is not None
    expected = float(site.los_draw.p_los[FREE].mean())
    rng = np.random.default_rng(20261215)
    fractions = np.array([site.los_draw.draw(rng)[FREE].mean() for _ in range(300)])
    se = fractions.std(ddof=1) / np.sqrt(fractions.size)
    assert 0.05 < expected < 0.5  # the check below means something
    assert abs(fractions.mean() - expected) < 4.0 * se
    geometric = float(build_site(ROOMS, _channel("geometric")).los[FREE].mean())
    assert abs(fractions.mean() - geometric) > 10.0 * se  # not the map's LOS


def test_site_los_probability_per_cell_follows_pr_los_of_distance() -> None:
    site = build_site(ROOMS, _channel())
    assert site.los_draw is not None
    rng = np.random.default_rng(7)
    draws = np.array([site.los_draw.draw(rng) for _ in range(400)])
    d = site.los_draw.distance_m
    near = FREE & (d <= 1.2)  # Pr_LOS = 1
    assert near.any() and draws[:, near].all()
    # One cell at 20 m: Pr_LOS = 0.32·exp(−13.5/32.6) ≈ 0.21; binomial 4σ over 400 episodes.
    iy, ix = np.argwhere(FREE & (np.abs(d - 20.0) < 0.3))[0]
    p = float(inh_los_probability(d[iy, ix]))
    assert abs(draws[:, iy, ix].mean() - p) < 4.0 * np.sqrt(p * (1 - p) / 400)


def test_site_los_probability_is_spatially_consistent() -> None:
    # Neighbouring cells share their LOS state far more often than independent draws would.
    site = build_site(ROOMS, _channel())
    assert site.los_draw is not None
    rng = np.random.default_rng(3)
    draws = np.array([site.los_draw.draw(rng) for _ in range(100)])
    both = FREE[:, 1:] & FREE[:, :-1]
    p = site.los_draw.p_los
    agree = (draws[:, :, 1:] == draws[:, :, :-1])[:, both].mean()
    independent = (p[:, 1:] * p[:, :-1] + (1 - p[:, 1:]) * (1 - p[:, :-1]))[both].mean()
    assert agree > independent + 0.5 * (1.0 - independent)


def test_site_los_probability_is_deterministic_per_seed_and_the_loss_follows() -> None:
    site = build_site(ROOMS, _channel())
    assert site.los_draw is not None
    a = site.episode_site(np.random.default_rng(5))
    b = site.episode_site(np.random.default_rng(5))
    c = site.episode_site(np.random.default_rng(6))
    assert a is not None and b is not None and c is not None
    np.testing.assert_array_equal(a.los, b.los)
    np.testing.assert_array_equal(a.shadow_db, b.shadow_db)
    assert not np.array_equal(a.los, c.los)
    d = site.los_draw
    np.testing.assert_array_equal(a.loss_db, np.where(a.los, d.loss_los_db, d.loss_nlos_db))
    assert np.all(np.abs(np.asarray(a.loss_db)[a.los & FREE]) < 1e-9)  # LOS: the line itself


def test_site_los_rule_geometric_is_the_default_and_unchanged() -> None:
    default = build_site(ROOMS, Channel(pathloss=PathLoss(model="3gpp-38.901-inh")))
    assert default.los_draw is None
    geometric = build_site(ROOMS, _channel("geometric"))
    a = default.episode_site(np.random.default_rng(1))
    b = geometric.episode_site(np.random.default_rng(1))
    assert a is not None and b is not None
    np.testing.assert_array_equal(a.los, b.los)
    np.testing.assert_array_equal(a.shadow_db, b.shadow_db)


def test_site_los_probability_runs_in_the_engine_deterministically() -> None:
    spec = EpisodeSpec(plan=ROOMS, channel=_channel(), t_max_s=30.0, speed_mps=2.0)
    one = run_batch(spec, 3, 9, workers=1)
    two = run_batch(spec, 3, 9, workers=1)
    np.testing.assert_equal(one.rows(), two.rows())  # NaN == NaN here
    geometric = run_batch(
        EpisodeSpec(plan=ROOMS, channel=_channel("geometric"), t_max_s=30.0, speed_mps=2.0),
        3, 9, workers=1,
    )  # fmt: skip
    flown = [r["final_distance_m"] for r in one.rows()]
    assert flown != [r["final_distance_m"] for r in geometric.rows()]  # the UAV hears the LOS


def test_site_los_probability_refused_outside_38901_inh() -> None:
    plan = builtin_map("office-rooms-120x75")
    channel = Channel(
        pathloss=PathLoss(model="winner2-a1"), building=Building(los_rule="probability")
    )
    with pytest.raises(ConfigError, match=r"3gpp-38\.901-inh"):
        build_site(plan, channel)
    with pytest.raises(ConfigError, match="los_rule"):
        Building(los_rule="sometimes")
