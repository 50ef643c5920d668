"""`run --live`: a WebSocket client speaking the Foxglove protocol subscribes to the live view
and receives the scene as the run goes; the server listens on 127.0.0.1 only."""

from __future__ import annotations

import asyncio
import json
import socket
import struct
import subprocess
import time
from pathlib import Path

import websockets
from rclpy.serialization import deserialize_message
from visualization_msgs.msg import MarkerArray

from conftest import TRIGRID


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def listening_addresses(port: int) -> set[str]:
    """Local addresses of LISTEN sockets on `port`, from /proc/net/tcp and tcp6."""
    out = set()
    for name in ("tcp", "tcp6"):
        path = Path(f"/proc/net/{name}")
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            local, _remote, state = line.split()[1:4]
            addr, p = local.split(":")
            if int(p, 16) == port and state == "0A":
                out.add(addr)
    return out


async def watch(port: int, want: int) -> tuple[dict[str, int], list[bytes]]:
    async with websockets.connect(f"ws://127.0.0.1:{port}",
                                  subprotocols=["foxglove.sdk.v1"]) as ws:
        channels: dict[int, str] = {}
        while not channels:
            msg = json.loads(await asyncio.wait_for(ws.recv(), 30))
            if msg["op"] == "advertise":
                channels = {c["id"]: c["topic"] for c in msg["channels"]}
        subs = [{"id": k, "channelId": cid} for k, cid in enumerate(channels)]
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
        counts: dict[str, int] = {}
        scenes: list[bytes] = []
        while len(scenes) < want:
            data = await asyncio.wait_for(ws.recv(), 30)
            if isinstance(data, bytes) and data[0] == 1:        # message data
                sub, _t = struct.unpack_from("<IQ", data, 1)
                topic = channels[subs[sub]["channelId"]]
                counts[topic] = counts.get(topic, 0) + 1
                if topic == "/trigrid/scene":
                    scenes.append(data[13:])
        return counts, scenes


def test_a_foxglove_client_receives_the_scene_while_the_run_goes(tmp_path):
    port = free_port()
    proc = subprocess.Popen([str(TRIGRID), "run", "--engine", "direct", "--map", "corridors",
                             "--robots", "3", "--seed", "1", "--live", "--live-port",
                             str(port), "--live-rate", "40", "--out", str(tmp_path / "run"),
                             "--no-plot", "--quiet"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        for _ in range(100):                     # the server is up once it listens
            if listening_addresses(port):
                break
            proc.poll()
            assert proc.returncode is None, proc.stderr.read() if proc.stderr else ""
            time.sleep(0.1)
        assert listening_addresses(port) == {"0100007F"}        # 127.0.0.1, nothing else
        counts, scenes = asyncio.run(watch(port, 5))
    finally:
        out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert "ws://127.0.0.1:" in err
    assert {"/trigrid/scene", "/trigrid/world_state", "/robot_1/pose"} <= set(counts)
    steps = []
    for raw in scenes:
        arr = deserialize_message(raw, MarkerArray)
        robots = [m for m in arr.markers if m.ns == "robots"]
        assert sorted(m.id for m in robots) == [1, 2, 3]
        assert all(m.header.frame_id == "world" for m in arr.markers)
        steps.append(robots[0].header.stamp.sec)
    assert steps == sorted(steps) and len(set(steps)) == len(steps)   # one step after another
