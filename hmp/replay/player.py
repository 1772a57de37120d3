"""Play a recorded episode back in sumo-gui, through TraCI (DESIGN §7). No model, no torch, no libsumo.

sumo-gui is started on the episode's ``.sumocfg`` (network + buildings). Every recorded vehicle is added
once (a route on any edge; speed mode 0, lane-change mode 0, the recorded length and width: 4.5 m x 1.8 m),
and at every frame placed with ``vehicle.moveToXY(vid, "", -1, front_x, front_y, angle_deg, keepRoute=2)``:
exactly the pose the bridge sent to SUMO while the episode ran. After each ``simulationStep`` the player
reads every vehicle's position back (:attr:`ReplayResult.positions`), which the tests compare with the
recording.

What is shown
    * colours: the host is red (``HOST_COLOR``) for a non-hierarchical method; for a hierarchical one its
      colour says which motion primitive (MP) is in use (``MP_COLORS``, cycled by MP index; the legend is
      printed to the terminal when the replay starts). Each subtask vehicle keeps its env colour
      (``SUBTASK_COLORS`` by the subtask's order in the scenario: lane_change blue, left_turn cyan,
      u_turn purple); SUMO's own background traffic (role ``background``) is grey (``BACKGROUND_COLOR``).
      The terminal legend names each subtask vehicle and counts the background ones.
    * a head-up text label near the view's top-left corner (a POI whose *type* text sumo-gui draws, with
      the ``hmp-replay`` view scheme written to a temporary ``--gui-settings-file``):
      ``MP <id> | t <s> | <host speed> m/s`` (``<method> | t <s> | <v> m/s`` for flat methods); every
      vehicle shows its id. Frame k (k >= 1) shows the MP that chose step k's action, the step that led
      to it; frame 0 shows the first step's MP.
    * the camera: by default the bounding box of all vehicles over the replayed frames (plus a margin);
      ``follow=True`` tracks the host (``gui.trackVehicle``) at ``zoom`` (sumo-gui percent).

Frames: ``start``..``end`` inclusive; frame 0 is the state after ``reset``, frame k the state after step k.

Screenshots (``screenshot_dir``): ``traci.gui.screenshot`` per frame, ``frame_<k:05d>.png``. sumo-gui
writes a requested screenshot at the next simulation step, so the player requests frame k's picture after
placing frame k, steps, and steps once more after the last frame. Without a ``DISPLAY`` sumo-gui runs under
``xvfb-run -a`` (only the sumo-gui process, with a 24-bit screen larger than the window).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from .episode import POSE_FIELDS, EpisodeRecord

VIEW = "View #0"
SCHEME = "hmp-replay"
HOST_COLOR = (220, 30, 30, 255)  # as hmp.env.intersection.HOST_COLOR
SUBTASK_COLORS = [(30, 100, 255, 255), (0, 180, 220, 255), (130, 60, 230, 255), (40, 160, 90, 255)]  # as hmp.env
BACKGROUND_COLOR = (150, 150, 150, 255)  # as hmp.sumo.background_traffic (which imports libsumo, so not imported here)
BACKGROUND_ROLE = "background"
MP_COLORS = [("red", (220, 30, 30, 255)), ("orange", (255, 140, 0, 255)), ("yellow", (240, 220, 0, 255)),
             ("magenta", (230, 0, 200, 255)), ("white", (250, 250, 250, 255)), ("brown", (140, 80, 30, 255)),
             ("pink", (255, 150, 190, 255)), ("lime", (150, 230, 40, 255))]
LABEL_POI = "hmp_label"

_FX, _FY, _ANG, _V = (POSE_FIELDS.index(k) for k in ("front_x_m", "front_y_m", "angle_deg", "v_mps"))

_SETTINGS = """<viewsettings>
    <scheme name="{scheme}">
        <vehicles vehicleQuality="2" minVehicleSize="0.00" vehicleExaggeration="1.00" vehicleName_show="1"
                  vehicleName_size="{name_size}" vehicleName_color="0,0,0" vehicleName_bgColor="255,255,255,170"
                  vehicleName_constantSize="1"/>
        <pois poi_minSize="0.00" poi_exaggeration="0.00" poiType_show="1" poiType_size="{label_size}"
              poiType_color="0,0,0" poiType_bgColor="255,255,255,220" poiType_constantSize="1"/>
    </scheme>
    <delay value="0"/>
