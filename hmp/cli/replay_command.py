"""The ``hmp replay`` command (registered in :mod:`hmp.cli`). It imports neither torch nor libsumo: the
episode file holds everything, :mod:`hmp.replay` plays it through TraCI (imported when it plays)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from hmp.replay.episode import EpisodeFileError, EpisodeRecord
from hmp.replay.fcd import write_fcd
from hmp.replay.player import ReplayError, replay

from .errors import fail


def replay_command(
        file: Path = typer.Argument(..., help="Episode file (.npz) written by hmp's recorder."),
        delay: float = typer.Option(0.0, "--delay", min=0.0, help="Milliseconds per frame (0: as fast as sumo-gui draws)."),
        follow: bool = typer.Option(False, "--follow", help="Camera follows the host (gui.trackVehicle)."),
        zoom: Optional[float] = typer.Option(None, "--zoom", min=1.0,
                                             help="sumo-gui zoom in percent (default: 1000 with --follow, else fit all vehicles)."),
        start: int = typer.Option(0, "--start", min=0, help="First frame (0 = after reset, k = after step k)."),
        end: Optional[int] = typer.Option(None, "--end", min=0, help="Last frame, inclusive (default: the last)."),
        screenshot: Optional[Path] = typer.Option(None, "--screenshot", file_okay=False,
                                                  help="Write one PNG per frame to DIR, headless under Xvfb if no DISPLAY."),
        gif: Optional[Path] = typer.Option(None, "--gif", dir_okay=False, help="Also assemble the frames into this GIF."),
        window: str = typer.Option("1280x960", "--window", help="sumo-gui window size WIDTHxHEIGHT (pixels)."),
        sumocfg: Optional[Path] = typer.Option(None, "--sumocfg", help="SUMO configuration to use instead of the recorded one."),
        fcd: Optional[Path] = typer.Option(None, "--fcd", dir_okay=False,
                                           help="Only export the episode as SUMO FCD XML to this file (no sumo-gui)."),
):
    """Play a recorded episode back in sumo-gui (through TraCI; no model, no torch).

    Every vehicle is placed each frame exactly where it was recorded. The host is red, or coloured by the motion primitive in use for hierarchical methods (legend printed here); a label beside the host shows the MP, time and speed. With --screenshot DIR the frames are rendered headless (xvfb-run) as PNGs.
    """
    try:
        w, h = (int(v) for v in window.lower().split("x"))
        if w < 100 or h < 100:
            raise ValueError
    except ValueError:
        fail(f"--window {window!r}: expected WIDTHxHEIGHT, e.g. 1280x960 (at least 100x100)")
    try:
        rec = EpisodeRecord.load(file)
    except EpisodeFileError as exc:
        fail(str(exc))
    outcome = rec.outcome()
    typer.echo(f"{file}: {rec.method or 'unnamed method'}, seed {rec.seed}, {rec.n_steps} steps, {outcome}, "
               f"vehicles {', '.join(rec.vehicle_ids)}")
    if fcd is not None:
        try:
            write_fcd(rec, fcd)
        except OSError as exc:
            fail(f"{fcd}: cannot write FCD XML ({exc.strerror or exc})")
        typer.echo(f"FCD XML written to {fcd}")
        return
    try:
        res = replay(rec, episode_path=file, delay_ms=delay, follow=follow, zoom=zoom, start=start, end=end,
                     screenshot_dir=screenshot, gif=gif, window=(w, h), sumocfg=sumocfg,
                     log=lambda msg: typer.echo(msg))
    except ReplayError as exc:
        fail(str(exc))
    except OSError as exc:
        fail(f"replay failed: {exc}")
    typer.echo(f"replayed frames {res.frames[0]}..{res.frames[-1]}"
               + (f"; {len(res.screenshots)} PNG frames in {screenshot}" if screenshot is not None else "")
               + (f"; GIF {res.gif}" if res.gif is not None else ""))
