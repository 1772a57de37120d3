"""The committed network equals a fresh netconvert build; one libsumo session per process, the next one takes TraCI."""

import re
import shutil
import subprocess
from pathlib import Path

import pytest
import sumolib

from hmp.sumo import NetworkError, RoadNetwork, SumoSession

NET_DIR = Path(__file__).resolve().parents[2] / "sumo_net"


def _body(text: str) -> str:
    return re.sub(r"<!--.*?-->", "", text, count=1, flags=re.S)  # the header comment carries a timestamp


def test_committed_network_equals_fresh_build(tmp_path):
    for f in NET_DIR.glob("intersection.*.xml"):
        shutil.copy(f, tmp_path)
    shutil.copy(NET_DIR / "intersection.netccfg", tmp_path)
    (tmp_path / "intersection.net.xml").unlink()
    subprocess.run([sumolib.checkBinary("netconvert"), "-c", "intersection.netccfg"], cwd=tmp_path, check=True,
                   capture_output=True)
    fresh = (tmp_path / "intersection.net.xml").read_text()
    assert _body(fresh) == _body((NET_DIR / "intersection.net.xml").read_text())


def test_missing_network_is_a_clear_error(tmp_path):
    with pytest.raises(NetworkError, match="network file not found"):
        RoadNetwork(tmp_path / "nope.net.xml")
    bad = tmp_path / "bad.net.xml"
    bad.write_text("<net><edge")
    with pytest.raises(NetworkError, match="not a readable SUMO network"):
        RoadNetwork(bad)


def test_unknown_lane_and_connection_are_clear_errors():
    net = RoadNetwork(NET_DIR / "intersection.net.xml")
    with pytest.raises(NetworkError, match="no lane 'X_9'"):
        net.lane_chain(["X_9"])
    with pytest.raises(NetworkError, match="no connection"):
        net.lane_chain(["S2C_0", "C2W_1"])  # the right lane has no left turn


def test_one_libsumo_session_per_process_and_idempotent_lifecycle(make_env, monkeypatch):
    from hmp.sumo import backend

    assert SumoSession._live is None, "a test before this one left a libsumo session open"
    monkeypatch.setattr(backend, "_warned", False)
    env = make_env(presence=0.0)
    env.reset(seed=1)
    assert env.bridge.session.active_backend == "libsumo"
    other = SumoSession(NET_DIR / "intersection.sumocfg")
    with pytest.warns(RuntimeWarning, match="already runs in this process.*TraCI"):
        other.start(0)  # libsumo is taken: TraCI, once warned
    assert other.active_backend == "traci" and SumoSession._live is env.bridge.session
    other.close()
    env.bridge.session.start(2)  # a second start of the same session is a reload, not a crash
    env.reset(seed=3)
    env.close()
    env.close()  # closing twice is fine
    other.start(0)  # the process is free again: libsumo
    assert other.active_backend == "libsumo"
    other.close()
    assert other.active_backend is None and SumoSession._live is None
    with pytest.raises(ValueError, match="sumo_backend 'libtraci'"):
        SumoSession(NET_DIR / "intersection.sumocfg", backend="libtraci")
