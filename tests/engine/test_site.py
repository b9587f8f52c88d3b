"""The site of a cell: walls, LOS and shadowing joined from the plan and the channel."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rfseek.agents import make_agent
from rfseek.engine import EpisodeSpec, run_batch
from rfseek.engine.site import build_site, wall_losses_db
from rfseek.errors import ConfigError, RfseekError
from rfseek.radio import Channel, PathLoss
from rfseek.radio.building import Building
from rfseek.world import builtin_map
from rfseek.world.crossings import crossing_field
from rfseek.world.materials import DEFAULT_LOSS_DB

ROOMS = builtin_map("office-rooms-120x75")


def test_site_of_the_paper_channel_is_empty() -> None:
    spec = EpisodeSpec(plan=builtin_map("office-120x75"))
    assert spec.site.loss_db.shape == (0, 0)
    assert spec.site.shadowing is None
    assert not spec.site.active
    table, site = spec.draw_channel(np.random.default_rng(0))
    assert site is None  # the kernel compiles the paper's sensor, without site terms
    np.testing.assert_array_equal(table, spec.channel.fading.draw(np.random.default_rng(0)).table)


def test_site_of_a_rician_channel_is_the_empty_site_with_the_same_episodes() -> None:
    """A Rician N = 32 table without site terms gets a site that adds nothing (the site
    sensor's fused 32 + LOS-wave rotation), and every episode is bit for bit what the site-free
    loop (the general rotation) gives: the kernel fed None instead, same seeds."""
    from dataclasses import replace as dc_replace

    from rfseek.engine.spec import EpisodeSpec as Spec
    from rfseek.radio import Fading

    rician = Channel(fading=Fading(k_factor=5.0))
    spec = EpisodeSpec(plan=ROOMS, agent=make_agent("q-varying"), channel=rician, t_max_s=60.0)
    assert not spec.site.active and spec.site.rician_fused
    table, site = spec.draw_channel(np.random.default_rng(0))
    assert table.shape == (4, 33) and site is not None and not site.active
    assert site.sensitivity_dbm == -math.inf and site.k_plus_1 == 1.0

    class _SiteFree(Spec):
        def draw_channel(self, rng):  # type: ignore[no-untyped-def]
            return super().draw_channel(rng)[0], None

    for average in ("db", "linear"):
        a = dc_replace(spec, channel=dc_replace(rician, average=average))
        b = _SiteFree(**{f: getattr(a, f) for f in a.__dataclass_fields__})
        ra, rb = run_batch(a, 6, 3, workers=1), run_batch(b, 6, 3, workers=1)
        assert b.draw_channel(np.random.default_rng(0))[1] is None
        for name in ("time_s", "success", "epochs", "metres_flown", "final_distance_m", "q_tables"):
            np.testing.assert_array_equal(getattr(ra, name), getattr(rb, name))


def test_site_cost231_cell_loss_is_the_wall_term() -> None:
    channel = Channel(pathloss=PathLoss(model="cost231-multiwall"))
    site = build_site(ROOMS, channel)
    counts = crossing_field(ROOMS).counts
    losses = np.array([DEFAULT_LOSS_DB[m] for m in ("heavy", "light", "glass", "door")])
    expected = np.tensordot(losses, counts.astype(float), axes=1)
    np.testing.assert_allclose(site.loss_db, expected, atol=1e-9)
    assert site.loss_db[ROOMS.walls == 0].max() > 50.0  # far rooms sit behind many walls


def test_site_3gpp_inh_los_from_the_map_and_nlos_excess() -> None:
    site = build_site(ROOMS, Channel(pathloss=PathLoss(model="3gpp-38.901-inh")))
    los = crossing_field(ROOMS).los
    np.testing.assert_array_equal(site.los, los)
    free = ~ROOMS.walls
    assert np.all(np.abs(site.loss_db[los & free]) < 1e-9)  # LOS: the line itself
    assert np.all(site.loss_db[~los & free] >= -1e-9)  # NLOS = max(LOS, NLOS') ≥ LOS
    assert site.k_plus_1 == pytest.approx(1.0 + 10.0**0.7)  # K = 7 dB (Table 7.5-6)
    assert site.fading.k_factor == pytest.approx(10.0**0.7)
    assert site.shadowing is not None
    assert (site.shadowing.sigma_los_db, site.shadowing.sigma_nlos_db) == (3.0, 8.03)


def test_site_wall_losses_come_from_the_model_then_the_building() -> None:
    winner = Channel(pathloss=PathLoss(model="winner2-a1"))
    assert wall_losses_db(winner)["heavy"] == 12.0  # WINNER II D1.1.2 Table 4-4
    assert wall_losses_db(winner)["glass"] == DEFAULT_LOSS_DB["glass"]
    mine = Channel(
        pathloss=PathLoss(model="winner2-a1"), building=Building(wall_loss_db={"heavy": 3.0})
    )
    assert wall_losses_db(mine)["heavy"] == 3.0


def test_site_shadowing_statistics_and_seeding() -> None:
    channel = Channel(building=Building(shadowing_db=6.0, shadowing_corr_m=4.0))
    site = build_site(builtin_map("office-120x75"), channel)
    draws = [site.draw_shadow(np.random.default_rng(s)) for s in range(40)]
    values = np.stack(draws)
    assert values.shape[1:] == site.node_los.shape
    assert values.std() == pytest.approx(6.0, rel=0.05)
    assert abs(values.mean()) < 0.5
    np.testing.assert_array_equal(draws[3], site.draw_shadow(np.random.default_rng(3)))
    assert abs(np.corrcoef(draws[0].ravel(), draws[1].ravel())[0, 1]) < 0.1


def test_site_shadowing_off_with_zero_sigma() -> None:
    channel = Channel(pathloss=PathLoss(model="3gpp-38.901-inh"), building=Building(shadowing_db=0))
    assert build_site(ROOMS, channel).shadowing is None


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"shadowing_db": -1.0}, "shadowing_db"),
        ({"shadowing_db": math.nan}, "shadowing_db"),
        ({"shadowing_corr_m": 0.0}, "shadowing_corr_m"),
        ({"wall_loss_db": {"steel": 3.0}}, "unknown wall material"),
        ({"wall_loss_db": {"heavy": -2.0}}, "heavy"),
    ],
)
def test_building_refuses_bad_values(kwargs: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        Building(**kwargs)


def test_site_episodes_identical_on_any_worker_count() -> None:
    channel = Channel(pathloss=PathLoss(model="3gpp-38.901-inh"))
    spec = EpisodeSpec(
        plan=ROOMS, agent=make_agent("q-varying"), channel=channel, speed_mps=4.0,
        window_s=1.0, success="radius", t_max_s=600.0,
    )  # fmt: skip
    one = run_batch(spec, 6, seed=5, workers=1)
    two = run_batch(spec, 6, seed=5, workers=2)
    np.testing.assert_array_equal(one.time_s, two.time_s)
    np.testing.assert_array_equal(one.metres_flown, two.metres_flown)
    plain = run_batch(
        EpisodeSpec(
            plan=ROOMS, agent=make_agent("q-varying"), speed_mps=4.0, window_s=1.0,
            success="radius", t_max_s=600.0,
        ),
        6, seed=5, workers=1,
    )  # fmt: skip
    assert not np.array_equal(plain.metres_flown, one.metres_flown)  # the site changed flights


def test_site_coverage_columns_agree() -> None:
    from rfseek.engine.site import coverage

    channel = Channel(pathloss=PathLoss(model="cost231-multiwall"), p_tx_dbm=3.0)
    cov = coverage(ROOMS, channel, np.random.default_rng(1))
    n_free = int(np.count_nonzero(~ROOMS.walls))
    assert cov.x_m.shape == (n_free,)
    np.testing.assert_allclose(cov.mean_rss_dbm, 3.0 - cov.pathloss_db + cov.shadowing_db)
    np.testing.assert_array_equal(cov.los, cov.walls_crossed == 0)
    d = np.hypot(cov.x_m - ROOMS.source_m[0], cov.y_m - ROOMS.source_m[1])
    line = channel.pathloss.loss_db(d)
    np.testing.assert_allclose(cov.pathloss_db[cov.los], line[cov.los], atol=1e-9)
    assert np.all(cov.pathloss_db[~cov.los] >= line[~cov.los] + 2.0)  # ≥ one glass wall
    assert cov.shadowing_db.std() == pytest.approx(6.0, rel=0.3)  # one draw, mostly NLOS σ 6 dB
    grid = cov.grid(ROOMS)
    assert np.isnan(grid[ROOMS.walls]).all() and np.isfinite(grid[~ROOMS.walls]).all()


def test_building_pickles_and_compares() -> None:
    import pickle

    b = Building(wall_loss_db={"glass": 4.0}, shadowing_db=3.0, radio_map="x.npz")
    again = pickle.loads(pickle.dumps(b))
    assert again == b and hash(again) == hash(b)
    assert again.wall_loss_db["glass"] == 4.0
    assert Building(wall_loss_db={"glass": 5.0}) != Building(wall_loss_db={"glass": 4.0})


def test_site_radio_map_replaces_the_path_loss(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from rfseek.engine.site import coverage
    from rfseek.radio.radiomap import RadioMap, save_npz

    plan = builtin_map("office-120x75")
    ny, nx = plan.shape
    cx = (np.arange(nx) + 0.5) * plan.cell_m - plan.source_m[0]
    cy = (np.arange(ny) + 0.5) * plan.cell_m - plan.source_m[1]
    truth = PathLoss(model="free-space")
    gain = -truth.loss_db(np.hypot(cx[None, :], cy[:, None])) - 10.0  # 10 dB below free space
    path = tmp_path / "map.npz"
    save_npz(RadioMap(gain, plan.cell_m, (0.0, 0.0), plan.source_m, 2.4e9), path)
    channel = Channel(building=Building(radio_map=str(path)))
    spec = EpisodeSpec(plan=plan, channel=channel, success="radius")
    p = spec.kernel_params()
    assert p.pathloss_lines[0] == 0.0 and p.pathloss_lines[1] == 0.0  # PL from the map alone
    cov = coverage(plan, channel)
    d = np.hypot(cov.x_m - plan.source_m[0], cov.y_m - plan.source_m[1])
    np.testing.assert_allclose(cov.pathloss_db, truth.loss_db(d) + 10.0, atol=1e-9)
    result = run_batch(spec, 2, seed=0, workers=1)
    assert result.n == 2
    wrong = builtin_map("toy")
    with pytest.raises(RfseekError, match="radio map"):
        EpisodeSpec(plan=wrong, channel=channel).kernel_params()
