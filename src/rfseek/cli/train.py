"""``rfseek train``: a Stable-Baselines3 policy trained in one world, saved with that world."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

from rfseek.envs.sb3 import TrainConfig, train_policy, validate_train
from rfseek.errors import ConfigError
from rfseek.experiments.config import RunConfig
from rfseek.outputs import check_outputs

from . import _options as o
from ._app import app
from ._outputs import ForceOpt

# The world's options: every schema field but the navigator's (the policy is the navigator)
# and the episode count (training counts steps).
WORLD_OPTIONS = tuple(
    opt.path
    for opt in o.EPISODE_OPTIONS
    if not opt.path.startswith("navigator.") and opt.path != "episodes"
)
_TRAIN_FLAGS = {"algo": "--algo", "timesteps": "--timesteps", "n_envs": "--n-envs",
                "observation": "--observation"}  # fmt: skip


def world_record(cfg: RunConfig) -> dict[str, Any]:
    """The world of ``cfg`` (no navigator, no episode count) as JSON data for a policy file;
    ``rfseek.experiments.config.validate_run`` reads it back."""
    return cfg.model_dump(mode="json", exclude={"navigator", "episodes"})


def _help(name: str) -> str:
    """The help text of TrainConfig field ``name``: its rule (bounds) from the one schema."""
    return str(TrainConfig.model_fields[name].description or "")


def _default(name: str) -> Any:
    return TrainConfig.model_fields[name].get_default()


@app.command("train")
@o.episode_options(WORLD_OPTIONS)
def train_command(
    cfg: RunConfig,
    timesteps: Annotated[int, typer.Option("--timesteps", help=_help("timesteps") + ".")],
    algo: Annotated[
        Literal["ppo", "dqn"], typer.Option("--algo", help=_help("algo") + ".")
    ] = _default("algo"),
    n_envs: Annotated[int, typer.Option("--n-envs", help=_help("n_envs") + ".")] = _default(
        "n_envs"
    ),
    observation: Annotated[
        Literal["discrete", "box"], typer.Option("--observation", help=_help("observation") + ".")
    ] = _default("observation"),
    out: Annotated[
        Path, typer.Option("--out", help="Policy file to write (.zip), with its world inside.")
    ] = Path("policy.zip"),
    force: ForceOpt = False,
) -> None:
    """Train a PPO or DQN policy (Stable-Baselines3, sb3 extra) on the native vector env.

    The world is the one of run and fly (map, channel, episode rules, speed, window; --preset
    takes a preset's); --seed seeds the training. The file holds the model and the world it
    was trained in; its statistics come from the engine, truncated episodes censored.

    Example: rfseek train --algo dqn --map toy --timesteps 20000 --out dqn.zip
    """
    train = validate_train(
        {"algo": algo, "timesteps": timesteps, "n_envs": n_envs, "observation": observation},
        names=_TRAIN_FLAGS,
    )
    if out.suffix != ".zip":
        raise ConfigError(
            f"--out {str(out)!r}: a policy file must end in .zip, e.g. --out policy.zip"
        )
    check_outputs([("--out", out)], force=force)
    spec = cfg.build_spec()
    console = Console(soft_wrap=True)  # paths and the summary on one line each
    world = (
        f"{cfg.map.name} · v = {cfg.speed_mps:g} m/s · T_S = {cfg.window_s:g} s · "
        f"{train.observation} observation"
    )
    with Progress(
        "[progress.description]{task.description}",
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        "{task.fields[status]}",
        console=console,
        transient=True,
    ) as bar:
        task = bar.add_task(f"{train.algo} on {cfg.map.name}", total=train.timesteps, status="")

        def report(steps: int, episodes: int, success_rate: float | None) -> None:
            rate = "" if success_rate is None else f", {success_rate:.0%} success (last 100)"
            bar.update(task, completed=min(steps, train.timesteps),
                       status=f"{episodes} episodes{rate}")  # fmt: skip

        result = train_policy(
            spec, train, out, seed=cfg.seed, world=world_record(cfg), progress=report
        )
    rate = "" if result.success_rate is None else (
        f", {result.success_rate:.0%} success over the last {min(result.episodes, 100)}, "
        "exploring; judge the policy by flying it"
    )  # fmt: skip
    console.print(
        f"{train.algo.upper()} trained {result.timesteps} steps on {world} in "
        f"{result.wall_s:.1f} s ({result.episodes} episodes{rate})"
    )
    console.print(f"wrote {out}")
