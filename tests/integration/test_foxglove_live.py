"""`up --foxglove`: the robot's eye live over Foxglove's WebSocket protocol, to a client that
subscribes as the Foxglove app does."""

import base64
import json
import struct
import time
from collections import Counter

from mcap.records import Schema
from mcap_protobuf.decoder import DecoderFactory
from websockets.sync.client import connect

from tests.integration.harness import Up

SUBPROTOCOL = "foxglove.sdk.v1"


def _channels(ws, want: set[str], timeout: float) -> dict[str, dict]:
    """The advertised channels, once every topic in ``want`` is among them."""
    seen: dict[str, dict] = {}
    deadline = time.monotonic() + timeout
    while not want <= set(seen):
        msg = ws.recv(timeout=max(deadline - time.monotonic(), 0.1))
        if isinstance(msg, str):
            doc = json.loads(msg)
            if doc.get("op") == "advertise":
                seen.update({c["topic"]: c for c in doc["channels"]})
    return seen


def test_live_view_serves_the_robots_eye_and_the_top_view():
    with Up("babyhood", "--foxglove", "0") as up:
        port = int(up.wait_line(r"Foxglove live view: ws://127\.0\.0\.1:(\d+)", 30).group(1))
        with connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL],
                     open_timeout=10) as ws:
            chans = _channels(ws, {"/r0/camera", "/r0/camera/flow", "/r0/scene"}, 30)
            cam, scene = chans["/r0/camera"], chans["/r0/scene"]
            assert cam["schemaName"] == "foxglove.RawImage" and cam["encoding"] == "protobuf"
            ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                {"id": 1, "channelId": cam["id"]}, {"id": 2, "channelId": scene["id"]}]}))
            dec = {sid: DecoderFactory().decoder_for("protobuf", Schema(
                id=1, name=c["schemaName"], encoding="protobuf",
                data=base64.b64decode(c["schema"]))) for sid, c in ((1, cam), (2, scene))}
            got: dict[int, list] = {1: [], 2: []}
            other: Counter[str] = Counter()  # what else came, for the failure's message
            deadline = time.monotonic() + 60  # a loaded machine: the lockstep loop is slow
            while (len(got[1]) < 5 or not got[2]) and time.monotonic() < deadline:
                msg = ws.recv(timeout=20)
                if isinstance(msg, bytes) and msg[0] == 0x01:  # message data
                    sid, _log_time = struct.unpack_from("<IQ", msg, 1)
                    got[sid].append(dec[sid](msg[13:]))
                else:
                    other[json.loads(msg).get("op", "?") if isinstance(msg, str)
                          else f"binary {msg[0]}"] += 1
        images = got[1]
        came = (f"{len(images)} images and {len(got[2])} scenes in 60 s; besides: "
                f"{dict(other)}; last lines:\n" + "\n".join(up.lines[-15:]))
        assert len(images) >= 5 and got[2], came
        for img in images:
            assert (img.width, img.height, img.encoding) == (320, 240, "mono8")
            assert len(img.data) == 320 * 240
        assert len({bytes(i.data) for i in images}) > 1  # live: the view changes
        assert [e.id for e in got[2][0].entities][:1] == ["robot"]
        assert up.stop() == 0