</viewsettings>
"""


class ReplayError(RuntimeError):
    """The replay cannot run (no sumo-gui, no display and no Xvfb, bad frame range, ...): one line."""


@dataclass
class ReplayResult:
    frames: list[int]  # the recorded frame indices that were played
    positions: dict[str, np.ndarray]  # vid -> (len(frames), 2): traci vehicle.getPosition after each step
    angles: dict[str, np.ndarray]  # vid -> (len(frames),): traci vehicle.getAngle (degrees)
    sizes: dict[str, tuple[float, float]] = field(default_factory=dict)  # vid -> SUMO (length, width) in m
    screenshots: list[Path] = field(default_factory=list)
    gif: Path | None = None
    warnings: list[str] = field(default_factory=list)


def find_sumo_gui(binary: str | None = None) -> str:
    """The sumo-gui executable (``binary``, else ``sumolib.checkBinary('sumo-gui')``), or ReplayError."""
    if binary is None:
        import sumolib

        binary = sumolib.checkBinary("sumo-gui")
    path = binary if os.sep in binary else (shutil.which(binary) or binary)
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        raise ReplayError(f"sumo-gui not found ({binary}); install eclipse-sumo (pip) or set SUMO_HOME")
    return path


def display_prefix(headless: bool, window: tuple[int, int], xvfb_run: str | None = None) -> list[str]:
    """The command prefix that gives sumo-gui a display: nothing when ``DISPLAY`` is set, else
    ``xvfb-run -a`` (headless screenshots only); ReplayError when neither is possible."""
    if os.environ.get("DISPLAY"):
        return []
    if not headless:
        raise ReplayError("no DISPLAY for sumo-gui; use --screenshot DIR to render frames headless under Xvfb")
    xvfb = xvfb_run or shutil.which("xvfb-run")
    if not xvfb or not os.path.isfile(xvfb):
        raise ReplayError("no DISPLAY and no xvfb-run: install Xvfb (apt-get install xvfb; `make setup` does it) "
                          "or run with a DISPLAY")
    w, h = window
    return [xvfb, "-a", "-s", f"-screen 0 {w + 200}x{h + 200}x24"]


def mp_legend(record: EpisodeRecord) -> list[tuple[str, str, tuple[int, int, int, int]]]:
    """``(mp id, colour name, rgba)`` for every MP the episode uses, in order of first use."""
    out, seen = [], set()
    for m in record.mp.tolist():
        if m in (-1, "") or m in seen:
            continue
        seen.add(m)
        out.append((str(m), *_mp_color(m, record)))
    return out


def host_legend(record: EpisodeRecord) -> str:
    """The terminal legend of a hierarchical episode's host colours: each MP it uses and, where some steps
    had none (``mp = -1``: the fallback drives), the fallback's colour too."""
    parts = [f"MP {m} {name}" for m, name, _ in mp_legend(record)]
    fallback = [k for k, m in enumerate(record.mp.tolist()) if m in (-1, "")]
    if fallback:
        parts.append(f"fallback (mp = -1, no MP in use) {_mp_color(-1, record)[0]}, {len(fallback)} of "
                     f"{record.n_steps} steps")
    return "host colour = motion primitive in use: " + ", ".join(parts)


def _mp_color(m, record: EpisodeRecord) -> tuple[str, tuple[int, int, int, int]]:
    if m in (-1, ""):
        return "red", HOST_COLOR
    if isinstance(m, (int, np.integer)):
        idx = int(m)
    else:  # string ids: colour by order of first use
        order = list(dict.fromkeys(x for x in record.mp.tolist() if x != ""))
        idx = order.index(m)
    return MP_COLORS[idx % len(MP_COLORS)]


