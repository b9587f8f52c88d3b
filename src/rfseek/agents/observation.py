"""The box observation of ``RfSeek-v0`` [P̄ dBm, last reward dB], written once.

The Gymnasium environments (``rfseek.envs.config`` re-exports these) and the trained-policy
navigator (``rfseek.agents.sb3_policy``), which must build the very observation its policy was
trained on, share it. Its bounds depend only on the transmit power, which a navigator's view
knows.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["RSS_ABOVE_TX_DB", "RSS_BELOW_TX_DB", "box_bounds_for_power", "box_observation"]

# The box observation's RSS bound [dB] relative to P_tx: the strongest reading (1 m from the
# source, a +15 dB constructive peak of 32 sinusoids) is about P_tx − 0.3 dB; a window hovering
# in a deep null can sink far, but not in practice below P_tx − 200 dB.
RSS_BELOW_TX_DB = 200.0
RSS_ABOVE_TX_DB = 30.0


def box_bounds_for_power(
    p_tx_dbm: float,
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
    """Bounds of the box observation [P̄ dBm, last reward dB] for transmit power ``p_tx_dbm``
    [dBm], shape (2,) each: P̄ in [P_tx − 200, P_tx + 30] dBm, the reward within ±230 dB."""
    p_tx = float(p_tx_dbm)
    span = RSS_BELOW_TX_DB + RSS_ABOVE_TX_DB
    low = np.array([p_tx - RSS_BELOW_TX_DB, -span], dtype=np.float32)
    high = np.array([p_tx + RSS_ABOVE_TX_DB, span], dtype=np.float32)
    return low, high


def box_observation(
    mean_dbm: npt.ArrayLike,
    reward_db: npt.ArrayLike,
    low: npt.NDArray[np.float32],
    high: npt.NDArray[np.float32],
) -> npt.NDArray[np.float32]:
    """[P̄, r] clipped into the box, float32; shape (..., 2) for inputs of shape (...)."""
    obs = np.stack([np.asarray(mean_dbm, np.float64), np.asarray(reward_db, np.float64)], -1)
    return np.clip(obs, low, high).astype(np.float32)
