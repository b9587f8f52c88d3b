"""The team doors of ``rfseek run``, ``fly`` and ``compare`` (docs/model.md §10)."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from ._main_runner import assert_one_line_error, run_main

BASE = ["--map", "toy", "--agent", "gradient", "--t-max-s", "200", "--workers", "1"]


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def test_team_run_writes_one_row_per_mission(tmp_path: Path) -> None:
    out = tmp_path / "team.csv"
    outcome = run_main(["run", *BASE, "--episodes", "3", "--uavs", "3", "--sources", "2",
                        "--out", str(out)])  # fmt: skip
    assert outcome.code == 0, outcome.text
    rows = _rows(out)
    assert [r["mission"] for r in rows] == ["0", "1", "2"]
    assert {"source1_found_s", "source2_found_s", "uav3_metres_flown", "oracle_time_s"} <= set(
        rows[0]
    )
    assert (tmp_path / "team.csv.json").is_file()
    assert "every source found" in outcome.out


def test_team_run_is_the_single_run_for_one_uav_and_one_source(tmp_path: Path) -> None:
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert run_main(["run", *BASE, "--episodes", "2", "--out", str(a)]).code == 0
    team = run_main(["run", *BASE, "--episodes", "2", "--uavs", "1", "--sources", "1",
                     "--source-motion", "still", "--out", str(b)])  # fmt: skip
    assert team.code == 0
    assert a.read_bytes() == b.read_bytes()  # the single-UAV code path, unchanged


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        (["--uavs", "0"], "--uavs"),
        (["--sources", "0"], "--sources"),
        (["--uavs", "65"], "--uavs"),
        (["--source-motion", "path"], "--source-path"),
        (["--sources", "2", "--source-motion", "walk", "--source-path", "x.csv"], "x.csv"),
        (["--source-motion", "run"], "--source-motion"),
        (["--readings", "max"], "--readings"),
        (["--uavs", "2", "--starts", "nowhere.csv"], "--starts nowhere.csv: cannot read it"),
    ],
)
def test_team_run_refuses_bad_input_in_one_line(
    tmp_path: Path, extra: list[str], match: str
) -> None:
    out = tmp_path / "x.csv"
    outcome = run_main(["run", *BASE, *extra, "--out", str(out)])
    line = assert_one_line_error(outcome)
    assert match in line
    assert not out.exists() and not (tmp_path / "x.csv.json").exists()


def test_team_run_refuses_a_path_through_a_wall(tmp_path: Path) -> None:
    path = tmp_path / "walk.csv"
    path.write_text("t_s,x_m,y_m\n0,2,2\n10,17.75,10.25\n")
    out = tmp_path / "x.csv"
    outcome = run_main(["run", *BASE, "--source-motion", "path", "--source-path", str(path),
                        "--out", str(out)])  # fmt: skip
    assert "wall" in assert_one_line_error(outcome)
    assert not out.exists()


def test_team_run_flies_a_scripted_source(tmp_path: Path) -> None:
    path = tmp_path / "walk.csv"
    path.write_text("t_s,x_m,y_m\n0,17.75,10.25\n30,17.75,4.25\n")
    out = tmp_path / "team.csv"
    outcome = run_main(["run", *BASE, "--episodes", "2", "--uavs", "2", "--source-motion",
                        "path", "--source-path", str(path), "--out", str(out)])  # fmt: skip
    assert outcome.code == 0, outcome.text
    assert len(_rows(out)) == 2


def test_team_fly_draws_the_mission_and_logs_every_uav(tmp_path: Path) -> None:
    png, gif, log = tmp_path / "team.png", tmp_path / "team.gif", tmp_path / "team.csv"
    outcome = run_main(["fly", "--map", "toy", "--agent", "gradient", "--t-max-s", "120",
                        "--uavs", "2", "--sources", "2", "--source-motion", "walk",
                        "--out", str(png), "--animate", str(gif), "--log", str(log)])  # fmt: skip
    assert outcome.code == 0, outcome.text
    assert png.stat().st_size > 10_000 and gif.stat().st_size > 10_000
    rows = _rows(log)
    assert {r["uav"] for r in rows} == {"1", "2"}
    assert {"rss1_dbm", "rss2_dbm", "source2_x_m"} <= set(rows[0])


def test_team_fly_refuses_bad_input_before_writing(tmp_path: Path) -> None:
    png = tmp_path / "team.png"
    outcome = run_main(["fly", "--map", "toy", "--uavs", "2", "--sources", "0", "--out", str(png)])
    assert "--sources" in assert_one_line_error(outcome)
    assert not png.exists()


def test_team_compare_writes_a_table_per_cell(tmp_path: Path) -> None:
    out = tmp_path / "cmp"
    outcome = run_main(["compare", "--out", str(out), "--maps", "toy", "--agents",
                        "gradient,random-walk", "--speeds-mps", "1", "--windows-s", "1",
                        "--episodes", "2", "--t-max-s", "200", "--uavs", "2", "--sources",
                        "2", "--workers", "1"])  # fmt: skip
    assert outcome.code == 0, outcome.text
    rows = _rows(out / "team-compare.csv")
    assert [r["navigator"] for r in rows] == ["gradient", "random-walk"]
    assert (out / "missions" / "0-toy" / "gradient-v1-w1.csv").is_file()
    assert "| toy | gradient |" in (out / "team-compare.md").read_text()
    again = run_main(["compare", "--out", str(out), "--maps", "toy", "--agents", "gradient",
                      "--uavs", "2", "--resume"])  # fmt: skip
    assert "--resume" in assert_one_line_error(again)


def test_team_run_flies_bayes_team_by_name(tmp_path: Path) -> None:
    team, copies = tmp_path / "team.csv", tmp_path / "copies.csv"
    args = ["run", "--map", "toy", "--t-max-s", "200", "--workers", "1", "--episodes", "3",
            "--uavs", "3", "--sources", "2"]  # fmt: skip
    shared = run_main([*args, "--agent", "bayes-team", "--out", str(team)])
    assert shared.code == 0, shared.text
    assert "bayes-team × 3 UAVs" in shared.out
    assert run_main([*args, "--agent", "bayes", "--out", str(copies)]).code == 0
    # the same missions (sources, oracle) flown by another team navigator
    assert [r["oracle_time_s"] for r in _rows(team)] == [r["oracle_time_s"] for r in _rows(copies)]
    assert [r["time_s"] for r in _rows(team)] != [r["time_s"] for r in _rows(copies)]


def test_team_run_bayes_team_alone_is_bayes(tmp_path: Path) -> None:
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    args = ["run", "--map", "toy", "--t-max-s", "200", "--workers", "1", "--episodes", "3"]
    assert run_main([*args, "--agent", "bayes", "--out", str(a)]).code == 0
    assert run_main([*args, "--agent", "bayes-team", "--out", str(b)]).code == 0
    ra, rb = _rows(a), _rows(b)
    keys = [k for k in ra[0] if k not in ("agent", "navigator")]
    assert [[r[k] for k in keys] for r in ra] == [[r[k] for k in keys] for r in rb]


def test_median_ci_text_says_when_there_is_no_interval() -> None:
    from rfseek.cli._team import median_ci_text

    assert median_ci_text(-float("inf"), float("inf")) == "95 % CI needs ≥ 6 episodes"
    assert median_ci_text(10.0, float("inf")) == "95 % CI 10.0 s–> T_max"
    assert median_ci_text(10.0, 12.5) == "95 % CI 10.0 s–12.5 s"


@pytest.mark.parametrize(
    ("rows", "match"),
    [
        ("1.75,1.75\n5.0,6.0\n", "line 3: the start (5, 6) m is in or touching a wall"),
        ("1.75,1.75\n30,2\n", "line 3: the start (30, 2) m is not strictly inside"),
        ("1.75,1.75\n", "1 starts for --uavs 2"),
        ("1.75,1.75\n2.25,2.25\n3.25,1.75\n", "3 starts for --uavs 2"),
    ],
)
def test_team_run_refuses_bad_starts_files_before_writing(
    tmp_path: Path, rows: str, match: str
) -> None:
    starts = tmp_path / "starts.csv"
    starts.write_text("x_m,y_m\n" + rows)
    out = tmp_path / "x.csv"
    outcome = run_main(["run", *BASE, "--uavs", "2", "--starts", str(starts), "--out", str(out)])
    assert match in assert_one_line_error(outcome)
    assert not out.exists()


def test_team_run_flies_from_the_given_or_spread_starts(tmp_path: Path) -> None:
    starts = tmp_path / "starts.csv"
    starts.write_text("x_m,y_m\n1.75,1.75\n10.25,6.25\n")
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    for path, rule in ((a, str(starts)), (b, "spread")):
        outcome = run_main(["run", *BASE, "--episodes", "2", "--uavs", "2", "--starts", rule,
                            "--out", str(path)])  # fmt: skip
        assert outcome.code == 0, outcome.text
    entry = tmp_path / "c.csv"
    assert run_main(["run", *BASE, "--episodes", "2", "--uavs", "2", "--out", str(entry)]).code == 0
    oracle = {p: {r["oracle_time_s"] for r in _rows(p)} for p in (a, b, entry)}
    assert oracle[a] != oracle[entry] and oracle[b] != oracle[entry]  # the oracle's starts
    assert __import__("json").loads((tmp_path / "b.csv.json").read_text())["team"]["starts"] == (
        "spread"
    )


def test_study_team_stores_missions_and_resumes_without_rerunning(tmp_path: Path) -> None:
    out = tmp_path / "study"
    args = ["study", "team", "--out", str(out), "--agents", "bayes-team", "--uavs", "1,2",
            "--sources", "1", "--motions", "still", "--starts", "spread,entry", "--missions",
            "2", "--realistic-missions", "0", "--t-max-s", "200"]  # fmt: skip
    first = run_main(args)
    assert first.code == 0, first.text
    cells = sorted(p.name for p in (out / "cells" / "office").glob("*.csv"))
    assert cells == [
        "bayes-team-k1-m1-still-entry.csv", "bayes-team-k2-m1-still-entry.csv",
        "bayes-team-k2-m1-still-spread.csv",
    ]  # fmt: skip
    stored = {p: p.read_bytes() for p in (out / "cells" / "office").glob("*.csv")}
    assert all(len(_rows(p)) == 2 for p in stored)
    assert (out / "team-study.png").stat().st_size > 10_000
    table = _rows(out / "team-study.csv")
    assert {(r["uavs"], r["starts"]) for r in table} == {("1", "entry"), ("2", "entry"),
                                                          ("2", "spread")}  # fmt: skip
    again = run_main([*args[:-4], "--missions", "3", "--realistic-missions", "0", "--t-max-s",
                      "200", "--resume"])  # fmt: skip
    assert again.code == 0, again.text
    for p, text in stored.items():  # the stored missions kept, one more flown
        rows = _rows(p)
        assert len(rows) == 3 and p.read_bytes().startswith(text)
    refused = run_main([*args[:-1], "300", "--resume"])
    assert "t_max_s 200.0 → 300.0" in assert_one_line_error(refused)
    assert run_main(args).code != 0  # not an empty folder without --resume


def test_team_results_load_as_one_row_per_mission(tmp_path: Path) -> None:
    pytest.importorskip("pandas")
    import rfseek
    from rfseek.errors import ConfigError

    out = tmp_path / "team.csv"
    outcome = run_main(["run", *BASE, "--episodes", "3", "--uavs", "2", "--sources", "2",
                        "--out", str(out)])  # fmt: skip
    assert outcome.code == 0, outcome.text
    frame = rfseek.load(out)
    assert list(frame["mission"]) == [0, 1, 2]
    assert frame["uavs"].tolist() == [2, 2, 2] and set(frame["navigator"]) == {"gradient"}
    assert str(frame["success"].dtype) == "bool" and str(frame["source2_found_by"].dtype) == "int64"
    assert (frame["censored"] == ~frame["success"]).all()
    rows = _rows(out)
    assert frame["time_s"].tolist() == [float(r["time_s"]) for r in rows]
    with pytest.raises(ConfigError, match="a team result") as info:
        rfseek.load_summary(out)
    assert "\n" not in str(info.value)


def test_study_team_leaves_a_world_out_with_zero_missions(tmp_path: Path) -> None:
    out = tmp_path / "study"
    args = ["study", "team", "--out", str(out), "--agents", "bayes-team", "--uavs", "1",
            "--sources", "1", "--motions", "still", "--t-max-s", "10"]  # fmt: skip
    only = run_main([*args, "--missions", "0", "--realistic-missions", "1"])
    assert only.code == 0, only.text
    assert not (out / "cells" / "office").exists()  # office-120x75 left out
    assert [p.name for p in (out / "cells" / "realistic").glob("*.csv")] == [
        "bayes-team-k1-m1-still-entry.csv"
    ]
    assert {r["world"] for r in _rows(out / "team-study.csv")} == {"realistic"}
    for missions, realistic, says in [
        ("0", "0", "--missions and --realistic-missions are both 0"),
        ("-1", "1", "--missions must be >= 0"),
        ("1", "-2", "--realistic-missions must be >= 0"),
    ]:
        empty = tmp_path / f"refused{missions}{realistic}"
        refused = run_main([*args[:3], str(empty), *args[4:], "--missions", missions,
                            "--realistic-missions", realistic])  # fmt: skip
        assert says in assert_one_line_error(refused)
        assert not empty.exists()  # nothing written