def _vehicle_color(role: str, record: EpisodeRecord) -> tuple[int, int, int, int]:
    if role == "host":
        return HOST_COLOR
    if role == BACKGROUND_ROLE:
        return BACKGROUND_COLOR
    names = list((record.episode_spec or {}).get("subtasks", {}))
    if role in names:
        return SUBTASK_COLORS[names.index(role) % len(SUBTASK_COLORS)]
    others = [r for r in dict.fromkeys(record.vehicle_roles) if r not in ("host", BACKGROUND_ROLE)]
    return SUBTASK_COLORS[others.index(role) % len(SUBTASK_COLORS)]


def frame_range(record: EpisodeRecord, start: int = 0, end: int | None = None) -> list[int]:
    last = record.n_frames - 1
    end = last if end is None else end
    if start < 0 or start > last:
        raise ReplayError(f"--start {start} is outside the episode's frames 0..{last}")
    if end < start:
        raise ReplayError(f"--end {end} is before --start {start}")
    return list(range(start, min(end, last) + 1))


def replay(record: EpisodeRecord, *, episode_path: str | os.PathLike | None = None, delay_ms: float = 0.0,
           follow: bool = False, zoom: float | None = None, start: int = 0, end: int | None = None,
           screenshot_dir: str | os.PathLike | None = None, gif: str | os.PathLike | None = None,
           window: tuple[int, int] = (1280, 960), sumocfg: str | os.PathLike | None = None,
           gui_binary: str | None = None, log: Callable[[str], None] | None = None) -> ReplayResult:
    """Play ``record`` in sumo-gui; returns what SUMO reported (positions read back after each step)."""
    import traci
    from sumolib.miscutils import getFreeSocketPort

    log = log or (lambda msg: None)
    frames = frame_range(record, start, end)
    gui = find_sumo_gui(gui_binary)
    headless = screenshot_dir is not None or gif is not None
    prefix = display_prefix(headless, window)
    cfg = Path(sumocfg) if sumocfg else record.resolve(record.sumocfg, episode_path)
    if not cfg.is_file():
        raise ReplayError(f"SUMO configuration {cfg} not found (recorded as {record.sumocfg}); pass --sumocfg")
    warnings = []
    if (w := record.check_network()) is not None:
        warnings.append(w)
        log(f"warning: {w}")
    shot_dir = None
    if headless:
        shot_dir = Path(screenshot_dir) if screenshot_dir is not None else Path(tempfile.mkdtemp(prefix="hmp-frames-"))
        shot_dir.mkdir(parents=True, exist_ok=True)

    if record.hierarchical:
        log(host_legend(record))
    else:
        log(f"host red ({record.method or 'flat method'}: no motion primitives)")
    log_legend(record, log)

    tmp = tempfile.TemporaryDirectory(prefix="hmp-replay-")
    settings = Path(tmp.name) / "view.xml"
    settings.write_text(_SETTINGS.format(scheme=SCHEME, name_size=60 if follow else 50, label_size=70))
    port = getFreeSocketPort()
    cmd = [*prefix, gui, "-c", str(cfg), "--start", "--quit-on-end", "--no-step-log", "--no-warnings",
           "--step-length", repr(record.step_length_s), "--window-size", f"{window[0]},{window[1]}",
           "--gui-settings-file", str(settings), "--delay", "0", "--remote-port", str(port)]
    errlog = open(Path(tmp.name) / "sumo-gui.log", "w+b")
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=errlog, start_new_session=True)
    try:
        conn = _connect(traci, port, proc, errlog)
        result = _play_then_close(traci, conn, record, frames, delay_ms, follow, zoom, shot_dir)
        result.warnings = warnings
        if gif is not None and result.screenshots:
            result.gif = write_gif(result.screenshots, gif, delay_ms or 1000.0 * record.step_length_s)
        if screenshot_dir is None:
            result.screenshots = []
        return result
    finally:
        _stop_gui(proc, errlog, tmp, shot_dir if screenshot_dir is None else None)


