"""``hmp replay``: bad input gives one clear line and exit code 2 (no traceback), and writes nothing."""

from __future__ import annotations

import numpy as np
from typer.testing import CliRunner

from hmp.cli import app

from cli_helpers import one_error_line as _one_error_line
from replay_helpers import needs_gui

runner = CliRunner()


def test_missing_file(tmp_path):
    r = runner.invoke(app, ["replay", str(tmp_path / "nope.npz")])
    _one_error_line(r, "nope.npz", "not found")


def test_corrupt_file(tmp_path, episode_file):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(episode_file.read_bytes()[:1000])
    _one_error_line(runner.invoke(app, ["replay", str(bad), "--screenshot", str(tmp_path / "f")]), "bad.npz",
                    "episode file")
    text = tmp_path / "text.npz"
    text.write_text("hello\n")
    _one_error_line(runner.invoke(app, ["replay", str(text)]), "not an hmp episode file")


def test_no_sumo_gui_binary(monkeypatch, episode_file, tmp_path):
    import sumolib

    monkeypatch.setattr(sumolib, "checkBinary", lambda name, *a, **k: str(tmp_path / "no" / name))
    r = runner.invoke(app, ["replay", str(episode_file), "--screenshot", str(tmp_path / "f")])
    _one_error_line(r, "sumo-gui not found")
    assert not (tmp_path / "f").exists()


def test_no_xvfb_and_no_display(monkeypatch, episode_file, tmp_path):
    import shutil

    real_which = shutil.which
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.setattr(shutil, "which", lambda name, *a, **k: None if name == "xvfb-run" else real_which(name, *a, **k))
    r = runner.invoke(app, ["replay", str(episode_file), "--screenshot", str(tmp_path / "f")])
    _one_error_line(r, "xvfb-run", "install")
    assert not (tmp_path / "f").exists()
    r = runner.invoke(app, ["replay", str(episode_file)])  # interactive replay without any display
    _one_error_line(r, "no DISPLAY", "--screenshot")


def test_bad_options(episode_file, tmp_path):
    _one_error_line(runner.invoke(app, ["replay", str(episode_file), "--start", "999", "--screenshot", str(tmp_path)]),
                    "--start 999")
    _one_error_line(runner.invoke(app, ["replay", str(episode_file), "--window", "big"]), "--window")


def test_fcd_export_command(episode_file, tmp_path, recorded):
    import sumolib

    out = tmp_path / "ep.fcd.xml"
    r = runner.invoke(app, ["replay", str(episode_file), "--fcd", str(out)])
    assert r.exit_code == 0, r.output
    last = list(sumolib.output.parse(str(out), "timestep"))[-1]
    host = [v for v in last.vehicle if v.id == "host"][0]
    assert np.allclose([float(host.x), float(host.y)], recorded.front_xy("host")[-1], atol=1e-3)


@needs_gui
def test_screenshot_command(episode_file, tmp_path):
    shots = tmp_path / "shots"
    r = runner.invoke(app, ["replay", str(episode_file), "--screenshot", str(shots), "--start", "10", "--end", "12",
                            "--follow", "--delay", "1"])
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in shots.iterdir()) == ["frame_00010.png", "frame_00011.png", "frame_00012.png"]
    assert "host colour = motion primitive in use: MP 0 red" in r.output
