"""Indoor propagation models with walls and LOS/NLOS [dB], from the standards' own tables.

Four models, each a frozen record (``indoor_model(name, carrier_hz)`` builds one):

- ``cost231-multiwall``: COST 231 multi-wall model, L = L_FS(d) + L_c + Σ_i k_i·L_i.
- ``winner2-a1``: WINNER II D1.1.2 scenario A1 (indoor office / residential), LOS and NLOS.
- ``3gpp-38.901-inh``: 3GPP TR 38.901 InH-Office, LOS and NLOS = max(PL_LOS, PL'_NLOS).
- ``itu-p1238``: ITU-R P.1238 site-general indoor model, L = 20 log f + N log d + L_f(n) − 28.

Every record answers the same small API (all pure functions of its parameters):

- ``loss_db(distance_m, walls, los)``: mean path loss [dB] at distances d [m] (any shape ``S``),
  per-material wall-crossing counts ``walls`` of shape ``(len(WALL_MATERIALS),) + S`` (rows in
  the order of ``WALL_MATERIALS``) and the geometric line-of-sight flag ``los`` (bool, shape S).
- ``condition(los)``: a ``ConditionParams`` (σ_SF [dB], SF decorrelation distance [m], Rician
  K-factor [dB] or None) for the LOS or the NLOS condition.
- ``lines``: the model's LOS line in the compiled kernel's format of ``PathLoss.lines``
  (``[a, b, a, b, d_min², 0]``, PL_LOS = a + b·log10(d²)), and
  ``excess_db(distance_m, walls, los)`` = loss − LOS line, so that the compiled engine can write

      PL(x) = a + b·log10(d(x)²) + excess(d_cell, walls_cell, los_cell)

  with the excess evaluated once per cell centre into a field. At a cell centre this is the
  full formula (to rounding). Elsewhere in the cell the error is the change of the excess
  across the cell; the excess is affine in log10 d with slope Δb [dB per decade] (zero for
  ``cost231-multiwall`` and ``itu-p1238``, 1.3 for WINNER room-to-room NLOS, 18.1 for WINNER
  corridor-to-room, ≤ 21.0 for 3GPP InH NLOS), so ``subcell_error_bound_db`` gives
  |error| ≤ Δb·log10(1 + r/d) for a point r from its cell centre: for a 1 m cell
  (r ≤ 0.71 m) at d = 10 m that is ≤ 0.02 dB (WINNER room-to-room) and ≤ 0.63 dB (3GPP NLOS),
  at d = 30 m ≤ 0.21 dB (3GPP NLOS) — tiny against σ_SF except within a few cells of the
  source, where the field of LOS/NLOS is itself resolved only to a cell.

Distances are clamped to ``min_distance_m`` (1 m) before every formula, as in ``pathloss.py``;
below a model's stated minimum distance the formula is extrapolated (the UAV reaches the
source). Constants carry their table and equation; numbers the standards do not give, or that
could not be read in the standard's own text, are marked *assumed* with the reason.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np
import numpy.typing as npt

from rfseek.errors import ConfigError, check_choice, check_finite, check_nonnegative, check_positive
from rfseek.world.materials import DEFAULT_LOSS_DB

from .constants import INDOOR_MODELS, SPEED_OF_LIGHT_MPS

WALL_MATERIALS = ("heavy", "light", "glass", "door")

# Penetration loss per crossed wall [dB], in the order of WALL_MATERIALS: the materials' own
# defaults, declared once with their sources in ``world/materials.py`` (COST 231 MWM heavy
# 6.9 / light 3.4 dB; 3GPP TR 38.901 Table 7.4.3-1 glass 2.48 / wood door 5.14 dB at 2.4 GHz).
COST231_WALL_LOSS_DB = tuple(float(DEFAULT_LOSS_DB[m]) for m in WALL_MATERIALS)
# WINNER II D1.1.2 Table 4-4, A1 NLOS: light wall 5 dB, heavy wall 12 dB per wall; glass and
# door (WINNER has only light and heavy walls) the materials' defaults.
WINNER_WALL_LOSS_DB = (12.0, 5.0, *COST231_WALL_LOSS_DB[2:])


@dataclass(frozen=True)
class ConditionParams:
    """Large-scale parameters of one propagation condition (LOS or NLOS).

    Args:
        sigma_sf_db: shadow-fading standard deviation σ_SF [dB].
        corr_distance_m: SF decorrelation distance d_corr [m] (Gudmundson exp(−Δ/d_corr)).
        k_factor_db: mean Rician K-factor [dB]; None = Rayleigh (no dominant path).
    """

    sigma_sf_db: float
    corr_distance_m: float
    k_factor_db: float | None


class IndoorModel(Protocol):
    """What the engine and the world side call on any indoor model."""

    name: str
    carrier_hz: float
    min_distance_m: float

    def loss_db(
        self, distance_m: npt.ArrayLike, walls: npt.ArrayLike, los: npt.ArrayLike
    ) -> npt.NDArray[np.float64]: ...

    def excess_db(
        self, distance_m: npt.ArrayLike, walls: npt.ArrayLike, los: npt.ArrayLike
    ) -> npt.NDArray[np.float64]: ...

    def line_db(self, distance_m: npt.ArrayLike) -> npt.NDArray[np.float64]: ...

    def condition(self, los: bool) -> ConditionParams: ...

    @property
    def lines(self) -> npt.NDArray[np.float64]: ...

    @property
    def los_line(self) -> tuple[float, float]: ...

    @property
    def excess_slope_db_per_decade(self) -> float: ...


def _wall_vector(
    name: str, value: Mapping[str, float] | None, default: tuple[float, ...]
) -> tuple[float, ...]:
    """Per-material losses in WALL_MATERIALS order from a name → dB mapping (missing = default)."""
    if value is None:
        return default
    unknown = sorted(set(value) - set(WALL_MATERIALS))
    if unknown:
        raise ConfigError(
            f"{name}: unknown wall material(s) {', '.join(unknown)}; "
            f"use {', '.join(WALL_MATERIALS)}"
        )
    out = []
    for m, d in zip(WALL_MATERIALS, default, strict=True):
        out.append(check_nonnegative(f"{name}[{m!r}]", value.get(m, d), "dB"))
    return tuple(out)


def _distance(distance_m: npt.ArrayLike, d_min_m: float) -> npt.NDArray[np.float64]:
    d = np.asarray(distance_m, dtype=np.float64)
    if np.any(np.isnan(d)):
        raise ConfigError("distance_m contains NaN; give finite distances [m]")
    if np.any(d < 0.0):
        raise ConfigError("distance_m contains negative values; distances are >= 0 [m]")
    return np.maximum(d, d_min_m)


def _walls(walls: npt.ArrayLike, shape: tuple[int, ...]) -> npt.NDArray[np.float64]:
    w = np.asarray(walls, dtype=np.float64)
    n = len(WALL_MATERIALS)
    if w.ndim == 0 or w.shape[0] != n:
        raise ConfigError(
            f"walls must have shape ({n}, ...) with rows {', '.join(WALL_MATERIALS)}; got {w.shape}"
        )
    if np.any(np.isnan(w)) or np.any(w < 0.0):
        raise ConfigError("walls must hold wall-crossing counts >= 0 (no NaN)")
    extra = len(shape) - (w.ndim - 1)
    if extra > 0:  # per-material counts for all distances: rows stay the leading axis
        w = w.reshape((n,) + (1,) * extra + w.shape[1:])
    try:
        return np.broadcast_to(w, (n, *shape))
    except ValueError:
        raise ConfigError(
            f"walls of shape {w.shape} do not match distances of shape {shape}"
        ) from None


def _los(los: npt.ArrayLike, shape: tuple[int, ...]) -> npt.NDArray[np.bool_]:
    b = np.asarray(los)
    if b.dtype != np.bool_:
        raise ConfigError(f"los must be a bool array, got dtype {b.dtype}")
    try:
        return np.broadcast_to(b, shape)
    except ValueError:
        raise ConfigError(
            f"los of shape {b.shape} does not match distances of shape {shape}"
        ) from None


def _check_band(model: str, carrier_hz: float, lo_hz: float, hi_hz: float) -> None:
    if not lo_hz <= carrier_hz <= hi_hz:
        raise ConfigError(
            f"{model} is valid for {lo_hz / 1e9:g}-{hi_hz / 1e9:g} GHz; got carrier "
            f"{carrier_hz / 1e9:g} GHz (choose a carrier in range or another --pathloss)"
        )


def subcell_error_bound_db(
    model: IndoorModel, distance_m: npt.ArrayLike, offset_m: float
) -> npt.NDArray[np.float64]:
    """Bound on |PL − (line + excess at the cell centre)| for a point ``offset_m`` from the centre.

    The excess is affine in log10 d with slope Δb [dB/decade] (or the max of such, for 3GPP), so
    it changes by at most Δb·log10((d + r)/d) when d moves by r, with d clamped at d_min.
    """
    d = np.maximum(np.asarray(distance_m, dtype=np.float64), model.min_distance_m)
    r = check_nonnegative("offset_m", offset_m, "m")
    return np.asarray(model.excess_slope_db_per_decade * np.log10((d + r) / d), dtype=np.float64)


class _LosLine:
    """Shared helpers: the LOS line in the kernel's format and the excess over it."""

    min_distance_m: float

    @property
    def los_line(self) -> tuple[float, float]:  # pragma: no cover - overridden
        raise NotImplementedError

    @property
    def lines(self) -> npt.NDArray[np.float64]:
        """Kernel parameters ``[a, b, a, b, d_min², 0]``: PL_LOS = a + b·log10(d²)."""
        a, b = self.los_line
        return np.array([a, b, a, b, self.min_distance_m**2, 0.0], dtype=np.float64)

    def line_db(self, distance_m: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """The LOS line a + b·log10(d²) [dB] at clamped distances."""
        a, b = self.los_line
        d = _distance(distance_m, self.min_distance_m)
        return np.asarray(a + b * np.log10(d * d), dtype=np.float64)

    def loss_db(
        self, distance_m: npt.ArrayLike, walls: npt.ArrayLike, los: npt.ArrayLike
    ) -> npt.NDArray[np.float64]:  # pragma: no cover - overridden
        raise NotImplementedError

    def excess_db(
        self, distance_m: npt.ArrayLike, walls: npt.ArrayLike, los: npt.ArrayLike
    ) -> npt.NDArray[np.float64]:
        """Mean loss minus the LOS line [dB]: the per-cell field of the decomposition."""
        return np.asarray(self.loss_db(distance_m, walls, los) - self.line_db(distance_m))


@dataclass(frozen=True)
class Cost231MultiWall(_LosLine):
    """COST 231 multi-wall model (MWM), one floor.

    L = L_FS(d) + L_c + Σ_i k_i·L_i  [dB], COST 231 Final Report ("Digital mobile radio towards
    future generation systems", 1999) §4.7.2, eq. (4.7.3) without its floor term
    n_f^((n_f+2)/(n_f+1)−b)·L_f (zero on one floor). L_FS = 20·log10(4π·d·f/c) (Friis).
    k_i = walls of material i crossed by the direct ray, L_i its penetration loss.

    Validity: fitted on office measurements at 900 and 1800 MHz (wall losses at 1.8 GHz); the
    frequency dependence of the free-space term is exact, the wall losses are not re-fitted. Out
    of 0.8-2.0 GHz (*assumed* bounds around the measured bands) it is used as given, without a
    warning: multi-wall models at 2.4 GHz are common practice (with re-measured wall losses).
    LOS and NLOS share the formula (LOS = no wall term).

    σ_SF, d_corr and K are not given by COST 231: *assumed* from WINNER II A1 (D1.1.2 Table
    4-5, same indoor office class): LOS σ = 3 dB, d_corr = 6 m, K = 7 dB; NLOS σ = 6 dB (A1
    room-to-room light walls, Table 4-4), d_corr = 4 m, Rayleigh.

    Args:
        carrier_hz: carrier f [Hz].
        constant_loss_db: L_c [dB]; the report fits it by regression per data set: default 0
            (*assumed*: free space at 1 m plus walls).
        wall_loss_db: material name → L_i [dB]; defaults ``COST231_WALL_LOSS_DB``.
        min_distance_m: distance clamp [m].
    """

    carrier_hz: float = 2.4e9
    constant_loss_db: float = 0.0
    wall_loss_db: Mapping[str, float] | None = None
    min_distance_m: float = 1.0
    name: str = field(default="cost231-multiwall", init=False)

    def __post_init__(self) -> None:
        check_positive("carrier_hz", self.carrier_hz, "Hz")
        check_finite("constant_loss_db", self.constant_loss_db, "dB")
        check_positive("min_distance_m", self.min_distance_m, "m")
        object.__setattr__(
            self, "wall_loss_db", dict(zip(WALL_MATERIALS, self.wall_losses_db, strict=True))
        )

    def __hash__(self) -> int:
        return hash((self.name, self.carrier_hz, self.constant_loss_db, self.wall_losses_db))

    @property
    def wall_losses_db(self) -> tuple[float, ...]:
        """L_i [dB] in WALL_MATERIALS order."""
        return _wall_vector("wall_loss_db", self.wall_loss_db, COST231_WALL_LOSS_DB)

    @property
    def los_line(self) -> tuple[float, float]:
        # 20·log10(4π d f/c) + L_c = [20·log10(4π f/c) + L_c] + 10·log10(d²)
        fs_a = 20.0 * math.log10(4.0 * math.pi * self.carrier_hz / SPEED_OF_LIGHT_MPS)
        return fs_a + self.constant_loss_db, 10.0

    @property
    def excess_slope_db_per_decade(self) -> float:
        return 0.0

    def loss_db(
        self, distance_m: npt.ArrayLike, walls: npt.ArrayLike, los: npt.ArrayLike
    ) -> npt.NDArray[np.float64]:
        d = _distance(distance_m, self.min_distance_m)
        w = _walls(walls, d.shape)
        _los(los, d.shape)
        l_fs = 20.0 * np.log10(4.0 * math.pi * d * self.carrier_hz / SPEED_OF_LIGHT_MPS)
        wall_term = np.tensordot(np.asarray(self.wall_losses_db), w, axes=1)
        return np.asarray(l_fs + self.constant_loss_db + wall_term, dtype=np.float64)

    def condition(self, los: bool) -> ConditionParams:
        return ConditionParams(3.0, 6.0, 7.0) if los else ConditionParams(6.0, 4.0, None)


@dataclass(frozen=True)
class Winner2A1(_LosLine):
    """WINNER II scenario A1, indoor office / residential (IST-4-027756 WINNER II D1.1.2 V1.2).

    Path loss, Table 4-4 (PL = A·log10(d) + B + C·log10(f_c/5 GHz) + X, f_c in GHz):

    - LOS: A = 18.7, B = 46.8, C = 20, σ_SF = 3 dB.
    - NLOS room-to-room through walls (default ``nlos_path``):
      PL = 20·log10(d) + 46.4 + 20·log10(f_c/5) + n_w·L_w, σ_SF = 6 dB (light walls,
      L_w = 5 dB) or 8 dB (heavy walls, L_w = 12 dB). Here n_w·L_w = Σ_i k_i·L_i over the
      materials crossed, and σ_SF follows ``wall_class``.
    - NLOS corridor-to-room: A = 36.8, B = 43.8, C = 20, X = L_w·(n_w − 1), σ_SF = 4 dB. With
      several materials X = Σ_i k_i·L_i − (the loss of the cheapest wall crossed): the first
      wall is inside the steep 36.8 slope (*assumed* generalisation; the table has one class).

    Validity: 2-6 GHz (outside: ConfigError), 3 m < d < 100 m, antenna heights 1-2.5 m.
    *Caveat*: the room-to-room wall term n_w·L_w is as printed in Table 4-4 per the secondary
    sources read here (the WINNER Matlab port counts (n_w − 1)·L_w and estimates n_w from d);
    the D1.1.2 PDF itself could not be read in this session.

    Table 4-5 (A1): K-factor μ = 7 dB (σ_K 6 dB) in LOS, none in NLOS; SF decorrelation
    distance 6 m (LOS), 4 m (NLOS) — both from the WINNER Matlab implementation and QuaDRiGa's
    A1 configs, which quote Table 4-5.

    Args:
        carrier_hz: carrier f_c [Hz].
        nlos_path: ``room-to-room`` or ``corridor-to-room``.
        wall_class: ``light`` or ``heavy``: σ_SF of room-to-room NLOS (6 or 8 dB).
        wall_loss_db: material name → L_w [dB]; defaults ``WINNER_WALL_LOSS_DB``.
        min_distance_m: distance clamp [m].
    """

    carrier_hz: float = 2.4e9
    nlos_path: Literal["room-to-room", "corridor-to-room"] = "room-to-room"
    wall_class: Literal["light", "heavy"] = "light"
    wall_loss_db: Mapping[str, float] | None = None
    min_distance_m: float = 1.0
    name: str = field(default="winner2-a1", init=False)

    def __post_init__(self) -> None:
        check_positive("carrier_hz", self.carrier_hz, "Hz")
        _check_band(self.name, self.carrier_hz, 2.0e9, 6.0e9)
        check_choice("nlos_path", self.nlos_path, ("room-to-room", "corridor-to-room"))
        check_choice("wall_class", self.wall_class, ("light", "heavy"))
        check_positive("min_distance_m", self.min_distance_m, "m")
        object.__setattr__(
            self, "wall_loss_db", dict(zip(WALL_MATERIALS, self.wall_losses_db, strict=True))
        )

    def __hash__(self) -> int:
        return hash(
            (self.name, self.carrier_hz, self.nlos_path, self.wall_class, self.wall_losses_db)
        )

    @property
    def wall_losses_db(self) -> tuple[float, ...]:
        """L_w [dB] in WALL_MATERIALS order."""
        return _wall_vector("wall_loss_db", self.wall_loss_db, WINNER_WALL_LOSS_DB)

    @property
    def _freq_term_db(self) -> float:
        return 20.0 * math.log10(self.carrier_hz / 1e9 / 5.0)

    @property
    def los_line(self) -> tuple[float, float]:
        # 18.7·log10(d) + 46.8 + 20·log10(f/5) = [46.8 + 20·log10(f/5)] + 9.35·log10(d²)
        return 46.8 + self._freq_term_db, 18.7 / 2.0

    @property
    def excess_slope_db_per_decade(self) -> float:
        return (20.0 if self.nlos_path == "room-to-room" else 36.8) - 18.7

    def loss_db(
        self, distance_m: npt.ArrayLike, walls: npt.ArrayLike, los: npt.ArrayLike
    ) -> npt.NDArray[np.float64]:
        d = _distance(distance_m, self.min_distance_m)
        w = _walls(walls, d.shape)
        b = _los(los, d.shape)
        fterm = self._freq_term_db
        lw = np.asarray(self.wall_losses_db)
        total = np.tensordot(lw, w, axes=1)  # Σ_i k_i·L_i
        pl_los = 18.7 * np.log10(d) + 46.8 + fterm
        if self.nlos_path == "room-to-room":
            pl_nlos = 20.0 * np.log10(d) + 46.4 + fterm + total
        else:
            # cheapest crossed wall's loss; 0 where no wall is crossed
            crossed = w > 0.0
            cheapest = np.where(crossed, lw.reshape((-1,) + (1,) * d.ndim), np.inf).min(axis=0)
            x = np.where(np.isfinite(cheapest), total - cheapest, 0.0)
            pl_nlos = 36.8 * np.log10(d) + 43.8 + fterm + x
        return np.asarray(np.where(b, pl_los, pl_nlos), dtype=np.float64)

    def condition(self, los: bool) -> ConditionParams:
        if los:
            return ConditionParams(3.0, 6.0, 7.0)
        if self.nlos_path == "corridor-to-room":
            sigma = 4.0
        else:
            sigma = 6.0 if self.wall_class == "light" else 8.0
        return ConditionParams(sigma, 4.0, None)


# 3GPP TR 38.901 Table 7.4.2-1, indoor LOS probability (d_2D in m).
LOS_PROBABILITY_MODELS = ("mixed-office", "open-office")


def inh_los_probability(
    distance_m: npt.ArrayLike, office: str = "mixed-office"
) -> npt.NDArray[np.float64]:
    """Pr_LOS(d_2D) of 3GPP TR 38.901 Table 7.4.2-1, Indoor-Mixed office or Indoor-Open office.

    Mixed: 1 (d ≤ 1.2 m); exp(−(d − 1.2)/4.7) (1.2 < d < 6.5 m); 0.32·exp(−(d − 6.5)/32.6).
    Open: 1 (d ≤ 5 m); exp(−(d − 5)/70.8) (5 < d ≤ 49 m); 0.54·exp(−(d − 49)/211.7).
    """
    check_choice("LOS-probability model", office, LOS_PROBABILITY_MODELS)
    d = np.asarray(distance_m, dtype=np.float64)
    if np.any(np.isnan(d)):
        raise ConfigError("distance_m contains NaN; give finite distances [m]")
    if office == "mixed-office":
        p = np.where(
            d <= 1.2,
            1.0,
            np.where(d < 6.5, np.exp(-(d - 1.2) / 4.7), 0.32 * np.exp(-(d - 6.5) / 32.6)),
        )
    else:
        p = np.where(
            d <= 5.0,
            1.0,
            np.where(d <= 49.0, np.exp(-(d - 5.0) / 70.8), 0.54 * np.exp(-(d - 49.0) / 211.7)),
        )
    return np.asarray(p, dtype=np.float64)


def draw_inh_los(
    distance_m: npt.ArrayLike, rng: np.random.Generator, office: str = "mixed-office"
) -> npt.NDArray[np.bool_]:
    """LOS drawn per element with Pr_LOS(d) of Table 7.4.2-1 (one uniform per element, in C order).

    The draws are independent per element; for a spatially consistent LOS state, pass a
    correlated uniform field to ``los_from_uniform`` instead (38.901 §7.6.3 uses one).
    """
    d = np.asarray(distance_m, dtype=np.float64)
    return los_from_uniform(d, rng.random(d.shape), office)


def los_from_uniform(
    distance_m: npt.ArrayLike, uniform: npt.ArrayLike, office: str = "mixed-office"
) -> npt.NDArray[np.bool_]:
    """LOS where a uniform variate in [0, 1) is below Pr_LOS(d)."""
    return np.asarray(np.asarray(uniform) < inh_los_probability(distance_m, office))


# Correlation distance of the LOS/NLOS state, InH: 3GPP TR 38.901 Table 7.6.3.1-2 (10 m). The
# table's own text was not in the stored sources; an independent 38.901 spatial-consistency
# calibration script reads the same 10 m for InH ("Table 7.6.3.1-2 Indoor LOS/NLOS state
# correlation distance"), so the value is corroborated, not re-read from the standard.
LOS_STATE_CORR_M = 10.0


def los_from_gaussian(
    distance_m: npt.ArrayLike, gaussian: npt.ArrayLike, office: str = "mixed-office"
) -> npt.NDArray[np.bool_]:
    """LOS from a unit Gaussian field, spatially consistent as 38.901 §7.6.3.3 (procedure A).

    The §7.6.3.1 spatially consistent uniform variate is the Gaussian mapped through its
    CDF, u = Φ(g); the state is LOS where u < Pr_LOS(d) (Table 7.4.2-1). ``gaussian``: zero
    mean, unit variance, correlated exp(−Δ/``LOS_STATE_CORR_M``) (``radio.shadowing``).
    """
    from scipy.special import ndtr

    return los_from_uniform(distance_m, ndtr(np.asarray(gaussian, dtype=np.float64)), office)


@dataclass(frozen=True)
class Inh38901(_LosLine):
    """3GPP TR 38.901 (V17) InH-Office path loss, Table 7.4.1-1 (f_c in GHz, d = d_3D in m).

    - LOS: PL = 32.4 + 17.3·log10(d) + 20·log10(f_c), σ_SF = 3 dB, 1 m ≤ d ≤ 150 m.
    - NLOS: PL = max(PL_LOS, PL'), PL' = 38.3·log10(d) + 17.30 + 24.9·log10(f_c), σ_SF = 8.03 dB;
      optional (``nlos_variant="optional"``): PL' = 32.4 + 20·log10(f_c) + 31.9·log10(d),
      σ_SF = 8.29 dB.

    Validity: 0.5-100 GHz (§7.4.1; outside: ConfigError), 1 m ≤ d_3D ≤ 150 m. rfseek's floor is
    flat, so d_3D = the 2-D distance (antenna height difference neglected, *assumed*). The model
    has no wall term: the map's walls only decide LOS (``los`` = no wall crossed); the standard's
    LOS probability (Table 7.4.2-1) is ``draw_inh_los`` / ``los_from_uniform``.

    Table 7.5-6 (Part-2), InH-Office: K-factor μ_K = 7 dB (σ_K = 4 dB) in LOS, none in NLOS;
    SF correlation distance 10 m (LOS), 6 m (NLOS).

    Args:
        carrier_hz: carrier f_c [Hz].
        nlos_variant: ``standard`` or ``optional`` NLOS formula.
        min_distance_m: distance clamp [m] (the formula's 1 m minimum).
    """

    carrier_hz: float = 2.4e9
    nlos_variant: Literal["standard", "optional"] = "standard"
    min_distance_m: float = 1.0
    name: str = field(default="3gpp-38.901-inh", init=False)

    def __post_init__(self) -> None:
        check_positive("carrier_hz", self.carrier_hz, "Hz")
        _check_band(self.name, self.carrier_hz, 0.5e9, 100e9)
        check_choice("nlos_variant", self.nlos_variant, ("standard", "optional"))
        check_positive("min_distance_m", self.min_distance_m, "m")

    @property
    def _f_log(self) -> float:
        return math.log10(self.carrier_hz / 1e9)

    @property
    def los_line(self) -> tuple[float, float]:
        return 32.4 + 20.0 * self._f_log, 17.3 / 2.0

    @property
    def excess_slope_db_per_decade(self) -> float:
        return (38.3 if self.nlos_variant == "standard" else 31.9) - 17.3

    def loss_db(
        self, distance_m: npt.ArrayLike, walls: npt.ArrayLike, los: npt.ArrayLike
    ) -> npt.NDArray[np.float64]:
        d = _distance(distance_m, self.min_distance_m)
        _walls(walls, d.shape)
        b = _los(los, d.shape)
        lf, ld = self._f_log, np.log10(d)
        pl_los = 32.4 + 17.3 * ld + 20.0 * lf
        if self.nlos_variant == "standard":
            pl_prime = 38.3 * ld + 17.30 + 24.9 * lf
        else:
            pl_prime = 32.4 + 20.0 * lf + 31.9 * ld
        return np.asarray(np.where(b, pl_los, np.maximum(pl_los, pl_prime)), dtype=np.float64)

    def condition(self, los: bool) -> ConditionParams:
        if los:
            return ConditionParams(3.0, 10.0, 7.0)
        return ConditionParams(8.03 if self.nlos_variant == "standard" else 8.29, 6.0, None)


# ITU-R P.1238 (-7 .. -9 editions) Table 2, office distance power loss coefficient N, and
# Table 3, office shadow fading σ [dB]. (band lo, band hi) [GHz], N, σ or None (not tabulated).
# The recommendation gives values at nominal frequencies; the ± bands around them are
# *assumed* (the ISM / licensed band each nominal frequency stands for).
P1238_OFFICE = (
    ((0.85, 0.95), 33.0, None),
    ((1.2, 1.3), 32.0, None),
    ((1.8, 2.0), 30.0, 10.0),
    ((2.4, 2.5), 30.0, None),
    ((3.4, 3.6), 27.0, None),
    ((3.9, 4.1), 28.0, None),
    ((5.15, 5.35), 31.0, 12.0),
    ((5.725, 5.875), 24.0, None),
    ((57.0, 66.0), 22.0, None),
)


@dataclass(frozen=True)
class ItuP1238(_LosLine):
    """ITU-R P.1238 site-general indoor model, office, one floor.

    L_total = 20·log10(f) + N·log10(d) + L_f(n) − 28  [dB], f in MHz, d > 1 m (Rec. ITU-R
    P.1238-7 §3.1, eq. (1)); L_f(n) = 0 on one floor. N from Table 2 (office) at the carrier:
    ``P1238_OFFICE``; a carrier in no tabulated band is a ConfigError unless ``exponent_n`` is
    given. Walls are inside N (site-general): the map's walls and LOS do not enter the loss.

    σ_SF: Table 3, office: 10 dB at 1.8-2 GHz, 12 dB at 5.2 GHz; elsewhere (2.4 GHz
    included) *assumed* 10 dB (the 1.8-2 GHz value). The table values were not re-read from
    the recommendation's text here (secondary sources: ns-3's ItuR1238 model, N = 30 office).
    P.1238 gives one σ for all links, no K-factor and no decorrelation distance: LOS/NLOS
    d_corr and K *assumed* from WINNER II A1 (6 m / 4 m, K = 7 dB in LOS).

    Args:
        carrier_hz: carrier f [Hz].
        exponent_n: N [-]; None = Table 2 at the carrier.
        sigma_sf_db: σ [dB]; None = Table 3 at the carrier (or the *assumed* 10 dB).
        min_distance_m: distance clamp [m] (the formula's 1 m minimum).
    """

    carrier_hz: float = 2.4e9
    exponent_n: float | None = None
    sigma_sf_db: float | None = None
    min_distance_m: float = 1.0
    name: str = field(default="itu-p1238", init=False)

    def __post_init__(self) -> None:
        check_positive("carrier_hz", self.carrier_hz, "Hz")
        check_positive("min_distance_m", self.min_distance_m, "m")
        if self.exponent_n is not None:
            check_positive("exponent_n", self.exponent_n)
        if self.sigma_sf_db is not None:
            check_nonnegative("sigma_sf_db", self.sigma_sf_db, "dB")
        if self.exponent_n is None and self._band() is None:
            bands = ", ".join(f"{lo:g}-{hi:g}" for (lo, hi), _, _ in P1238_OFFICE)
            raise ConfigError(
                f"itu-p1238 tabulates the office exponent N at {bands} GHz; got carrier "
                f"{self.carrier_hz / 1e9:g} GHz (choose one of these or give exponent_n)"
            )

    def _band(self) -> tuple[tuple[float, float], float, float | None] | None:
        f_ghz = self.carrier_hz / 1e9
        for row in P1238_OFFICE:
            (lo, hi), _, _ = row
            if lo <= f_ghz <= hi:
                return row
        return None

    @property
    def n(self) -> float:
        """Distance power loss coefficient N [-]."""
        if self.exponent_n is not None:
            return self.exponent_n
        band = self._band()
        assert band is not None  # guarded by __post_init__
        return band[1]

    @property
    def sigma_db(self) -> float:
        """Shadow-fading σ [dB] of Table 3 (or the override / *assumed* 10 dB)."""
        if self.sigma_sf_db is not None:
            return self.sigma_sf_db
        band = self._band()
        return band[2] if band is not None and band[2] is not None else 10.0

    @property
    def los_line(self) -> tuple[float, float]:
        return 20.0 * math.log10(self.carrier_hz / 1e6) - 28.0, self.n / 2.0

    @property
    def excess_slope_db_per_decade(self) -> float:
        return 0.0

    def loss_db(
        self, distance_m: npt.ArrayLike, walls: npt.ArrayLike, los: npt.ArrayLike
    ) -> npt.NDArray[np.float64]:
        d = _distance(distance_m, self.min_distance_m)
        _walls(walls, d.shape)
        _los(los, d.shape)
        loss = 20.0 * math.log10(self.carrier_hz / 1e6) + self.n * np.log10(d) + 0.0 - 28.0
        return np.asarray(loss, dtype=np.float64)

    def condition(self, los: bool) -> ConditionParams:
        return ConditionParams(self.sigma_db, 6.0 if los else 4.0, 7.0 if los else None)


def indoor_model(name: str, carrier_hz: float = 2.4e9, **params: object) -> IndoorModel:
    """The indoor model ``name`` (one of ``INDOOR_MODELS``) at ``carrier_hz`` with ``params``."""
    check_choice("indoor path-loss model", name, INDOOR_MODELS)
    classes: dict[str, type] = {
        "cost231-multiwall": Cost231MultiWall,
        "winner2-a1": Winner2A1,
        "3gpp-38.901-inh": Inh38901,
        "itu-p1238": ItuP1238,
    }
    try:
        model: IndoorModel = classes[name](carrier_hz=carrier_hz, **params)
    except TypeError as exc:
        raise ConfigError(f"{name}: {exc}") from None
    return model
