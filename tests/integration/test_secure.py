"""A secured bus on the loopback: mutual TLS and the router's access control, through `up`."""

import json
import os
import shutil
import subprocess
import sys
import threading

import numpy as np
import pytest
import zenoh

from roboinfant.messages import msgs, topics
from roboinfant.runtime import bus, security
from tests.integration.harness import Collector, Up, health_of

CLI = [sys.executable, "-m", "roboinfant.cli"]
FRAMES = 200
DATA = ["camera/frame", "tracker/flow", "behavior/babble", "arbiter/action", "motor/wheels",
        "sim/truth"]
ACL_LOG = "zenoh::net::routing::interceptor::access_control=trace"


@pytest.fixture(scope="module")
def certs(tmp_path_factory):
    d = str(tmp_path_factory.mktemp("certs"))
    r = subprocess.run(CLI + ["certs", d], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert sorted(os.listdir(d))[:4] == ["arbiter-key.pem", "arbiter.pem", "ca-key.pem",
                                         "ca.pem"]
    again = subprocess.run(CLI + ["certs", d], capture_output=True, text=True, timeout=60)
    assert again.returncode == 1 and "already holds a CA" in again.stderr
    return d


def test_babyhood_over_tls_records_what_the_plain_bus_records(certs, tmp_path):
    plain, secured = str(tmp_path / "plain.mcap"), str(tmp_path / "tls.mcap")
    with Up("--record", plain, "--frames", str(FRAMES), "--seed", "5") as up:
        assert up.proc.wait(timeout=180) == 0
    with Up("--record", secured, "--frames", str(FRAMES), "--seed", "5", certs=certs) as up:
        assert up.proc.wait(timeout=180) == 0
        assert any("router listening on tls/" in line for line in up.lines)
    d = subprocess.run(CLI + ["diff", plain, secured, "--streams", *DATA], capture_output=True,
                       text=True, timeout=120)
    assert d.returncode == 0, d.stdout + d.stderr


def test_no_certificate_no_bus_and_the_wrong_identity_cannot_drive(certs, monkeypatch,
                                                                    tmp_path):
    monkeypatch.setenv("RUST_LOG", ACL_LOG)  # the router's log shows what it denied
    with Up("--clock", "realtime", "--duration", "120", certs=certs) as up:
        ep = up.endpoint
        conf = zenoh.Config()  # trusts the robot's CA, shows no certificate of its own
        for path, value in (("mode", "client"), ("connect/endpoints", [ep]),
                            ("transport/link/tls/root_ca_certificate",
                             os.path.join(certs, "ca.pem"))):
            conf.insert_json5(path, json.dumps(value))
        with pytest.raises(zenoh.ZError):  # mutual TLS: the router refuses the handshake
            zenoh.open(conf)
        other = str(tmp_path / "other")  # a certificate of another CA
        security.make_certs(other)
        shutil.copy(os.path.join(certs, "ca.pem"), os.path.join(other, "ca.pem"))
        with pytest.raises(ConnectionError):
            bus.open_session(bus.BusConfig(connect=(ep,), certs=other, identity="motor"))
        with pytest.raises(ConnectionError):  # plain TCP to a TLS port
            bus.open_session(bus.BusConfig(connect=("tcp/" + ep.split("/", 1)[1],)))
        observer = bus.open_session(bus.BusConfig(connect=(ep,), certs=certs,
                                                  identity="observer"))
        forger = bus.open_session(bus.BusConfig(connect=(ep,), certs=certs, identity="tracker"))
        try:
            forged = msgs.encode(msgs.WheelCommand(t=0.0, seq=0, frame_seq=10**9, action=0,
                                                   omega_r=9.0, omega_l=9.0, reason="action"))
            seen, lock = [], threading.Lock()

            def on(sample) -> None:
                with lock:
                    seen.append(sample.payload.to_bytes())
            sub = observer.declare_subscriber(topics.key("motor/wheels"), on)
            col = Collector(observer, ["motor/wheels"])
            col.wait(lambda m: len(m["motor/wheels"]) >= 30)  # the motor's commands arrive
            for _ in range(20):
                forger.put(topics.key("motor/wheels"), forged)
            col.wait(lambda m: len(m["motor/wheels"]) >= 90)
            with lock:
                assert forged not in seen and len(seen) >= 60
            h = health_of(up, "world_sim", lambda h: h.received.get("motor/wheels", 0) > 0)
            assert not h.rejected  # it never arrived, so world_sim had nothing to reject
            assert up.wait_line(r"unauthorized to .*infant/r0/motor/wheels", 10)
            col.close()
            sub.undeclare()
        finally:
            forger.close()
            observer.close()
        assert up.stop() == 0
    assert np.all([not line.startswith("Traceback") for line in up.lines])