def _play_then_close(traci, conn, record: EpisodeRecord, frames: list[int], delay_ms: float, follow: bool,
                     zoom: float | None, shot_dir: Path | None) -> ReplayResult:
    """:func:`_play` on the connection, closed after it; sumo-gui closing mid-replay is a ReplayError."""
    try:
        return _play(conn, record, frames, delay_ms, follow, zoom, shot_dir)
    except traci.FatalTraCIError as exc:
        raise ReplayError(f"sumo-gui closed during the replay ({exc})") from None
    finally:
        try:
            conn.close()
        except Exception:  # already gone
            pass


def _stop_gui(proc: subprocess.Popen, errlog, tmp: tempfile.TemporaryDirectory, temp_shots: Path | None) -> None:
    """Wait for sumo-gui to quit (end its process group if it does not), then remove the replay's temporary
    files: its settings and log, and ``temp_shots``, the screenshots taken only for a GIF."""
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:  # sumo-gui (and xvfb-run's Xvfb) did not quit: end its group
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    errlog.close()
    tmp.cleanup()
    if temp_shots is not None:
        shutil.rmtree(temp_shots, ignore_errors=True)


def _connect(traci, port: int, proc: subprocess.Popen, errlog, timeout_s: float = 60.0):
    """Connect to sumo-gui's TraCI port, quietly (traci.init prints every retry); ReplayError if it died."""
    t_end = time.monotonic() + timeout_s
    why = "timed out waiting for its TraCI port"
    while time.monotonic() < t_end:
        if proc.poll() is not None:
            why = f"exit code {proc.returncode}"
            break
        try:
            return traci.connect(port, numRetries=0, proc=proc)
        except (traci.FatalTraCIError, traci.TraCIException, OSError):
            time.sleep(0.1)
    errlog.seek(0)
    lines = [ln for ln in errlog.read().decode(errors="replace").splitlines()
             if ln.strip() and "Fontconfig" not in ln and "Retrying" not in ln]
    raise ReplayError(f"sumo-gui did not start ({why})" + (f": {lines[-1].strip()}" if lines else ""))


def _play(conn, record: EpisodeRecord, frames: list[int], delay_ms: float, follow: bool, zoom: float | None,
          shot_dir: Path | None) -> ReplayResult:
    """Put the vehicles in, set the camera, then play ``frames`` on the TraCI connection ``conn``."""
    scene = _Scene(conn, record)
    conn.gui.setSchema(VIEW, SCHEME)
    conn.poi.add(LABEL_POI, 0.0, 0.0, (0, 0, 0, 0), poiType="", layer=200, width=0.01, height=0.01)
    # prelude: put every vehicle at the first frame so that it exists before the camera is set
    scene.place(frames[0])
    conn.simulationStep()
    _set_camera(conn, scene, frames, follow, zoom)
    return _play_frames(conn, scene, frames, delay_ms, shot_dir)


