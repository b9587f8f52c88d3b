"""``rfseek reproduce``: the paper's sweep, cut down, writes every figure and judges every claim."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from rfseek.cli._app import app
from rfseek.errors import ConfigError
from rfseek.experiments import read_summary
from rfseek.experiments.claims import CLAIMS, evaluate_claims
from rfseek.experiments.reproduce import redraw, reproduce, reproduce_config

runner = CliRunner()
FIGURES = ("fig2_rss", "fig4a_q-varying", "fig4b_q-fixed-alpha1", "fig4c_single-state")


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("reproduce") / "quick"
    args = ["reproduce", "--out", str(out), "--preset", "quick", "--episodes", "3"]
    result = runner.invoke(app, [*args, "--t-max-s", "600"])
    assert result.exit_code == 0, result.output
    assert "report.md" in result.output
    return out


def test_reproduce_writes_tables_figures_and_report(reproduced: Path) -> None:
    assert len(list((reproduced / "cells").glob("*.csv"))) == 63
    for name in ("config.toml", "manifest.json", "summary.csv", "report.md"):
        assert (reproduced / name).is_file()
    for stem in FIGURES:
        for suffix in (".png", ".pdf"):
            path = reproduced / "figures" / f"{stem}{suffix}"
            assert path.is_file() and path.stat().st_size > 1000, path


def test_reproduce_report_judges_every_claim_from_the_data(reproduced: Path) -> None:
    report = (reproduced / "report.md").read_text()
    verdicts = re.findall(r"### Claim (\d): .* — \*\*(holds|does not hold|undecided)\*\*", report)
    assert [int(n) for n, _ in verdicts] == [1, 2, 3, 4, 5]
    expected = [c.verdict for c in evaluate_claims(read_summary(reproduced))]
    assert [v for _, v in verdicts] == expected
    for claim in CLAIMS:
        assert claim in report
    assert report.count("Rule: ") == 5
    assert "*assumed*" in report and "**changed** (paper: 1000)" in report
    assert report.count("| 4 | 4 | 16 | 3 |") == 3  # every cell has its row, one per figure
    assert "lattice truncation" in report


def test_reproduce_redraws_from_the_folder_and_resumes(reproduced: Path) -> None:
    cell = reproduced / "cells" / "q-varying_v1.0_w0.25.csv"
    stamp = cell.stat().st_mtime_ns
    for png in (reproduced / "figures").glob("*.png"):
        png.unlink()
    written = redraw(reproduced)
    assert all(p.is_file() for p in written) and len(written) == 2 * len(FIGURES) + 1
    again = reproduce(reproduce_config("quick", episodes=3, t_max_s=600.0), reproduced)
    assert len(again) == len(written) and cell.stat().st_mtime_ns == stamp
    with pytest.raises(ConfigError, match="episodes: 3 → 4"):
        reproduce(reproduce_config("quick", episodes=4, t_max_s=600.0), reproduced)


def test_straight_flight_traces_draw_each_speed_from_its_own_child_stream() -> None:
    import numpy as np

    from rfseek.experiments.traces import straight_flight_traces
    from rfseek.radio.sensing import rss_line

    channel = reproduce_config("quick").channel.build()
    both = straight_flight_traces(
        channel, [1.0, 4.0], seed=5, start_distance_m=100.0, n_samples=200
    )
    alone = straight_flight_traces(channel, [4.0], seed=5, start_distance_m=100.0, n_samples=200)
    assert [p.speed_mps for p in both] == [1.0, 4.0]
    assert both[1].doppler_hz == channel.fading.doppler_hz(4.0) > both[0].doppler_hz
    rng = np.random.default_rng(np.random.SeedSequence(5).spawn(2)[1])
    field = channel.fading.draw(rng)
    expected = rss_line(
        channel, field, rng, start_m=(-100.0, 0.0), heading_rad=0.0, speed_mps=4.0,
        source_m=(0.0, 0.0), n_samples=200,
    )  # fmt: skip
    np.testing.assert_array_equal(both[1].trace.rss_dbm, expected.rss_dbm)
    assert not np.array_equal(alone[0].trace.rss_dbm, both[1].trace.rss_dbm)  # child 0, not 1


def test_floor_flight_traces_fly_the_walls_of_the_floor() -> None:
    import math

    import numpy as np

    from rfseek.engine.site import build_site
    from rfseek.experiments.traces import floor_flight_traces, floor_has_site
    from rfseek.radio import Channel, PathLoss
    from rfseek.radio.building import Building
    from rfseek.radio.pathloss import pathloss_db_from_d2
    from rfseek.radio.sensing import rss_line
    from rfseek.world import builtin_map
    from rfseek.world.geometry import point_free

    rooms = builtin_map("office-rooms-120x75")
    channel = Channel(  # the walls alone: no shadowing, no LOS/NLOS mixture
        pathloss=PathLoss(model="cost231-multiwall"),
        building=Building(shadowing_db=0.0, los_fading=False),
    )
    assert floor_has_site(rooms, channel)
    assert not floor_has_site(builtin_map("office-120x75"), Channel())  # the paper's Fig. 2
    site = build_site(rooms, channel)
    (panel,) = floor_flight_traces(
        rooms, channel, [4.0], seed=3, start_distance_m=100.0, n_samples=2000
    )
    tr = panel.trace
    sx, sy = rooms.source_m
    assert math.isclose(tr.distance_m[0], 100.0)
    assert math.isclose(tr.distance_m[-1], 100.0 - 4.0 * 1999 / 100.0, abs_tol=1e-6)
    # Toward the source, on the line from the plan's start.
    u = np.subtract(rooms.source_m, rooms.start_m)
    u /= np.hypot(*u)
    np.testing.assert_allclose(tr.x_m[-1] - tr.x_m[0], u[0] * 4.0 * 19.99, atol=1e-9)
    # The mean is the distance line plus the walls' loss of each sample's cell.
    ix = (tr.x_m / rooms.cell_m).astype(int)
    iy = (tr.y_m / rooms.cell_m).astype(int)
    line = np.array([pathloss_db_from_d2(site.lines, d * d) for d in tr.distance_m])
    np.testing.assert_allclose(tr.pathloss_db - line, site.loss_db[iy, ix], atol=1e-9)
    assert tr.pathloss_db[0] - line[0] > tr.pathloss_db[-1] - line[-1]  # walls left behind
    # Every wall the line passes is marked, and only those.
    assert panel.in_wall is not None
    free = np.array(
        [point_free(rooms.walls, rooms.cell_m, x, y) for x, y in zip(tr.x_m, tr.y_m, strict=True)]
    )
    np.testing.assert_array_equal(panel.in_wall, ~free)
    entries = np.flatnonzero(panel.in_wall[1:] & ~panel.in_wall[:-1])
    assert len(entries) >= 3
    # The fading is the engine's: the same table, along the same line, as rss_line's.
    rng = np.random.default_rng(np.random.SeedSequence(3).spawn(1)[0])
    field = site.fading.draw(rng)
    heading = math.atan2(u[1], u[0])
    start = (float(tr.x_m[0]), float(tr.y_m[0]))
    ref = rss_line(channel, field, rng, start_m=start, heading_rad=heading, speed_mps=4.0,
                   source_m=(sx, sy), n_samples=2000)  # fmt: skip
    np.testing.assert_allclose(tr.fading_db, ref.fading_db, atol=1e-6)


def test_floor_flight_traces_of_the_realistic_preset_are_reproducible() -> None:
    import numpy as np

    from rfseek.experiments.config_schema import _load_plan
    from rfseek.experiments.traces import floor_flight_traces

    config = reproduce_config("realistic")
    plan, channel = _load_plan(config.map), config.channel.build()
    a = floor_flight_traces(plan, channel, [1.0, 2.0], seed=0, start_distance_m=100.0,
                            n_samples=300)  # fmt: skip
    b = floor_flight_traces(plan, channel, [1.0, 2.0], seed=0, start_distance_m=100.0,
                            n_samples=300)  # fmt: skip
    for p, q in zip(a, b, strict=True):
        np.testing.assert_array_equal(p.trace.rss_dbm, q.trace.rss_dbm)
    # Shadowing: the mean is not the walls' loss alone, and differs between the two speeds'
    # realisations at the same distance.
    assert not np.allclose(a[0].trace.pathloss_db[:10], a[1].trace.pathloss_db[:10])
    assert np.all(np.isfinite(a[0].trace.rss_dbm))
