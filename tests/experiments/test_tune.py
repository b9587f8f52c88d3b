"""rfseek tune: the config's checks, the objective, seeded trials, resume after a kill."""

from __future__ import annotations

import csv
import math
import os
import subprocess
import sys
import textwrap
from dataclasses import replace
from pathlib import Path

import pytest

pytest.importorskip("optuna")

from rfseek.agents.tabular import TabularAgent
from rfseek.engine import Summary
from rfseek.errors import ConfigError, OutputError
from rfseek.experiments import SweepStore, load_config, read_summary
from rfseek.experiments.tune import (
    PENALTY,
    TUNED_LABEL,
    cell_score,
    confirm_best,
    holm,
    load_tune_config,
    loads_tune_config,
    run_tune,
)

TOY = """\
name = "toy-tune"
episodes = 6
seed = 3
speeds_mps = [1.0, 2.0]
windows_s = [0.5, 1.0]
[map]
name = "toy"
[episode]
t_max_s = 300.0
[tune]
navigator = "q-varying"
startup_trials = 1
{extra}
[tune.parameters.alpha_best]
low = 0.02
high = 1.0
log = true
[tune.parameters.epsilon]
low = 0.001
high = 0.3
"""


# The declared defaults of the tuned parameters (TabularAgent): trial 0, inside TOY's ranges.
DEFAULTS = {"alpha_best": TabularAgent().alpha_best, "epsilon": TabularAgent().epsilon}


def toy(extra: str = "") -> str:
    return TOY.format(extra=extra)


def _trials(folder: Path) -> list[dict[str, str]]:
    with (folder / "trials.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        del r["wall_s"]  # the one column that is a clock
    return rows


# ---------------------------------------------------------------- the config


def test_tune_config_reads_space_and_builds_trial_sweeps() -> None:
    cfg = loads_tune_config(toy())
    assert cfg.kinds == {"alpha_best": "float", "epsilon": "float"}
    assert cfg.defaults() == DEFAULTS
    sweep = cfg.trial_config(7, {"alpha_best": 0.3, "epsilon": 0.02})
    assert sweep.name == "toy-tune-trial-0007"
    (nav,) = sweep.navigators
    assert (nav.resolved_label, nav.alpha_best, nav.epsilon) == (TUNED_LABEL, 0.3, 0.02)
    assert loads_tune_config(cfg.as_toml()).settings == cfg.settings


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        ("[tune.parameters.epsilonn]\nlow = 0.1\nhigh = 0.2", "did you mean 'epsilon'"),
        ("[tune.parameters.gamma]\nlow = 0.5\nhigh = 1.5", "gamma] high = 1.5"),
        ("[tune.parameters.gamma]\nlow = 0.9\nhigh = 0.5", "must be below high"),
        ("[tune.parameters.gamma]\nlow = 0.0\nhigh = 0.5\nlog = true", "log = true needs low"),
        ("[tune.parameters.states]\nchoices = ['table1', 'tabel2']", "choices[1]"),
        ("[tune.parameters.kind]\nlow = 1\nhigh = 2", "not a number: give choices"),
    ],
)
def test_tune_config_refuses_bad_parameter_in_one_line(change: str, expected: str) -> None:
    with pytest.raises(ConfigError) as info:
        loads_tune_config(toy() + change + "\n", source="t.toml")
    message = str(info.value)
    assert expected in message
    assert "\n" not in message and message.startswith("t.toml: ")


def test_tune_config_refuses_out_of_bounds_with_the_schema_rule() -> None:
    bad = toy().replace("high = 0.3", "high = 1.5")
    with pytest.raises(
        ConfigError, match=r"epsilon\] high = 1\.5: epsilon = 1\.5: out of range; allowed ε"
    ):
        loads_tune_config(bad, source="t")


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (toy().split("[tune]")[0], "no [tune] table"),
        (toy() + "[[navigators]]\nname = 'q-varying'\n", "drop the navigators list"),
        (toy().replace('navigator = "q-varying"', 'navigator = "q-varyin"'), "did you mean"),
        (toy("fixed = { epsilon = 0.2 }"), "both fixed and tuned"),
        (toy("fixed = { gamma = 2.0 }"), "gamma = 2.0: out of range"),
        (toy().replace("low = 0.02", "low = 0.3"), "include_default: the default alpha_best"),
        (toy().replace("episodes = 6", "episodes = 0"), "episodes"),
    ],
)
def test_tune_config_refuses_bad_tables(text: str, expected: str) -> None:
    with pytest.raises(ConfigError) as info:
        loads_tune_config(text, source="t")
    assert expected in str(info.value)


TUNE_CONFIGS = sorted((Path(__file__).parents[2] / "configs").glob("tune-*.toml"))