class _Scene:
    """The recorded vehicles in sumo-gui: each added when its frames begin and removed when they end, placed
    at every frame's recorded pose; the host in its MP's colour, with the head-up label."""

    def __init__(self, conn, record: EpisodeRecord) -> None:
        edges = [e for e in conn.edge.getIDList() if not e.startswith(":")]
        if not edges:
            raise ReplayError("the network has no edges to put the replayed vehicles on")
        conn.route.add("hmp_replay_route", [edges[0]])
        self.conn, self.record = conn, record
        self.poses, self.vids, self.roles = record.poses, record.vehicle_ids, record.vehicle_roles
        self.in_sim: set[str] = set()
        self.host_j = self.roles.index("host") if "host" in self.roles else None
        self.host_color = None

    def add(self, j: int) -> None:
        conn, vid = self.conn, self.vids[j]
        conn.vehicle.add(vid, "hmp_replay_route", typeID="DEFAULT_VEHTYPE", departSpeed="0")
        conn.vehicle.setLength(vid, float(self.record.vehicle_length_m))
        conn.vehicle.setWidth(vid, float(self.record.vehicle_width_m))
        conn.vehicle.setMinGap(vid, 0.0)
        conn.vehicle.setSpeedMode(vid, 0)
        conn.vehicle.setLaneChangeMode(vid, 0)
        conn.vehicle.setColor(vid, _vehicle_color(self.roles[j], self.record))
        self.in_sim.add(vid)

    def place(self, k: int) -> None:
        """Every vehicle at frame ``k``'s pose (``moveToXY``, as the bridge sent it); the host's colour and label."""
        view_box = self.conn.gui.getBoundary(VIEW)
        for j, vid in enumerate(self.vids):
            p = self.poses[k, j]
            if np.isnan(p[_FX]):
                if vid in self.in_sim:
                    self.conn.vehicle.remove(vid)
                    self.in_sim.discard(vid)
                continue
            if vid not in self.in_sim:
                self.add(j)
            self.conn.vehicle.moveToXY(vid, "", -1, float(p[_FX]), float(p[_FY]), float(p[_ANG]), keepRoute=2)
        if self.host_j is not None and not np.isnan(self.poses[k, self.host_j, _FX]):
            self._show_host(k, view_box)

    def _show_host(self, k: int, view_box) -> None:
        """The host's colour for the MP that chose step k's action, and the label ``MP <id> | t | speed``."""
        conn, record = self.conn, self.record
        m = record.mp[min(max(k - 1, 0), record.n_steps - 1)] if record.n_steps else -1
        color = _mp_color(m.item() if hasattr(m, "item") else m, record)[1]
        if color != self.host_color:
            conn.vehicle.setColor(self.vids[self.host_j], color)
            self.host_color = color
        what = f"MP {m}" if record.hierarchical and m not in (-1, "") else (record.method or "episode")
        speed = self.poses[k, self.host_j, _V]
        conn.poi.setType(LABEL_POI, f"{what} | t {k * record.step_length_s:.1f} s | {speed:.1f} m/s")
        (x0, y0), (x1, y1) = view_box  # a head-up label near the view's top-left corner (text is centred)
        conn.poi.setPosition(LABEL_POI, x0 + 0.2 * (x1 - x0), y1 - 0.05 * (y1 - y0))


def _set_camera(conn, scene: _Scene, frames: list[int], follow: bool, zoom: float | None) -> None:
    """Track the host at ``zoom`` (``follow``), else show the box around every vehicle over ``frames``."""
    if follow and scene.host_j is not None and scene.vids[scene.host_j] in scene.in_sim:
        conn.gui.trackVehicle(VIEW, scene.vids[scene.host_j])
        conn.gui.setZoom(VIEW, zoom if zoom is not None else 1000.0)
    else:
        conn.gui.setBoundary(VIEW, *_view_box(scene.record, frames))
        if zoom is not None:
            conn.gui.setZoom(VIEW, zoom)


def _play_frames(conn, scene: _Scene, frames: list[int], delay_ms: float, shot_dir: Path | None) -> ReplayResult:
    """Place and step each frame (a screenshot requested per frame into ``shot_dir``), reading every vehicle's
    position and angle back after the step."""
    n = len(frames)
    positions = {vid: np.full((n, 2), np.nan) for vid in scene.vids}
    angles = {vid: np.full(n, np.nan) for vid in scene.vids}
    shots: list[Path] = []
    for i, k in enumerate(frames):
        t0 = time.perf_counter()
        scene.place(k)
        if shot_dir is not None:
            shot = shot_dir / f"frame_{k:05d}.png"
            conn.gui.screenshot(VIEW, str(shot))
            shots.append(shot)
        conn.simulationStep()
        for vid in scene.in_sim:
            positions[vid][i] = conn.vehicle.getPosition(vid)
            angles[vid][i] = conn.vehicle.getAngle(vid)
        if delay_ms > 0:
            time.sleep(max(0.0, delay_ms / 1000.0 - (time.perf_counter() - t0)))
    sizes = {vid: (conn.vehicle.getLength(vid), conn.vehicle.getWidth(vid)) for vid in scene.in_sim}
    if shot_dir is not None:
        conn.simulationStep()  # the last requested screenshot is written at this step
        _wait_for(shots)
    return ReplayResult(frames=frames, positions=positions, angles=angles, sizes=sizes, screenshots=shots)


