"""Record a run as a rosbag2 directory (metadata.yaml + one MCAP file), without rosbag2.

Schemas are written as rosbag2 writes them (encoding ros2msg: the type's .msg text, then each
nested type after a line of 80 '=' and 'MSG: pkg/Type'), messages as CDR, in zstd chunks that
reach the disk as they fill, so a world killed mid-run leaves a readable prefix.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import yaml
from ament_index_python.packages import get_package_share_directory
from mcap.writer import CompressionType, Writer
from rclpy.qos import QoSProfile
from rosidl_adapter.parser import parse_message_string

SEPARATOR = "=" * 80
BAG_FILE = "trigrid_0.mcap"


def _msg_path(full_type: str) -> Path:
    pkg, kind, name = full_type.split("/")
    return Path(get_package_share_directory(pkg)) / kind / f"{name}.msg"


def message_definition(full_type: str) -> str:
    """The full ros2msg text of a type with all nested definitions, dependencies first seen."""
    own = _msg_path(full_type).read_text()
    parts = [own.rstrip("\n")]
    seen = {full_type}
    pending = [full_type]
    while pending:
        t = pending.pop(0)
        pkg = t.split("/")[0]
        spec = parse_message_string(pkg, t.split("/")[2], _msg_path(t).read_text())
        for f in spec.fields:
            if f.type.is_primitive_type():
                continue
            nested = f"{f.type.pkg_name or pkg}/msg/{f.type.type}"
            if nested not in seen:
                seen.add(nested)
                pending.append(nested)
                text = _msg_path(nested).read_text().rstrip("\n")
                parts.append(f"{SEPARATOR}\nMSG: {f.type.pkg_name or pkg}/{f.type.type}\n{text}")
    return "\n".join(parts) + "\n"


def type_hash(full_type: str) -> str:
    path = _msg_path(full_type).with_suffix(".json")
    return json.loads(path.read_text())["type_hashes"][0]["hash_string"]


def qos_dict(qos: QoSProfile) -> dict:
    def dur(d: object) -> dict:
        ns = getattr(d, "nanoseconds", 0)
        if ns <= 0 or ns >= 2**63 - 1:
            return {"sec": 2147483647, "nsec": 4294967295}
        return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}

    return {
        "history": qos.history.name.lower(),
        "depth": qos.depth,
        "reliability": qos.reliability.name.lower(),
        "durability": qos.durability.name.lower(),
        "deadline": dur(qos.deadline),
        "lifespan": dur(qos.lifespan),
        "liveliness": qos.liveliness.name.lower(),
        "liveliness_lease_duration": dur(qos.liveliness_lease_duration),
        "avoid_ros_namespace_conventions": qos.avoid_ros_namespace_conventions,
    }


@dataclass
class _Topic:
    name: str
    type: str
    qos: str
    channel: int
    count: int = 0


class BagRecorder:
    def __init__(self, directory: Path, chunk_size: int = 256 * 1024) -> None:
        self.directory = Path(directory)
        if self.directory.exists() and any(self.directory.iterdir()):
            raise FileExistsError(f"bag directory {self.directory} is not empty")
        self.directory.mkdir(parents=True, exist_ok=True)
        self.path = self.directory / BAG_FILE
        self._file = self.path.open("wb")
        self._writer = Writer(self._file, chunk_size=chunk_size,
                              compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="trigrid")
        self._schemas: dict[str, int] = {}
        self._topics: dict[str, _Topic] = {}
        self._first: int | None = None
        self._last = 0
        self.closed = False

    def add_topic(self, name: str, full_type: str, qos: QoSProfile) -> None:
        if name in self._topics:
            return
        if full_type not in self._schemas:
            self._schemas[full_type] = self._writer.register_schema(
                name=full_type, encoding="ros2msg",
                data=message_definition(full_type).encode(),
            )
        qos_text = yaml.safe_dump([qos_dict(qos)], sort_keys=False).strip()
        channel = self._writer.register_channel(
            topic=name,
            message_encoding="cdr",
            schema_id=self._schemas[full_type],
            metadata={"offered_qos_profiles": qos_text, "topic_type_hash": type_hash(full_type)},
        )
        self._topics[name] = _Topic(name, full_type, qos_text, channel)

    def add_recorded_topic(self, name: str, full_type: str, definition: bytes,
                           qos_text: str) -> None:
        """A topic whose schema text comes from another bag (for recovery)."""
        if full_type not in self._schemas:
            self._schemas[full_type] = self._writer.register_schema(
                name=full_type, encoding="ros2msg", data=definition)
        channel = self._writer.register_channel(
            topic=name, message_encoding="cdr", schema_id=self._schemas[full_type],
            metadata={"offered_qos_profiles": qos_text, "topic_type_hash": type_hash(full_type)})
        self._topics[name] = _Topic(name, full_type, qos_text, channel)

    def write(self, name: str, data: bytes, stamp_ns: int | None = None) -> None:
        if self.closed:
            return
        t = time.time_ns() if stamp_ns is None else stamp_ns
        t = max(t, self._last)  # keep log times monotonic even if the clock steps back
        topic = self._topics[name]
        self._writer.add_message(channel_id=topic.channel, log_time=t, data=bytes(data),
                                 publish_time=t, sequence=topic.count)
        topic.count += 1
        self._first = t if self._first is None else self._first
        self._last = t

    def flush(self) -> None:
        self._file.flush()

    def close(self) -> Path:
        if self.closed:
            return self.directory
        self._writer.finish()
        self._file.close()
        self.closed = True
        self._write_metadata()
        return self.directory

    def _write_metadata(self) -> None:
        start = self._first or 0
        duration = self._last - start if self._first is not None else 0
        total = sum(t.count for t in self._topics.values())
        info = {
            "version": 9,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": total,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t.name,
                        "type": t.type,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": yaml.safe_load(t.qos),
                        "type_description_hash": type_hash(t.type),
                    },
                    "message_count": t.count,
                }
                for t in self._topics.values()
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [BAG_FILE],
            "files": [
                {
                    "path": BAG_FILE,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": {"nanoseconds": duration},
                    "message_count": total,
                }
            ],
            "custom_data": {"recorder": "trigrid"},
            "ros_distro": "jazzy",
        }
        tmp = self.directory / "metadata.yaml.tmp"
        tmp.write_text(yaml.safe_dump({"rosbag2_bagfile_information": info}, sort_keys=False))
        tmp.replace(self.directory / "metadata.yaml")
