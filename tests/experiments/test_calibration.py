"""The calibration study: its preset, and picking the best setting from a stored summary."""

from __future__ import annotations

from pathlib import Path

from rfseek.agents.tabular import TabularAgent
from rfseek.experiments import build_cells, preset, read_summary, run_sweep
from rfseek.experiments.calibration import DEFAULT_LABEL, pick_best
from rfseek.experiments.presets import calibration_preset

from .test_claims import _cell


def test_calibration_preset_varies_one_parameter_at_a_time() -> None:
    config = preset("calibration")
    assert config == calibration_preset()
    labels = [n.resolved_label for n in config.navigators]
    assert labels[0] == DEFAULT_LABEL and len(labels) == 13
    agents = {c.navigator: c.spec.agent for c in build_cells(config)}
    assert agents["eps0.3"].epsilon == 0.3 and agents["eps0.3"].gamma == TabularAgent().gamma  # type: ignore[union-attr]
    assert agents["fixed1"].learning_rate == "fixed"  # type: ignore[union-attr]
    assert all(v * w < 6.0 for v in config.speeds_mps for w in config.windows_s)


def test_calibration_picks_the_lowest_mean_rank_and_checks_it_against_default() -> None:
    rows = []
    for v in (1.0, 4.0):
        for w in (0.5, 1.0):
            rows.append(_cell("q-varying", v, w, 1000.0))
            rows.append(_cell("q-fixed-alpha1", v, w, 500.0 if v == 1.0 else 990.0))
    rows = [r.__class__(**{**r.__dict__, "navigator": _label(r.navigator)}) for r in rows]
    choice = pick_best(rows)
    assert choice.best == "eps0.05" and choice.mean_rank["eps0.05"] == 1.0
    assert (choice.wins, choice.losses, choice.cells) == (2, 0, 4) and choice.better_than_default
    tied = [r for r in rows if r.navigator == DEFAULT_LABEL]
    tied += [r.__class__(**{**r.__dict__, "navigator": "eps0.2"}) for r in tied]
    same = pick_best(tied)
    assert same.best == DEFAULT_LABEL and not same.better_than_default


def _label(navigator: str) -> str:
    return DEFAULT_LABEL if navigator == "q-varying" else "eps0.05"


def test_calibration_runs_end_to_end_on_a_tiny_budget(tmp_path: Path) -> None:
    config = calibration_preset().with_changes(
        {"episodes": 2, "episode.t_max_s": 60.0, "speeds_mps": [4.0]}
    )
    run_sweep(config, tmp_path / "cal")
    choice = pick_best(read_summary(tmp_path / "cal"))
    assert choice.best in {n.resolved_label for n in config.navigators}
    assert choice.cells == 2


def test_calibration_ties_share_their_mean_rank() -> None:
    # One cell: two settings tie on (median, success), one is slower, one as fast but less sure.
    base = _cell("q-varying", 1.0, 0.5, 100.0)
    rows = [
        base.__class__(**{**base.__dict__, "navigator": label})
        for label in (DEFAULT_LABEL, "eps0.05")
    ]
    rows.append(_cell("q-varying", 1.0, 0.5, 300.0).__class__(
        **{**_cell("q-varying", 1.0, 0.5, 300.0).__dict__, "navigator": "gamma0.5"}
    ))  # fmt: skip
    unsure = _cell("q-varying", 1.0, 0.5, 100.0, success=0.5)
    rows.append(unsure.__class__(**{**unsure.__dict__, "navigator": "fixed1"}))
    choice = pick_best(rows)
    assert choice.mean_rank == {DEFAULT_LABEL: 1.5, "eps0.05": 1.5, "fixed1": 3.0, "gamma0.5": 4.0}
    assert choice.best == DEFAULT_LABEL
