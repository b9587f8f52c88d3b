"""A trained Stable-Baselines3 policy as a navigator (``--agent sb3:policy.zip``).

``rfseek train`` (``rfseek.envs.sb3``) writes an SB3 model file with one more entry,
``rfseek-policy.json``: the algorithm, the observation kind, the world it was trained in (the
``RunConfig`` of map, channel, episode rules, speed and window) and the same world as its
navigator would see it (``view_record``: flight, obstacle rule, T_max, start, and digests of
the walls and the channel). ``load_policy(path)`` reads that entry (not the model) and returns
an ``Sb3Policy``, a frozen ``PythonAgent`` holding the path; the engine's Python episode loop
(``rfseek.engine.pyloop``) then asks it for a navigator each episode. The navigator loads the
model once per process, builds the observation from each ``EpochResult`` exactly as
``RfSeekEnv`` does (``Discrete``: the 0-based Table 1 state; ``box``: [P̄, last reward]
clipped by ``rfseek.agents.observation.box_observation``, the env's own, to the bounds of the
world's P_tx) and flies
``model.predict(obs, deterministic=True)`` (on the 10 Table 1 states: asked once per state and
remembered, the same answer as asking every epoch). It draws nothing from the episode's
generator, so a policy's episode is the env's episode of the same seed under that policy, to
the last bit.

Another world: flying a policy in a world other than its training world (another map, speed,
window, T_max, obstacle rule or channel) is allowed (it measures how the policy generalises)
and warned once per process and world with a ``PolicyWorldWarning`` naming every difference;
``world_differences(policy, view)`` gives the same list to a caller that wants to print or
refuse it. A file without the entry (a bare SB3 model) is refused in one line.

A policy file holds pickled Python objects (SB3 stores spaces and schedules with cloudpickle):
load only files you trust, as any SB3 or PyTorch checkpoint.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import re
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rfseek.errors import ConfigError

from .base import EpochResult, Navigator
from .observation import box_bounds_for_power, box_observation

if TYPE_CHECKING:
    from .view import NavigatorView

__all__ = [
    "ALGOS",
    "META_ENTRY",
    "OBSERVATIONS",
    "PolicyWorldWarning",
    "Sb3Navigator",
    "Sb3Policy",
    "check_sb3_installed",
    "load_policy",
    "read_policy_meta",
    "view_record",
    "world_differences",
    "write_policy_meta",
]

META_ENTRY = "rfseek-policy.json"  # the entry rfseek adds to SB3's zip
FORMAT = "rfseek-sb3-policy"
FORMAT_VERSION = 1
ALGOS = ("ppo", "dqn")
OBSERVATIONS = ("discrete", "box")  # as rfseek.envs.config.OBSERVATIONS
N_STATES = 10  # the discrete observation: Table 1 states 0 … 9 (rfseek.envs.config.N_STATES)
SB3_EXTRA_HINT = (
    "install the sb3 extra: pip install 'rfseek[sb3]' (a CPU build of torch first, e.g. "
    "pip install torch==2.13.0)"
)
_LABEL_CHARS = re.compile(r"[^A-Za-z0-9._+-]+")


class PolicyWorldWarning(UserWarning):
    """A trained policy flies a world other than the one it was trained in."""


def check_sb3_installed(what: str) -> None:
    """Refuse in one line, naming the extra, when Stable-Baselines3 or torch is missing."""
    missing = [m for m in ("stable_baselines3", "torch") if importlib.util.find_spec(m) is None]
    if missing:
        raise ConfigError(f"{what} needs {' and '.join(missing)}; {SB3_EXTRA_HINT}")


def _digest(data: bytes) -> str:
    return hashlib.blake2b(data, digest_size=12).hexdigest()


def view_record(view: NavigatorView) -> dict[str, Any]:
    """The world as a navigator sees it, as JSON data (what ``world_differences`` compares)."""
    walls = view.walls
    return {
        "speed_mps": float(view.speed_mps),
        "window_s": float(view.window_s),
        "t_max_s": float(view.t_max_s),
        "obstacle_rule": view.obstacle_rule,
        "stop_margin_m": float(view.stop_margin_m),
        "n_samples": int(view.n_samples),
        "start_m": [float(v) for v in view.start_m],
        "cell_m": float(view.cell_m),
        "walls_shape": [int(n) for n in walls.shape],
        "walls_digest": _digest(np.ascontiguousarray(walls, dtype=np.bool_).tobytes()),
        "p_tx_dbm": float(view.channel.p_tx_dbm),
        "channel_digest": _digest(repr(view.channel).encode()),
    }


# What a difference is called in the warning, and whether its values are shown.
_COMPARED = (
    ("speed_mps", "speed [m/s]", True),
    ("window_s", "window T_S [s]", True),
    ("t_max_s", "T_max [s]", True),
    ("obstacle_rule", "obstacle rule", True),
    ("stop_margin_m", "stop margin [m]", True),
    ("n_samples", "samples per window", True),
    ("start_m", "start [m]", True),
    ("cell_m", "cell size [m]", True),
    ("walls_shape", "map size [cells]", True),
    ("walls_digest", "walls", False),
    ("p_tx_dbm", "P_tx [dBm]", True),
    ("channel_digest", "channel model", False),
)


def _differences(trained: dict[str, Any], here: dict[str, Any]) -> list[str]:
    out = []
    for key, name, show in _COMPARED:
        a, b = trained.get(key), here.get(key)
        if a == b:
            continue
        if key == "walls_digest" and trained.get("walls_shape") != here.get("walls_shape"):
            continue  # already said by the map size
        out.append(f"{name} {_show(a)} → {_show(b)}" if show else f"{name} differ")
    return out


def _show(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, list):
        return "(" + ", ".join(_show(v) for v in value) + ")"
    return str(value)


def write_policy_meta(path: str | os.PathLike[str], meta: dict[str, Any]) -> None:
    """Add ``meta`` (with the format's name and version) to the SB3 zip at ``path``."""
    record = {"format": FORMAT, "version": FORMAT_VERSION, **meta}
    with zipfile.ZipFile(path, mode="a") as archive:
        archive.writestr(META_ENTRY, json.dumps(record, indent=2, sort_keys=True) + "\n")


def read_policy_meta(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The rfseek entry of a policy file, checked; ``ConfigError`` (one line) if it is none."""
    where = f"policy {os.fspath(path)!r}"
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{where}: no such file; train one with rfseek train ... --out FILE.zip")
    try:
        with zipfile.ZipFile(p) as archive:
            if META_ENTRY not in archive.namelist():
                raise ConfigError(
                    f"{where}: not an rfseek policy (no {META_ENTRY} inside: a bare SB3 "
                    "model does not say which world it was trained in); train it with "
                    "rfseek train"
                )
            text = archive.read(META_ENTRY).decode("utf-8")
    except (zipfile.BadZipFile, OSError, UnicodeDecodeError) as exc:
        raise ConfigError(
            f"{where}: not a policy file ({exc}); train one with rfseek train"
        ) from None
    try:
        meta = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{where}: its {META_ENTRY} is not JSON ({exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ConfigError(f"{where}: its {META_ENTRY} is not an {FORMAT} record")
    if meta.get("version") != FORMAT_VERSION:
        raise ConfigError(
            f"{where}: policy format version {meta.get('version')!r}, this rfseek reads "
            f"version {FORMAT_VERSION}; retrain it with this rfseek's rfseek train"
        )
    problems = []
    if meta.get("algo") not in ALGOS:
        problems.append(f"algo {meta.get('algo')!r} (valid: {', '.join(ALGOS)})")
    if meta.get("observation") not in OBSERVATIONS:
        problems.append(
            f"observation {meta.get('observation')!r} (valid: {', '.join(OBSERVATIONS)})"
        )
    if not isinstance(meta.get("view"), dict) or not isinstance(meta.get("world"), dict):
        problems.append("no view or world record")
    if problems:
        raise ConfigError(f"{where}: bad {META_ENTRY}: {'; '.join(problems)}")
    return meta


def _label_of(path: str) -> str:
    """The file's stem as a table label (letters, digits, ``._+-``; at most 64 characters)."""
    stem = _LABEL_CHARS.sub("-", Path(path).stem).strip("-._+") or "policy"
    return stem[:64]


@dataclass(frozen=True)
class Sb3Policy:
    """A trained SB3 policy file as a ``PythonAgent`` (build it with ``load_policy``).

    Attributes:
        path: the policy file (absolute).
        algo: ``ppo`` or ``dqn``.
        observation: ``discrete`` (Table 1 state) or ``box`` ([P̄ dBm, last reward dB]).
        trained_view: the training world's ``view_record`` as JSON text.
        name: the label in tables and figures (default: the file's stem).
    """

    path: str
    algo: str
    observation: str
    trained_view: str
    name: str

    @property
    def label(self) -> str:
        """The label in tables and figures."""
        return self.name

    def navigator(self, view: NavigatorView, rng: np.random.Generator) -> Sb3Navigator:
        """A fresh navigator for one episode (the model is loaded once per process)."""
        diffs = world_differences(self, view)
        if diffs:
            key = (self.path, tuple(diffs))
            if key not in _WARNED:
                _WARNED.add(key)
                warnings.warn(
                    PolicyWorldWarning(
                        f"policy {self.name} flies a world it was not trained in "
                        f"({'; '.join(diffs)}): its results measure how it generalises"
                    ),
                    stacklevel=2,
                )
        model = _model(self.path, self.algo)
        table = _state_headings(self.path, model) if self.observation == "discrete" else None
        return Sb3Navigator(model, self.observation, view, table)


_WARNED: set[tuple[str, tuple[str, ...]]] = set()
_MODELS: dict[tuple[str, int, int], Any] = {}


def _model(path: str, algo: str) -> Any:
    """The SB3 model of ``path``, loaded once per process (again if the file changed)."""
    st = os.stat(path)
    key = (path, st.st_mtime_ns, st.st_size)
    model = _MODELS.get(key)
    if model is None:
        check_sb3_installed(f"policy {path!r}")
        from stable_baselines3 import DQN, PPO

        cls: Any = {"ppo": PPO, "dqn": DQN}[algo]
        model = cls.load(path, device="cpu")
        _MODELS[key] = model
    return model


_HEADINGS: dict[tuple[str, int], tuple[int, ...]] = {}


def _state_headings(path: str, model: Any) -> tuple[int, ...]:
    """``predict(s, deterministic=True)`` for each of the 10 states, asked once per model.

    A deterministic policy on ``Discrete(10)`` is a function of the state alone, so the
    navigator reads its heading here instead of running the network every epoch (each state
    asked on its own, exactly as the per-epoch call would ask it).
    """
    key = (path, id(model))
    table = _HEADINGS.get(key)
    if table is None:
        table = tuple(
            int(np.asarray(model.predict(s, deterministic=True)[0]).reshape(-1)[0])
            for s in range(N_STATES)
        )
        _HEADINGS[key] = table
    return table


def world_differences(policy: Sb3Policy, view: NavigatorView) -> list[str]:
    """What differs between the policy's training world and ``view``'s ([] if nothing)."""
    return _differences(json.loads(policy.trained_view), view_record(view))


def load_policy(path: str) -> Sb3Policy:
    """The navigator of a policy file written by ``rfseek train`` (``--agent sb3:FILE``).

    Reads and checks the file's rfseek entry only (the model loads in the episode loop's
    process); refuses, in one line, a missing file, a bare SB3 model, an unknown format
    version, or a machine without the ``sb3`` extra.
    """
    if not isinstance(path, str | os.PathLike) or not os.fspath(path):
        raise ConfigError(f"a policy must be a file path, e.g. sb3:policy.zip; got {path!r}")
    meta = read_policy_meta(path)
    check_sb3_installed(f"policy {os.fspath(path)!r}")
    full = os.path.abspath(os.fspath(path))
    return Sb3Policy(
        path=full,
        algo=str(meta["algo"]),
        observation=str(meta["observation"]),
        trained_view=json.dumps(meta["view"], sort_keys=True),
        name=_label_of(full),
    )


class Sb3Navigator(Navigator):
    """One episode of a trained policy: the env's observation in, the greedy heading out."""

    def __init__(
        self,
        model: Any,
        observation: str,
        view: NavigatorView,
        state_headings: tuple[int, ...] | None = None,
    ) -> None:
        self._model = model
        self._kind = observation
        self._state_headings = state_headings  # discrete: the policy's heading per state
        self._low, self._high = box_bounds_for_power(view.channel.p_tx_dbm)
        self._obs: int | np.ndarray | None = None

    def observe(self, result: EpochResult, rng: np.random.Generator) -> None:
        """The observation ``RfSeekEnv`` returns after this epoch."""
        if self._kind == "discrete":
            self._obs = int(result.state)
            return
        self._obs = box_observation(result.rss_avg_dbm, result.reward_db, self._low, self._high)

    def choose(self, rng: np.random.Generator) -> int:
        """The policy's deterministic heading for the last observation."""
        if self._obs is None:
            raise ConfigError("choose() before the first observe(): the engine calls observe first")
        if self._state_headings is not None and isinstance(self._obs, int):
            return self._state_headings[self._obs]
        action, _ = self._model.predict(self._obs, deterministic=True)
        return int(np.asarray(action).reshape(-1)[0])