@pytest.mark.parametrize("path", TUNE_CONFIGS, ids=[p.name for p in TUNE_CONFIGS])
def test_shipped_tune_config_loads_with_the_default_inside(path: Path) -> None:
    cfg = load_tune_config(path)
    assert cfg.settings.include_default and cfg.base.n_cells == 6


def test_shipped_tune_configs_exist() -> None:
    assert TUNE_CONFIGS, "configs/ holds the tune config quoted in the README"


def test_tune_config_draws_integer_fields_as_integers() -> None:
    text = toy().replace('navigator = "q-varying"', 'navigator = "texplore"')
    text = text.split("[tune.parameters.alpha_best]")[0] + "[tune.parameters.n_trees]\n"
    cfg = loads_tune_config(text + "low = 2\nhigh = 8\n")
    assert cfg.kinds == {"n_trees": "int"}
    with pytest.raises(ConfigError, match="is an integer: give integer low and high"):
        loads_tune_config(text + "low = 2.5\nhigh = 8\n")


# ---------------------------------------------------------------- the objective


def _summary(median_s: float, success: float, oracle_s: float = 100.0) -> Summary:
    nan = math.nan
    return Summary(
        n=100, successes=int(success * 100), success_rate=success, success_ci_low=nan,
        success_ci_high=nan, mean_time_s=nan, mean_time_ci_low_s=nan, mean_time_ci_high_s=nan,
        median_time_s=median_s, median_time_ci_low_s=nan, median_time_ci_high_s=nan,
        oracle_time_s=oracle_s, mean_ratio=nan, median_ratio=nan, mean_metres_flown=nan,
        mean_redraws=nan,
    )  # fmt: skip


def test_cell_score_is_log_ratio_then_penalised_below_half_success() -> None:
    assert cell_score(_summary(200.0, 0.9), 3600.0) == pytest.approx(math.log(2.0))
    at_half = cell_score(_summary(3600.0, 0.5), 3600.0)
    assert at_half == pytest.approx(math.log(36.0))
    censored = cell_score(_summary(math.inf, 0.25), 3600.0)
    assert censored == pytest.approx(math.log(36.0) + PENALTY * 0.5)
    assert cell_score(_summary(math.inf, 0.0), 3600.0) > censored > at_half
    with pytest.raises(ConfigError, match="oracle"):
        cell_score(_summary(10.0, 1.0, oracle_s=0.0), 3600.0)


def test_holm_adjusts_step_down() -> None:
    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])


# ---------------------------------------------------------------- the search


def test_run_tune_stores_trials_as_sweeps_and_writes_best(tmp_path: Path) -> None:
    cfg = loads_tune_config(toy())
    outcome = run_tune(cfg, tmp_path / "t", trials=3, workers=1)
    assert [r.index for r in outcome.trials] == [0, 1, 2]
    assert outcome.trials[0].params == DEFAULTS  # the default
    assert outcome.best is not None and outcome.best.state == "complete"
    assert outcome.best.value == min(r.value for r in outcome.trials if r.state == "complete")
    for r in outcome.trials:
        folder = tmp_path / "t" / "trials" / f"trial-{r.index:04d}"
        stored = load_config(folder / "config.toml")
        assert stored.navigators[0].alpha_best == r.params["alpha_best"]
        assert len(read_summary(folder)) == r.cells
    best = load_config(tmp_path / "t" / "best.toml")
    assert [n.resolved_label for n in best.navigators] == ["default", "tuned"]
    assert best.navigators[1].epsilon == outcome.best.params["epsilon"]
    assert best.seed == cfg.base.seed + 1
    assert len(_trials(tmp_path / "t")) == 3


def test_run_tune_same_seed_same_trials_on_one_and_two_workers(tmp_path: Path) -> None:
    cfg = loads_tune_config(toy())
    run_tune(cfg, tmp_path / "a", trials=4, workers=1)
    run_tune(cfg, tmp_path / "b", trials=4, workers=2)
    assert _trials(tmp_path / "a") == _trials(tmp_path / "b")
    other = loads_tune_config(toy().replace("seed = 3", "seed = 4"))
    run_tune(other, tmp_path / "c", trials=4, workers=1)
    assert _trials(tmp_path / "c")[1:] != _trials(tmp_path / "a")[1:]


def test_run_tune_prunes_a_hopeless_trial_after_its_first_cell(tmp_path: Path) -> None:
    cfg = loads_tune_config(toy())
    outcome = run_tune(cfg, tmp_path / "t", trials=8, workers=1)
    pruned = [r for r in outcome.trials if r.state == "pruned"]
    assert pruned, "the median pruner should stop at least one of 8 trials"
    assert all(r.cells < 4 for r in pruned)


