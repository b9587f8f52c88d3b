"""Batched, compiled, reproducible episodes: the Monte Carlo engine."""

from .batch import (
    RESULT_COLUMNS,
    STATE1_COLUMN,
    BatchResult,
    EpisodeTrace,
    default_workers,
    episode_rng,
    result_columns,
    run_batch,
    run_one,
)
from .kernel import LOG_COLUMNS, EpisodeOutcome, EpisodeParams, epoch, run_episode
from .spec import OBSTACLE_RULES, SUCCESS_RULES, EpisodeSpec
from .summary import STATE1_FIELDS, Summary, summarize

__all__ = [
    "LOG_COLUMNS",
    "OBSTACLE_RULES",
    "RESULT_COLUMNS",
    "STATE1_COLUMN",
    "STATE1_FIELDS",
    "SUCCESS_RULES",
    "BatchResult",
    "EpisodeOutcome",
    "EpisodeParams",
    "EpisodeSpec",
    "EpisodeTrace",
    "Summary",
    "default_workers",
    "episode_rng",
    "epoch",
    "result_columns",
    "run_batch",
    "run_episode",
    "run_one",
    "summarize",
]
