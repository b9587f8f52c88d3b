"""How the building shapes the mean power beyond the distance: walls, shadowing, LOS fading.

A ``Building`` is part of the ``Channel``. With the default (nothing set) and one of the
distance-only path-loss models the channel is exactly the paper's. With an indoor model
(``radio.propagation.INDOOR_MODELS``, chosen by ``PathLoss.model``) the engine weights the
floor plan's wall crossings with the per-material losses, decides LOS geometrically, adds the
correlated shadowing with the model's σ and d_corr per condition, and makes the fast fading
Rician with the model's K-factor where the sample has LOS and Rayleigh where it has not
(docs/model.md, "Real buildings").

Args:
    wall_loss_db: material name (heavy, light, glass, door) → loss per wall crossed [dB];
        None or a missing name = the default (the model's own value where the standard gives
        one — WINNER II A1's light/heavy walls —, else ``world.materials.DEFAULT_LOSS_DB``).
    shadowing_db: σ_SF of the log-normal shadowing [dB] in both conditions; None = the
        model's per-condition values (no shadowing with a distance-only model); 0 = none.
    shadowing_corr_m: its decorrelation distance d_corr [m] (Gudmundson exp(−Δ/d_corr)); None =
        the model's per condition, or ``DEFAULT_CORR_M`` with a distance-only model.
    los_fading: Rician fading with the model's LOS K-factor where LOS, Rayleigh where not
        (indoor models with a K-factor only); False keeps ``Fading`` as given everywhere.
    radio_map: a radio map file (``.npz`` grid or ``.csv`` survey, ``radio/radiomap.py``): its
        mean path gain replaces the path-loss model (site-specific truth); the fast fading,
        and shadowing if asked for, come on top. None = the path-loss model.
    los_rule: how a floor cell's LOS condition is decided: ``geometric`` (no wall crossed on
        the straight line from the source) or ``probability`` (3GPP TR 38.901 InH only:
        drawn per episode with Pr_LOS of Table 7.4.2-1, spatially consistent as 38.901
        clause 7.6.3.3; ``engine.site``, docs/model.md §9.2).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from rfseek.errors import ConfigError, check_choice, check_nonnegative, check_positive

from .propagation import WALL_MATERIALS

__all__ = ["DEFAULT_CORR_M", "LOS_RULES", "Building"]

# d_corr of shadowing on a distance-only model [m]: *assumed*, WINNER II A1's LOS value
# (D1.1.2 Table 4-5, 6 m), the models that have none take their numbers from A1 too.
DEFAULT_CORR_M = 6.0
LOS_RULES = ("geometric", "probability")


@dataclass(frozen=True)
class Building:
    """The site-specific part of the channel (see the module docstring)."""

    wall_loss_db: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    shadowing_db: float | None = None
    shadowing_corr_m: float | None = None
    los_fading: bool = True
    radio_map: str | None = None
    los_rule: str = "geometric"

    def __post_init__(self) -> None:
        losses = dict(self.wall_loss_db)
        unknown = sorted(set(losses) - set(WALL_MATERIALS))
        if unknown:
            raise ConfigError(
                f"wall_loss_db: unknown wall material(s) {', '.join(unknown)}; "
                f"use {', '.join(WALL_MATERIALS)}"
            )
        for name, value in losses.items():
            check_nonnegative(f"wall_loss_db[{name!r}]", value, "dB")
        object.__setattr__(self, "wall_loss_db", MappingProxyType(losses))
        if self.shadowing_db is not None:
            check_nonnegative("shadowing_db", self.shadowing_db, "dB")
        if self.shadowing_corr_m is not None:
            check_positive("shadowing_corr_m", self.shadowing_corr_m, "m")
        if self.radio_map is not None and not str(self.radio_map).strip():
            raise ConfigError("radio_map must be a file path (.npz or .csv), got an empty string")
        check_choice("los_rule", self.los_rule, LOS_RULES)

    def __hash__(self) -> int:
        return hash(
            (
                tuple(sorted(self.wall_loss_db.items())),
                self.shadowing_db,
                self.shadowing_corr_m,
                self.los_fading,
                self.radio_map,
                self.los_rule,
            )
        )

    def __reduce__(self) -> tuple[type[Building], tuple[object, ...]]:
        # A mapping proxy does not pickle: rebuild from a plain dict (processes, Dask, envs).
        return (
            Building,
            (
                dict(self.wall_loss_db),
                self.shadowing_db,
                self.shadowing_corr_m,
                self.los_fading,
                self.radio_map,
                self.los_rule,
            ),
        )

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, Building)
            and hash(self) == hash(other)
            and (dict(self.wall_loss_db) == dict(other.wall_loss_db))
        )
