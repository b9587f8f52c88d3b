"""The robustness study: a grid of stored comparisons, resumable, navigators added one by one."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from rfseek.errors import ConfigError, OutputError
from rfseek.experiments.robustness import (
    SOURCES,
    STUDY_FILE,
    StudyConfig,
    family_of,
    run_study,
    stored_rows,
    study_markdown,
)
from rfseek.plots.robustness import robustness_figure
from rfseek.plots.style import save_figure
from rfseek.world.oracle import shortest_flight


def _config(**changes: object) -> StudyConfig:
    base: dict[str, object] = {
        "sources": ("mid-aisle",), "walls": ("none", "heavy"), "sigmas_db": (0.0,),
        "episodes": 2, "t_max_s": 60.0,
    }  # fmt: skip
    base.update(changes)
    return StudyConfig(**base)  # type: ignore[arg-type]


def _csv(out: Path) -> list[dict[str, str]]:
    with (out / "robustness.csv").open() as fh:
        return list(csv.DictReader(fh))


def _cell_files(out: Path) -> dict[Path, int]:
    return {p: p.stat().st_mtime_ns for p in out.rglob("cells/*.csv")}


def test_study_resumes_without_recomputing(tmp_path: Path) -> None:
    out = tmp_path / "study"
    first = run_study(_config(), ["gradient"], out)
    assert (first.ran, first.skipped) == (2, 0)
    stored = _cell_files(out)
    assert len(stored) == 2
    table = (out / "robustness.csv").read_text()
    with pytest.raises(ConfigError, match="--resume"):
        run_study(_config(), ["gradient"], out)
    again = run_study(_config(), ["gradient"], out, resume=True)
    assert (again.ran, again.skipped) == (0, 2)
    assert _cell_files(out) == stored  # nothing re-run, nothing rewritten
    assert (out / "robustness.csv").read_text() == table


def test_study_adds_a_navigator_and_redo_reruns_only_it(tmp_path: Path) -> None:
    out = tmp_path / "study"
    run_study(_config(), ["gradient"], out)
    gradient = {p: t for p, t in _cell_files(out).items() if "gradient" in p.parts}
    added = run_study(_config(), ["bayes"], out, resume=True)
    assert (added.ran, added.skipped) == (2, 0)
    rows = _csv(out)
    assert sorted(r["agent"] for r in rows) == ["bayes", "bayes", "gradient", "gradient"]
    before = {(r["agent"], r["wall"]): r["median_time_s"] for r in rows}
    with pytest.raises(ConfigError, match="--resume"):
        run_study(_config(), ["bayes"], out, redo=True)
    redone = run_study(_config(), ["bayes"], out, resume=True, redo=True)
    assert (redone.ran, redone.skipped) == (2, 0)
    after = _cell_files(out)
    assert {p: t for p, t in after.items() if "gradient" in p.parts} == gradient
    # the same seed flies the same episodes: the redone rows are the stored ones
    assert {(r["agent"], r["wall"]): r["median_time_s"] for r in _csv(out)} == before


def test_study_refuses_a_foreign_out_and_another_config(tmp_path: Path) -> None:
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep")
    with pytest.raises(OutputError, match=r"not an rfseek robustness study \(notes\.txt"):
        run_study(_config(), ["gradient"], foreign)
    assert [p.name for p in foreign.iterdir()] == ["notes.txt"]
    out = tmp_path / "study"
    run_study(_config(), ["gradient"], out)
    with pytest.raises(ConfigError, match="episodes: 2 → 3"):
        run_study(_config(episodes=3), ["gradient"], out, resume=True)
    with pytest.raises(ConfigError, match="sources"):
        run_study(_config(sources=("near-room",)), ["gradient"], out, resume=True)


def test_study_config_refuses_unknown_and_repeated_values() -> None:
    with pytest.raises(ConfigError, match="unknown sources attic"):
        _config(sources=("attic",))
    with pytest.raises(ConfigError, match="unknown walls"):
        _config(walls=("paper",))
    with pytest.raises(ConfigError, match="repeated"):
        _config(sigmas_db=(3.0, 3.0))
    with pytest.raises(ConfigError, match="unknown navigator"):
        run_study(_config(), ["no-such-navigator"], Path("unused"))


def test_study_columns_move_the_source_and_the_oracle_follows() -> None:
    config = _config(sources=("near-room", "far-corner"))
    plans = []
    for name in ("near-room", "far-corner"):
        sweep = config.compare_config("gradient", name, "heavy", 0.0).sweep_config(
            "office-rooms-120x75"
        )
        assert sweep.map.source_m == [SOURCES[name].x_m, SOURCES[name].y_m]
        assert sweep.channel.wall_loss_heavy_db == sweep.channel.wall_loss_door_db == 6.9
        assert sweep.episode.success == "radius"
        from rfseek.experiments.config_schema import _load_plan

        plans.append(_load_plan(sweep.map))
    near, far = (shortest_flight(p, 5.0).length_m for p in plans)
    assert near < 60.0 < 160.0 < far  # the placements' documented oracle lengths


def test_study_table_and_figures_are_written(tmp_path: Path) -> None:
    out = tmp_path / "study"
    config = _config(sigmas_db=(0.0, 6.0))
    outcome = run_study(config, ["gradient", "bayes"], out)
    assert (out / STUDY_FILE).is_file()
    text = (out / "robustness.md").read_text()
    assert text == study_markdown(config, stored_rows(config, out))
    assert "## mid-aisle: source at (60.25, 25.25) m" in text
    assert "| navigator | none, σ 0 | none, σ 6 | heavy, σ 0 | heavy, σ 6 |" in text
    assert text.count("| gradient |") == 1 and text.count("| bayes |") == 1
    assert len(_csv(out)) == 2 * 4
    for family in ("gradient", "bayes"):
        rows = [r for r in outcome.rows if family_of(r.agent) == family]
        (png,) = save_figure(robustness_figure(rows), out / f"robustness-{family}.png")
        assert png.stat().st_size > 10_000
    # the figures belong to the study: a resume does not call them foreign
    assert run_study(config, ["gradient"], out, resume=True).ran == 0


def test_study_refuses_a_second_writer_naming_the_holder(tmp_path: Path) -> None:
    from rfseek.experiments.store import StoreLockedError, folder_lock

    out = tmp_path / "study"
    with folder_lock(out, "study"), pytest.raises(StoreLockedError, match="writing this study"):
        run_study(_config(), ["gradient"], out)
    assert not (out / STUDY_FILE).exists()  # nothing written by the refused run
