"""The realistic channel's cost per RSS sample against the paper channel's (issue 13 target:
≤ 1.5×), and the shadowing field of one episode on the office floor (target < 5 ms).

Both channels fly the same navigator on the same map at v = 1 m/s, T_S = 1 s, N = 32, 100 Hz;
the realistic one adds walls (office-rooms-120x75, 3GPP TR 38.901 InH-Office: the per-cell
NLOS excess), geometric LOS with Rician K = 7 dB fading there and Rayleigh elsewhere, and
the per-condition correlated shadowing (σ 3 / 8.03 dB, d_corr 10 / 6 m). The cost compared is
wall time per RSS sample on one core: ``realistic`` with each episode's shadowing field drawn,
``realistic-field-given`` with one field reused (the compiled engine alone: the issue's
per-sample figure). Run: ``python -m pytest benchmarks/test_bench_realistic.py
--benchmark-only -p no:xdist``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np
import numpy.typing as npt
import pytest

from rfseek.agents import make_agent
from rfseek.engine import EpisodeSpec, run_batch
from rfseek.engine.site import SiteFields
from rfseek.radio import Channel, PathLoss
from rfseek.world import builtin_map

PLAN = builtin_map("office-rooms-120x75")
SPECS = {
    "paper": EpisodeSpec(plan=PLAN, agent=make_agent("random-walk"), t_max_s=600.0),
    "realistic": EpisodeSpec(
        plan=PLAN,
        agent=make_agent("random-walk"),
        channel=Channel(pathloss=PathLoss(model="3gpp-38.901-inh")),
        t_max_s=600.0,
    ),
}


@dataclass(frozen=True)
class _FieldGiven(SiteFields):
    """The realistic site with one shadowing field for every episode (no draw)."""

    given: npt.NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0)))

    def draw_shadow(self, rng: np.random.Generator) -> npt.NDArray[np.float64]:
        return self.given


def _field_given(spec: EpisodeSpec) -> EpisodeSpec:
    site = spec.site
    given = site.draw_shadow(np.random.default_rng(0))
    copy = replace(spec)
    copy.__dict__["site"] = _FieldGiven(**{f.name: getattr(site, f.name) for f in fields(site)},
                                        given=given)  # fmt: skip
    return copy


SPECS["realistic-field-given"] = _field_given(SPECS["realistic"])


@pytest.fixture(scope="module", autouse=True)
def _compiled() -> None:
    for spec in SPECS.values():
        run_batch(spec, 2, seed=0, workers=1)


@pytest.mark.parametrize("channel", sorted(SPECS))
def test_bench_channel_cost_per_sample(benchmark, channel: str) -> None:  # type: ignore[no-untyped-def]
    spec = SPECS[channel]
    episodes = 24  # random walks never find the source: every episode flies 600 epochs
    result = benchmark.pedantic(
        run_batch, args=(spec, episodes, 1), kwargs={"workers": 1}, rounds=3
    )
    samples = int(result.epochs.sum()) * spec.n_samples
    benchmark.extra_info.update(
        channel=channel, rss_samples=samples,
        ns_per_sample=1e9 * benchmark.stats.stats.mean / samples,
    )  # fmt: skip


def test_bench_shadowing_field_per_episode(benchmark) -> None:  # type: ignore[no-untyped-def]
    site = SPECS["realistic"].site
    rng = np.random.default_rng(0)
    field = benchmark(site.draw_shadow, rng)
    benchmark.extra_info.update(nodes=int(field.size), grid_cell_m=site.field_cell_m)
