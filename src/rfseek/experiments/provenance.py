"""Where the settings of a sweep come from, and what machine and versions ran it.

``setting_rows`` lists every scalar setting with its source (the paper's, ours marked
*assumed*, or a model choice; docs/model.md) against the paper preset; ``navigator_rows`` each
navigator with the parameters its agent resolves to; ``manifest_line`` the run's provenance from
``manifest.json``. The reports (``report.md``, ``report.html``) show them as they are.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rfseek.agents import AGENTS, TabularAgent

from .config import SweepConfig, build_cells
from .presets import paper_preset
from .store import MANIFEST_FILE

__all__ = [
    "PROVENANCE",
    "NavigatorRow",
    "SettingRow",
    "manifest_line",
    "navigator_rows",
    "setting_rows",
]

# Where each setting comes from (docs/model.md): the paper's, ours (*assumed*), or a model choice.
PROVENANCE: dict[str, str] = {
    "episodes": "paper (1000 per point)",
    "seed": "rfseek (any root seed)",
    "speeds_mps": "*assumed* (docs/model.md §6)",
    "windows_s": "*assumed* (docs/model.md §6)",
    "map.name": "*assumed* layout (docs/model.md §1)",
    "channel.p_tx_dbm": "*assumed* (docs/model.md §2)",
    "channel.pathloss": "paper (3GPP TR 36.814)",
    "channel.carrier_hz": "*assumed* (docs/model.md §2)",
    "channel.generator": "model choice (XZB sum of sinusoids, docs/model.md §2)",
    "channel.domain": "model choice (spatial; the paper's wording is temporal)",
    "channel.n_sinusoids": "model choice (docs/model.md §2)",
    "channel.k_factor": "paper (Rayleigh)",
    "channel.sample_rate_hz": "*assumed* (docs/model.md §2)",
    "channel.average": "model choice (dB mean, docs/model.md §3)",
    "channel.sensitivity_dbm": "*assumed* (a BLE receiver's, docs/model.md §3.3)",
    "episode.obstacle_rule": "paper (redraw, docs/model.md §3)",
    "episode.success": "paper (s = 1, docs/model.md §5)",
    "episode.t_max_s": "*assumed* (docs/model.md §5)",
    "agent.epsilon": "*assumed* (docs/model.md §4)",
    "agent.gamma": "*assumed* (docs/model.md §4)",
    "agent.varying": "*assumed* schedule (docs/model.md §4)",
    "agent.fixed": "paper (α = 1 in Fig. 4b)",
    "agent.states": "paper (Table 1; one state in Fig. 4c)",
}


def _flat(config: SweepConfig) -> dict[str, Any]:
    data = config.model_dump(exclude_none=True)
    out: dict[str, Any] = {}
    for key, value in data.items():
        if isinstance(value, dict):
            out.update({f"{key}.{k}": v for k, v in value.items()})
        elif key != "navigators":
            out[key] = value
    return out


def _value(v: Any) -> str:
    if isinstance(v, list):
        return ", ".join(f"{x:g}" if isinstance(x, float) else str(x) for x in v)
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


@dataclass(frozen=True)
class SettingRow:
    """One setting of the report: its value, where it comes from, and the paper preset's."""

    key: str  # dotted, as in config.toml
    value: str
    source: str  # PROVENANCE (inline markdown: ``*assumed*``)
    paper: str | None  # the paper preset's value where it differs; None: the same


@dataclass(frozen=True)
class NavigatorRow:
    """One navigator of the report with its resolved agent parameters ("—": not a Q-table)."""

    navigator: str
    agent: str
    states: str
    epsilon: str
    gamma: str
    learning_rate: str
    source: str


def setting_rows(config: SweepConfig) -> list[SettingRow]:
    """Every scalar setting of ``config`` (not the navigators), against the paper preset."""
    paper = _flat(paper_preset())
    rows = []
    for key, value in _flat(config).items():
        if key == "name":
            continue
        source = PROVENANCE.get(key, "rfseek default")
        differs = None if paper.get(key) == value else _value(paper.get(key))
        if differs is not None and source.startswith("paper"):
            # The provenance names the paper's value; this preset chose another.
            source = "this preset's choice (the paper's value beside it)"
        rows.append(SettingRow(key, _value(value), source, differs))
    return rows


def navigator_rows(config: SweepConfig) -> list[NavigatorRow]:
    """One row per navigator: its agent and the parameters it resolves to."""
    rows: list[NavigatorRow] = []
    seen: set[str] = set()
    for cell in build_cells(config):
        if cell.navigator in seen:
            continue
        seen.add(cell.navigator)
        ag = cell.spec.agent
        if not isinstance(ag, TabularAgent):
            origin = "your own (docs/model.md §4.10)" if cell.agent not in AGENTS else "rfseek"
            rows.append(NavigatorRow(cell.navigator, cell.agent, "—", "—", "—", "—", origin))
            continue
        if ag.kind == "random-walk":
            rate, src = "—", "rfseek baseline"
        elif ag.learning_rate == "fixed":
            rate = f"fixed α = {ag.alpha:g}"
            src = PROVENANCE["agent.fixed"] if ag.alpha == 1.0 else "text: α = 0.5"
        else:
            rate = f"varying α: {ag.alpha_worst:g} (s' = 10) → {ag.alpha_best:g} (s' = 1)"
            src = PROVENANCE["agent.varying"]
        source = f"ε, γ {PROVENANCE['agent.epsilon']}; α {src}; states {PROVENANCE['agent.states']}"
        rows.append(
            NavigatorRow(
                cell.navigator,
                cell.agent,
                str(ag.states),
                f"{ag.epsilon:g}",
                f"{ag.gamma:g}",
                rate,
                source,
            )
        )
    return rows


def manifest_line(folder: Path) -> str:
    """Versions, machine and run times from the folder's manifest, in one line."""
    try:
        m = json.loads((folder / MANIFEST_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return "manifest: missing"
    machine = m.get("machine", {})
    return (
        f"rfseek {m.get('rfseek')} (git {m.get('git_commit') or 'unknown'}), Python "
        f"{m.get('python')}, numpy {m.get('numpy')}, numba {m.get('numba')}; machine "
        f"{machine.get('processor')} × {machine.get('cpus')} CPUs; started "
        f"{m.get('started_utc')}, finished {m.get('finished_utc')}"
    )
