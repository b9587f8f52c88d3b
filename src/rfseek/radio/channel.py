"""The radio link as a navigator or the engine assumes it: transmit power, path loss, fading,
and how the UAV samples it (docs/model.md §2–§3)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from rfseek.errors import ConfigError, check_choice, check_finite, check_positive
from rfseek.params import check_sensitivity_dbm

from .building import Building
from .fading import Fading
from .pathloss import PathLoss

__all__ = ["AVERAGING", "Channel"]

AVERAGING = ("db", "linear")


@dataclass(frozen=True)
class Channel:
    """The radio link from the source to the UAV and how the UAV samples it.

    Args:
        p_tx_dbm: transmit power P_tx [dBm] (0 dBm, a wearable: *assumed*).
        pathloss: the large-scale model (3GPP TR 36.814 in the paper preset).
        fading: the small-scale model (XZB sum of sinusoids, spatial, N = 32).
        sample_rate_hz: RSS sampling rate f_rss [Hz] (100 Hz: *assumed*).
        average: ``db`` (mean of dB values, default) or ``linear`` (dB of mean power).
        building: walls, shadowing and LOS fading (``radio/building.py``; none by default).
        sensitivity_dbm: the receiver's sensitivity [dBm]: a sample below it is not received,
            the window average is taken over the received samples and an epoch with none
            reads the sensitivity (docs/model.md §3.3). None (default): every sample is
            received, the paper's channel.
    """

    p_tx_dbm: float = 0.0
    pathloss: PathLoss = field(default_factory=PathLoss)
    fading: Fading = field(default_factory=Fading)
    sample_rate_hz: float = 100.0
    average: str = "db"
    building: Building = field(default_factory=Building)
    sensitivity_dbm: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "sensitivity_dbm", check_sensitivity_dbm(self.sensitivity_dbm))
        check_finite("p_tx_dbm", self.p_tx_dbm, "dBm")
        check_positive("sample_rate_hz", self.sample_rate_hz, "Hz")
        check_choice("average", self.average, AVERAGING)
        if self.pathloss.carrier_hz != self.fading.carrier_hz:
            raise ConfigError(
                f"path loss and fading disagree on the carrier: {self.pathloss.carrier_hz} Hz "
                f"vs {self.fading.carrier_hz} Hz; set both to the same f_c"
            )

    def samples_per_window(self, window_s: float) -> int:
        """n = max(1, round(T_S·f_rss)) samples in one averaging window (halves round up)."""
        check_positive("window_s", window_s, "s")
        return max(1, math.floor(window_s * self.sample_rate_hz + 0.5))
