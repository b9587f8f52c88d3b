"""Large-scale path loss [dB] against distance [m].

Every model here is affine in ``log10(d²)`` (or the larger of two such lines), so the compiled
kernel evaluates all of them with one logarithm and no square root:

- ``3gpp-36.814``: 3GPP TR 36.814, PL(d) = 128.1 + 37.6·log10(d / 1 km) (the paper's model).
- ``free-space``: Friis, FSPL(d) = 20·log10(4π·d·f_c / c).
- ``max-3gpp-fs``: max(36.814, free space); 36.814 alone falls below free space for d < ~25 m
  at 2.4 GHz, which no real channel does.
- ``log-distance``: PL(d0) + 10·n·log10(d / d0), with PL(d0) the free-space loss at d0 unless
  given.
- the indoor models of ``propagation.py`` (``INDOOR_MODELS``): here their LOS line; the walls,
  the NLOS excess and the shadowing are the building's (``building.py``), added per floor cell
  by the engine.

Distances are clamped to ``min_distance_m`` (1 m) before the formula.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from rfseek._compiled import uncounted
from rfseek.errors import ConfigError, check_choice, check_finite, check_positive

from .constants import INDOOR_MODELS, PATHLOSS_MODELS, SPEED_OF_LIGHT_MPS
from .propagation import indoor_model


@dataclass(frozen=True)
class PathLoss:
    """A path-loss model and its parameters.

    Args:
        model: one of ``PATHLOSS_MODELS``.
        carrier_hz: carrier frequency f_c [Hz], used by the free-space models.
        exponent: path-loss exponent n of ``log-distance`` [-].
        ref_distance_m: reference distance d0 of ``log-distance`` [m].
        ref_loss_db: PL(d0) of ``log-distance`` [dB]; None = free-space loss at d0.
        min_distance_m: distances below this are clamped to it [m].
    """

    model: str = "3gpp-36.814"
    carrier_hz: float = 2.4e9
    exponent: float = 3.0
    ref_distance_m: float = 1.0
    ref_loss_db: float | None = None
    min_distance_m: float = 1.0

    def __post_init__(self) -> None:
        check_choice("path-loss model", self.model, PATHLOSS_MODELS)
        check_positive("carrier_hz", self.carrier_hz, "Hz")
        check_positive("exponent", self.exponent)
        check_positive("ref_distance_m", self.ref_distance_m, "m")
        check_positive("min_distance_m", self.min_distance_m, "m")
        if self.ref_loss_db is not None:
            check_finite("ref_loss_db", self.ref_loss_db, "dB")

    @property
    def indoor(self) -> bool:
        """True for an indoor model (walls and LOS/NLOS from the floor plan)."""
        return self.model in INDOOR_MODELS

    @property
    def lines(self) -> npt.NDArray[np.float64]:
        """Kernel parameters ``[a1, b1, a2, b2, d_min², use_max]``: PL = a + b·log10(d²)."""
        if self.indoor:
            model = indoor_model(self.model, self.carrier_hz, min_distance_m=self.min_distance_m)
            return np.asarray(model.lines, dtype=np.float64)
        fs_a = 20.0 * math.log10(4.0 * math.pi * self.carrier_hz / SPEED_OF_LIGHT_MPS)
        fs_b = 10.0
        # 128.1 + 37.6·log10(d/1000) = 128.1 − 3·37.6 + 18.8·log10(d²)
        g_a, g_b = 128.1 - 3.0 * 37.6, 18.8
        if self.model == "3gpp-36.814":
            a1, b1, a2, b2, use_max = g_a, g_b, g_a, g_b, 0.0
        elif self.model == "free-space":
            a1, b1, a2, b2, use_max = fs_a, fs_b, fs_a, fs_b, 0.0
        elif self.model == "max-3gpp-fs":
            a1, b1, a2, b2, use_max = g_a, g_b, fs_a, fs_b, 1.0
        elif self.model == "log-distance":
            d0 = self.ref_distance_m
            pl0 = self.ref_loss_db if self.ref_loss_db is not None else fs_a + 20.0 * math.log10(d0)
            b1 = 5.0 * self.exponent
            a1 = pl0 - b1 * math.log10(d0 * d0)
            a2, b2, use_max = a1, b1, 0.0
        else:  # pragma: no cover - guarded by __post_init__
            raise ConfigError(self.model)
        return np.array([a1, b1, a2, b2, self.min_distance_m**2, use_max], dtype=np.float64)

    def loss_db(self, distance_m: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Path loss [dB] at each distance [m] (any shape; clamped at ``min_distance_m``)."""
        d = np.asarray(distance_m, dtype=np.float64)
        if np.any(np.isnan(d)):
            raise ConfigError("distance_m contains NaN")
        a1, b1, a2, b2, d2_min, use_max = self.lines
        log_d2 = np.log10(np.maximum(d * d, d2_min))
        loss = a1 + b1 * log_d2
        if use_max:
            loss = np.maximum(loss, a2 + b2 * log_d2)
        return np.asarray(loss, dtype=np.float64)


@uncounted
def pathloss_db_from_d2(lines: npt.NDArray[np.float64], d2_m2: float) -> float:
    """Path loss [dB] at squared distance d² [m²]; ``lines`` from ``PathLoss.lines``."""
    log_d2 = math.log10(max(d2_m2, lines[4]))
    loss = lines[0] + lines[1] * log_d2
    if lines[5] != 0.0:
        loss = max(loss, lines[2] + lines[3] * log_d2)
    return loss