def test_run_tune_random_sampler_and_halving_pruner_are_seeded(tmp_path: Path) -> None:
    cfg = loads_tune_config(toy('sampler = "random"\npruner = "halving"'))
    first = run_tune(cfg, tmp_path / "a", trials=4, workers=1)
    again = run_tune(cfg, tmp_path / "b", trials=4, workers=1)
    assert _trials(tmp_path / "a") == _trials(tmp_path / "b")
    assert len({r.params["epsilon"] for r in first.trials}) == 4
    assert again.best is not None


def test_run_tune_resume_refuses_another_config_and_extends_the_same(tmp_path: Path) -> None:
    cfg = loads_tune_config(toy())
    run_tune(cfg, tmp_path / "t", trials=2, workers=1)
    before = (tmp_path / "t" / "study.db").read_bytes()
    with pytest.raises(ConfigError, match="holds an earlier tune; continue it with --resume"):
        run_tune(cfg, tmp_path / "t", trials=3)
    other = loads_tune_config(toy().replace("high = 0.3", "high = 0.4"))
    with pytest.raises(ConfigError, match="differs from this one"):
        run_tune(other, tmp_path / "t", trials=3, resume=True)
    assert (tmp_path / "t" / "study.db").read_bytes() == before
    outcome = run_tune(cfg, tmp_path / "t", trials=3, resume=True, workers=1)
    assert outcome.ran == 1 and len(outcome.trials) == 3


def test_run_tune_refuses_a_folder_that_is_not_a_tune(tmp_path: Path) -> None:
    (tmp_path / "t").mkdir()
    (tmp_path / "t" / "notes.txt").write_text("mine\n")
    with pytest.raises(OutputError, match="not an rfseek tune"):
        run_tune(loads_tune_config(toy()), tmp_path / "t", trials=1)
    assert sorted(os.listdir(tmp_path / "t")) == ["notes.txt"]


KILLER = """\
import os, signal, sys
from rfseek.experiments.tune import load_tune_config, run_tune

class Kill:
    cells = 0
    def start(self, total, done): pass
    def trial(self, index, params, episodes): self.index = index
    def advance(self, n): pass
    def cell(self, cell_id, stored):
        if self.index == {trial}:
            self.cells += 1
            if self.cells == {cells}:
                os.kill(os.getpid(), signal.SIGKILL)

run_tune(load_tune_config(sys.argv[1]), sys.argv[2], trials=4, workers=1, monitor=Kill())
"""


@pytest.mark.slow
def test_run_tune_resumes_a_trial_killed_mid_way_to_the_same_best(tmp_path: Path) -> None:
    config = tmp_path / "toy.toml"
    config.write_text(toy())
    script = tmp_path / "kill.py"
    # Killed after trial 2's first cell: every trial runs one cell at least (a trial may be
    # pruned after it, which depends on the defaults of trial 0).
    script.write_text(textwrap.dedent(KILLER.format(trial=2, cells=1)))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    killed = subprocess.run(
        [sys.executable, str(script), str(config), str(tmp_path / "k")],
        env=env, capture_output=True, timeout=600, check=False,
    )  # fmt: skip
    assert killed.returncode == -9, killed.stderr.decode()
    cells = sorted(p.name for p in (tmp_path / "k" / "trials" / "trial-0002" / "cells").iterdir())
    assert len([c for c in cells if c.endswith(".csv")]) == 1  # killed mid-trial
    cfg = loads_tune_config(config.read_text())
    resumed = run_tune(cfg, tmp_path / "k", trials=4, resume=True, workers=1)
    whole = run_tune(cfg, tmp_path / "w", trials=4, workers=1)
    assert _trials(tmp_path / "k") == _trials(tmp_path / "w")
    assert resumed.best == replace(whole.best, wall_s=resumed.best.wall_s)  # type: ignore[arg-type]
    assert resumed.ran == 2  # trial 2 continued, trial 3 new


def test_confirm_best_tests_every_cell_on_fresh_seeds(tmp_path: Path) -> None:
    cfg = loads_tune_config(toy("confirm_seed = 99"))
    run_tune(cfg, tmp_path / "t", trials=2, workers=1)
    result = confirm_best(cfg, tmp_path / "t", 10, workers=1)
    assert (result.episodes, result.seed, len(result.cells)) == (10, 99, 4)
    assert all(0.0 <= c.p_value <= c.p_holm <= 1.0 for c in result.cells)
    folder = tmp_path / "t" / "confirm"
    store = SweepStore(folder, load_config(folder / "config.toml"))
    assert len(store.completed()) == 8
    with (tmp_path / "t" / "confirm.csv").open() as fh:
        assert len(fh.read().splitlines()) == 5
