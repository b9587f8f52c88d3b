"""Batched, compiled, reproducible episodes: the Monte Carlo engine."""

from .batch import (
    RESULT_COLUMNS,
    BatchResult,
    EpisodeTrace,
    default_workers,
    episode_rng,
    run_batch,
    run_one,
)
from .kernel import LOG_COLUMNS, EpisodeParams, epoch, run_episode
from .spec import OBSTACLE_RULES, SUCCESS_RULES, EpisodeSpec
from .summary import Summary, summarize

__all__ = [
    "LOG_COLUMNS",
    "OBSTACLE_RULES",
    "RESULT_COLUMNS",
    "SUCCESS_RULES",
    "BatchResult",
    "EpisodeParams",
    "EpisodeSpec",
    "EpisodeTrace",
    "Summary",
    "default_workers",
    "episode_rng",
    "epoch",
    "run_batch",
    "run_episode",
    "run_one",
    "summarize",
]
