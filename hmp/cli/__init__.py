"""The ``hmp`` command line (Typer). Every command has ``--help``; errors are one line and a non-zero exit.

``app`` (the console script ``hmp = "hmp.cli:app"``; also ``python -m hmp.cli``) is assembled here from
the command modules of this package, the top of the layers (DESIGN §1): nothing below imports it.

* :mod:`hmp.cli.experiment_commands` -- ``train``, ``test``, ``eval``, ``reproduce``, ``table``, ``figures``
* :mod:`hmp.cli.mps_commands`        -- ``mps list|show``
* :mod:`hmp.cli.artefact_commands`   -- ``policy export|verify``, ``robustness``
* :mod:`hmp.cli.replay_command`      -- ``replay`` (no torch, no libsumo)
* :mod:`hmp.cli.bench_commands`      -- ``bench env|learn|stage0|calibrate|membership|soak``
* :mod:`hmp.cli.errors`              -- the one-line error and exit code 2 every command uses

Every command module is imported when ``hmp`` starts, so each keeps ``hmp --help`` light: the packages
that load torch (``hmp.baselines``, ``hmp.hrl``, the learner benchmarks), libsumo (``hmp.env``,
``hmp.sumo``) or pandas and matplotlib (``hmp.analysis``) are imported inside the command that needs
them; everything else is imported at the top.
"""

from __future__ import annotations

from typing import Optional

import typer

from .artefact_commands import policy_app, robustness
from .bench_commands import bench_app
from .errors import fail, user_errors
from .experiment_commands import evaluate, figures, reproduce, table, test, train
from .mps_commands import mps_app
from .replay_command import replay_command

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Motion-primitive hierarchical RL at a SUMO intersection (He et al., ITSC 2022).")
app.add_typer(bench_app, name="bench")


@app.command()
def demo(episodes: int = typer.Option(3, min=1, help="Episodes to run."),
         seed: int = typer.Option(0, help="Seed of the first episode."),
         scenario: Optional[str] = typer.Option(None, help="Scenario YAML (default: the paper's intersection).")):
    """Drive a traffic-blind host that holds 5 m/s through the test stage and print each outcome."""
    try:
        from hmp.env import IntersectionEnv

        env = IntersectionEnv(scenario=scenario, presence=0.5)
    except user_errors() as exc:
        fail(str(exc))
    for ep in range(episodes):
        obs, info = env.reset(seed=seed + ep)
        ret = 0.0
        while True:
            v = float(obs[3])
            obs, r, term, trunc, info = env.step([min(1.0, max(-1.0, (5.0 - v) / 0.5))])
            ret += r
            if term or trunc:
                break
        present = [n for n in env.subtask_names if info[f"subtask_{n}_present"]]
        moved = [n for n in env.subtask_names if info[f"subtask_{n}_moved"]]
        outcome = "goal" if info["goal"] else (f"collision ({info['collision_kind']} {info['collided_with']})".strip()
                                               if info["collision"] else "time-out")
        typer.echo(f"episode {ep} seed {seed + ep}: {outcome:<32} return {ret:8.1f}  steps {info['step']:4d}  "
                   f"present {present or '-'} moving {moved or '-'}")
    env.close()


app.command()(train)
app.command()(test)
app.command("eval")(evaluate)
app.command()(reproduce)
app.command()(table)
app.command()(figures)
app.add_typer(mps_app, name="mps")
app.add_typer(policy_app, name="policy")
app.command()(robustness)
app.command("replay")(replay_command)


def main() -> None:  # pragma: no cover - console entry point
    app()
