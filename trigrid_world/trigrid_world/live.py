"""`run --live`: the run's scene served while it goes, over the Foxglove WebSocket protocol.

The server (the foxglove-sdk package) binds to 127.0.0.1 only; Foxglove connects with "Open
connection" → Foxglove WebSocket → ws://127.0.0.1:PORT. It serves what the bag records for a
viewer — the scene, the robots' poses, the world state and the clock — as CDR with the
ros2msg schemas rosbag2 writes, so Foxglove decodes them like a bag's.
"""

from __future__ import annotations

from .recorder import message_definition

LIVE_TOPICS = ("/clock", "/trigrid/world_state", "/trigrid/scene", "/trigrid/scene/map")


def live_topic(name: str) -> bool:
    return name in LIVE_TOPICS or (name.startswith("/robot_") and name.endswith("/pose"))


class LiveView:
    def __init__(self, port: int, topics: list[tuple[str, str]]) -> None:
        """topics: (name, full type) of the run; the viewer's subset is served."""
        import foxglove

        self._ctx = foxglove.Context()
        self.server = foxglove.start_server(name="trigrid", host="127.0.0.1", port=port,
                                            context=self._ctx)
        self.port = self.server.port
        self._channels = {}
        for name, full_type in topics:
            if live_topic(name):
                schema = foxglove.Schema(name=full_type, encoding="ros2msg",
                                         data=message_definition(full_type).encode())
                self._channels[name] = foxglove.Channel(name, schema=schema,
                                                        message_encoding="cdr",
                                                        context=self._ctx)

    def log(self, name: str, data: bytes, step: int) -> None:
        channel = self._channels.get(name)
        if channel is not None:
            channel.log(data, log_time=int(step) * 1_000_000_000)

    def close(self) -> None:
        self.server.stop()