def _view_box(record: EpisodeRecord, frames: list[int], margin_m: float = 12.0, min_size_m: float = 50.0):
    xy = record.poses[frames][:, :, [_FX, _FY]].reshape(-1, 2)
    xy = xy[~np.isnan(xy).any(1)]
    if len(xy) == 0:
        return (-min_size_m / 2, -min_size_m / 2, min_size_m / 2, min_size_m / 2)
    (x0, y0), (x1, y1) = xy.min(0) - margin_m, xy.max(0) + margin_m
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    hw, hh = max(x1 - x0, min_size_m) / 2, max(y1 - y0, min_size_m) / 2
    return (float(cx - hw), float(cy - hh), float(cx + hw), float(cy + hh))


def _wait_for(paths: list[Path], timeout_s: float = 5.0) -> None:
    """sumo-gui writes screenshots from its own thread: wait until the last one is on disk."""
    if not paths:
        return
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        if paths[-1].is_file() and paths[-1].stat().st_size > 0:
            return
        time.sleep(0.02)


def write_gif(frames: list[Path], out: str | os.PathLike, frame_ms: float) -> Path:
    """Assemble PNG frames into an animated GIF (imageio)."""
    try:
        import imageio.v2 as imageio
    except ImportError:
        raise ReplayError("--gif needs imageio (pip install 'hmp[media]')") from None
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    images = [imageio.imread(p) for p in frames if p.is_file()]
    if not images:
        raise ReplayError("no frames were rendered, so no GIF was written")
    imageio.mimsave(out, images, duration=frame_ms / 1000.0, loop=0)
    return out


def replay_positions(record: EpisodeRecord, **kwargs) -> dict[str, np.ndarray]:
    """Replay headless and return every vehicle's SUMO position read back after each replayed frame."""
    kwargs.setdefault("screenshot_dir", None)
    if kwargs["screenshot_dir"] is None and not os.environ.get("DISPLAY"):
        with tempfile.TemporaryDirectory(prefix="hmp-frames-") as d:
            kwargs["screenshot_dir"] = d
            return replay(record, **kwargs).positions
    return replay(record, **kwargs).positions


def log_legend(record: EpisodeRecord, log: Callable[[str], None]) -> None:
    """The other vehicles' colours: each subtask vehicle by name, the background vehicles counted."""
    names = [f"{vid} {_color_name(_vehicle_color(role, record))}" for vid, role in
             zip(record.vehicle_ids, record.vehicle_roles) if role not in ("host", BACKGROUND_ROLE)]
    if names:
        log("other vehicles: " + ", ".join(names))
    n_bg = record.vehicle_roles.count(BACKGROUND_ROLE)
    if n_bg:
        density = (record.episode_spec or {}).get("background", "")
        log(f"background traffic{f' ({density})' if density else ''}: {n_bg} SUMO-driven vehicle(s), grey")


def _color_name(rgba) -> str:
    names = {HOST_COLOR: "red", SUBTASK_COLORS[0]: "blue", SUBTASK_COLORS[1]: "cyan", SUBTASK_COLORS[2]: "purple",
             SUBTASK_COLORS[3]: "green", BACKGROUND_COLOR: "grey"}
    return names.get(tuple(rgba), "rgb" + str(tuple(rgba[:3])))


__all__ = ["BACKGROUND_COLOR", "HOST_COLOR", "MP_COLORS", "ReplayError", "ReplayResult", "SUBTASK_COLORS",
           "display_prefix", "find_sumo_gui", "frame_range", "host_legend", "log_legend", "mp_legend", "replay", "replay_positions", "write_gif"]
