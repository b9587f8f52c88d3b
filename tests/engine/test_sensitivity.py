"""The receiver sensitivity in the engine: the paper channel and the realistic one."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rfseek.agents import make_agent
from rfseek.engine import EpisodeSpec, run_batch
from rfseek.engine.batch import run_one
from rfseek.errors import ConfigError
from rfseek.experiments.config import RunConfig, validate_run
from rfseek.experiments.presets import preset
from rfseek.radio import Channel
from rfseek.world import builtin_map

FLOOR_DBM = -95.0


def _spec(channel: Channel, plan: str = "office-120x75", agent: str = "random-walk") -> EpisodeSpec:
    return EpisodeSpec(
        plan=builtin_map(plan), agent=make_agent(agent), channel=channel, speed_mps=2.0,
        window_s=1.0, t_max_s=120.0,
    )  # fmt: skip


def _epoch_reports(trace_samples: np.ndarray, n: int, floor: float) -> np.ndarray:
    """Each epoch's report from its stored samples: the mean of the received (non-NaN) ones,
    the floor where none was received."""
    windows = trace_samples.reshape(-1, n)
    got = ~np.isnan(windows)
    sums = np.where(got, windows, 0.0).sum(axis=1)
    counts = got.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counts > 0, sums / counts, floor)


def test_engine_sensitivity_floor_applied_exactly_on_the_paper_channel() -> None:
    floor = -90.0
    spec = _spec(Channel(sensitivity_dbm=floor))
    out, trace = run_one(spec, seed=3)
    samples = trace.samples_dbm
    # The start is ≈135 m from the source (mean −98 dBm): epochs with nothing, and with some.
    lost = np.isnan(samples.reshape(-1, spec.n_samples)).sum(axis=1)
    assert (lost == spec.n_samples).any() and (lost < spec.n_samples).any()
    assert np.nanmin(samples) >= floor
    expected = _epoch_reports(samples, spec.n_samples, floor)
    np.testing.assert_allclose(trace.column("rss_avg_dbm"), expected, atol=1e-9, rtol=0)
    assert out.epochs == trace.log.shape[0]


def test_engine_sensitivity_draws_nothing_and_keeps_the_fading() -> None:
    plain, floored = _spec(Channel()), _spec(Channel(sensitivity_dbm=FLOOR_DBM))
    t0, s0 = plain.draw_channel(np.random.default_rng(7))
    t1, s1 = floored.draw_channel(np.random.default_rng(7))
    np.testing.assert_array_equal(t0, t1)
    assert s0 is None
    assert s1 is not None and not s1.active and s1.sensitivity_dbm == FLOOR_DBM


def test_engine_sensitivity_none_leaves_the_paper_batch_unchanged() -> None:
    a = run_batch(_spec(Channel(), agent="q-varying"), 6, seed=11, workers=1)
    b = run_batch(_spec(Channel(sensitivity_dbm=None), agent="q-varying"), 6, seed=11, workers=1)
    for name in ("time_s", "success", "epochs", "metres_flown", "redraws", "final_distance_m"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    np.testing.assert_array_equal(a.q_tables, b.q_tables)


def test_engine_sensitivity_on_the_realistic_site() -> None:
    """The realistic channel (walls, LOS mixture, shadowing) with a floor: every epoch's report
    is the mean of its received samples, and the lost ones are below the floor's channel."""
    world = preset("realistic")
    cfg = validate_run(
        {
            "map": world.map.model_dump(exclude_none=True),
            "channel": {**world.channel.model_dump(exclude_none=True), "sensitivity_dbm": -90.0},
            "episode": {**world.episode.model_dump(exclude_none=True), "t_max_s": 60.0},
            "navigator": {"name": "bayes"},
            "speed_mps": 2.0,
            "window_s": 1.0,
        }
    )
    spec = cfg.build_spec()
    assert spec.channel.sensitivity_dbm == -90.0 and spec.site.active
    _, trace = run_one(spec, seed=0)
    expected = _epoch_reports(trace.samples_dbm, spec.n_samples, -90.0)
    np.testing.assert_allclose(trace.column("rss_avg_dbm"), expected, atol=1e-9, rtol=0)
    assert np.isnan(trace.samples_dbm).any()  # the far aisles lie below −90 dBm
    result = run_batch(spec, 3, seed=0, workers=1)
    assert result.n == 3 and np.all(np.isfinite(result.time_s))


def test_run_config_sensitivity_bounds_name_the_key() -> None:
    with pytest.raises(ConfigError) as err:
        validate_run({"channel": {"sensitivity_dbm": 20.0}})
    assert "channel.sensitivity_dbm = 20.0: out of range" in str(err.value)
    with pytest.raises(ConfigError) as err:
        validate_run({"channel": {"sensitivity_dbm": math.nan}})
    assert "must be a finite number" in str(err.value)
    cfg = RunConfig.model_validate({"channel": {"sensitivity_dbm": -95.0}})
    assert cfg.build_spec().channel.sensitivity_dbm == -95.0
    assert RunConfig.model_validate({}).build_spec().channel.sensitivity_dbm is None


def test_env_sensitivity_reports_at_or_above_the_floor() -> None:
    from rfseek.envs.rfseek_env import RfSeekEnv

    env = RfSeekEnv(
        plan=builtin_map("office-120x75"), channel=Channel(sensitivity_dbm=FLOOR_DBM),
        speed_mps=2.0, window_s=1.0,
    )  # fmt: skip
    env.reset(seed=0)
    readings = []
    for k in range(20):
        _, _, terminated, truncated, info = env.step(k % 8)
        readings.append(info["rss_dbm"])
        assert np.all(np.isnan(info["samples_dbm"]) | (info["samples_dbm"] >= FLOOR_DBM))
        if terminated or truncated:
            break
    assert min(readings) >= FLOOR_DBM


def test_presets_sensitivity_no_preset_has_one() -> None:
    for name in ("paper", "quick", "calibration", "realistic"):
        assert preset(name).channel.sensitivity_dbm is None
