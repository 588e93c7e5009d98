"""The run log: an MCAP file of JSON messages with JSON-schema channels, which Foxglove opens.

Every message carries a Foxglove `timestamp` {sec, nsec} and is logged at log_time =
publish_time = sim time in nanoseconds. Channels are registered (schema built once) on a
topic's first message, and later messages on the topic must carry the same fields.

The file is written as the run goes: the writer closes its chunk and flushes the stream every
`flush_period` seconds of log time, so a run stopped part-way leaves every message up to the
last flush on disk. Such a file has no summary or footer, which the seeking reader needs;
`read_messages` reads it front to back with the non-seeking reader instead and reports
whether the footer was reached. Non-finite numbers are written as JSON null (JSON has no NaN).
"""

import dataclasses
import json
import math
import struct
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np
from mcap.exceptions import EndOfFile
from mcap.reader import NonSeekingReader
from mcap.writer import CompressionType, Writer

# The fields of the run's standard vector topics (names are per-joint, like ROS JointState).
STANDARD_FIELDS: dict[str, tuple[str, ...]] = {
    "/joint_states": ("position", "velocity", "effort"),
    "/commands": ("position", "velocity", "acceleration"),
    "/torques": ("feedforward", "gravity", "feedback", "limit"),
    "/gains": ("stiffness", "damping"),
    "/motor_currents": ("current", "voltage"),
}
TRANSFORMS_SCHEMA_NAME = "foxglove.FrameTransforms"  # the name Foxglove's 3D panel recognises

_TIME_SCHEMA = {
    "type": "object",
    "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}},
}
_STRINGS = {"type": "array", "items": {"type": "string"}}
_NUMBERS = {"type": "array", "items": {"type": ["number", "null"]}}
_XYZ = {k: {"type": "number"} for k in "xyz"}
_TRANSFORMS_SCHEMA = {
    "title": TRANSFORMS_SCHEMA_NAME,
    "type": "object",
    "properties": {
        "transforms": {
            "type": "array",
            "items": {
                "type": "object",
                "properties": {
                    "timestamp": _TIME_SCHEMA,
                    "parent_frame_id": {"type": "string"},
                    "child_frame_id": {"type": "string"},
                    "translation": {"type": "object", "properties": _XYZ},
                    "rotation": {"type": "object", "properties": {**_XYZ, "w": {"type": "number"}}},
                },
            },
        }
    },
}


def time_ns(t: float) -> int:
    """Sim time [s] -> integer nanoseconds (the MCAP log time)."""
    if not math.isfinite(t) or t < 0.0:
        raise ValueError(f"time: {t} s; must be finite and >= 0")
    return round(t * 1e9)


def _stamp(ns: int) -> dict:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _numbers(values, n: int, what: str) -> list:
    array = np.asarray(values, dtype=float).reshape(-1)
    if array.size != n:
        raise ValueError(f"{what}: {array.size} values; must be {n} (one per name)")
    out = array.tolist()
    if not np.isfinite(array).all():
        out = [x if math.isfinite(x) else None for x in out]
    return out


def jsonable(obj):
    """`obj` with numpy values as Python ones and non-finite floats as None (JSON null)."""
    if isinstance(obj, Mapping):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if obj is None or isinstance(obj, str | int | float | bool):
        return obj
    raise ValueError(f"value {obj!r} of type {type(obj).__name__} is not JSON-able")


def _topic_title(topic: str) -> str:
    return "r2_drake" + topic.replace("/", ".") if topic.startswith("/") else topic


class McapRunLog:
    """One run's MCAP file. Use as a context manager, or call `finish()` at the end.

    Args:
      path: the file to write (parent directories are created).
      flush_period: seconds of log time between flushes to disk [s].
      chunk_size: largest uncompressed chunk [bytes]; a chunk also ends at every flush.
    """

    def __init__(self, path, *, flush_period: float = 1.0, chunk_size: int = 256 * 1024):
        if not flush_period > 0.0:
            raise ValueError(f"flush_period: {flush_period} s; must be > 0")
        if chunk_size < 1:
            raise ValueError(f"chunk_size: {chunk_size} bytes; must be >= 1")
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "wb")  # closed by finish()
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library="r2_drake")
        self._flush_period_ns = time_ns(flush_period)
        self._last_flush_ns = 0
        self._channels: dict[str, int] = {}
        self._fields: dict[str, tuple[str, ...]] = {}
        self._counts: dict[str, int] = {}
        self._finished = False

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.finish()

    @property
    def message_counts(self) -> dict[str, int]:
        """Messages written so far, per topic."""
        return dict(self._counts)

    def _channel(self, topic: str, schema_name: str, schema: dict) -> int:
        if topic not in self._channels:
            if not topic.startswith("/"):
                raise ValueError(f"topic: {topic!r}; must start with '/'")
            schema_id = self._writer.register_schema(
                name=schema_name, encoding="jsonschema", data=json.dumps(schema).encode()
            )
            self._channels[topic] = self._writer.register_channel(
                topic=topic, message_encoding="json", schema_id=schema_id
            )
            self._counts[topic] = 0
        return self._channels[topic]

    def _write(self, channel: int, topic: str, ns: int, message: dict) -> None:
        if self._finished:
            raise ValueError(f"log {self.path} is finished; cannot write to {topic}")
        data = json.dumps(message, allow_nan=False, separators=(",", ":")).encode()
        self._writer.add_message(channel, log_time=ns, data=data, publish_time=ns)
        self._counts[topic] += 1
        if ns - self._last_flush_ns >= self._flush_period_ns:
            self.flush()
            self._last_flush_ns = ns

    def log_fields(self, topic: str, t: float, names: Sequence[str], **fields) -> None:
        """Writes {timestamp, name: names, <field>: values...} (one value per name) at `t` [s].

        The first message fixes the topic's fields; every later one must have the same set.
        """
        fields_key = tuple(fields)
        if not fields_key:
            raise ValueError(f"{topic} fields: none given; need at least one")
        known = self._fields.setdefault(topic, fields_key)
        if set(known) != set(fields_key):
            raise ValueError(f"{topic} fields: {sorted(fields_key)}; must be {sorted(known)}")
        title = _topic_title(topic)
        properties = {"timestamp": _TIME_SCHEMA, "name": _STRINGS}
        properties.update({f: _NUMBERS for f in known})
        channel = self._channel(
            topic, title, {"title": title, "type": "object", "properties": properties}
        )
        ns = time_ns(t)
        n = len(names)
        message = {"timestamp": _stamp(ns), "name": list(names)}
        for field in known:
            message[field] = _numbers(fields[field], n, f"{topic} {field}")
        self._write(channel, topic, ns, message)

    def log_vector(self, topic: str, t: float, names: Sequence[str], values) -> None:
        """A generic named vector: {timestamp, name, values} at `t` [s]."""
        self.log_fields(topic, t, names, values=values)

    def log_json(self, topic: str, t: float, record: Mapping) -> None:
        """Any JSON-able mapping (e.g. monitor goal states and events), plus a timestamp."""
        if not isinstance(record, Mapping):
            raise ValueError(f"{topic} record: {type(record).__name__}; must be a mapping")
        if "timestamp" in record:
            raise ValueError(f"{topic} record: has a 'timestamp' key, which the log sets")
        title = _topic_title(topic)
        channel = self._channel(topic, title, {"title": title, "type": "object"})
        ns = time_ns(t)
        self._write(channel, topic, ns, {"timestamp": _stamp(ns), **jsonable(record)})

    def log_transforms(
        self, t: float, transforms: Iterable[tuple[str, str, object]], topic: str = "/transforms"
    ) -> None:
        """`transforms`: (parent_frame_id, child_frame_id, X_PC) with X_PC a RigidTransform."""
        channel = self._channel(topic, TRANSFORMS_SCHEMA_NAME, _TRANSFORMS_SCHEMA)
        ns = time_ns(t)
        stamp = _stamp(ns)
        items = []
        for parent, child, X in transforms:
            p = X.translation()
            q = X.rotation().ToQuaternion()
            items.append({
                "timestamp": stamp,
                "parent_frame_id": parent,
                "child_frame_id": child,
                "translation": {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])},
                "rotation": {"x": q.x(), "y": q.y(), "z": q.z(), "w": q.w()},
            })
        self._write(channel, topic, ns, {"transforms": items})

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """Key-value run information (config name, seed, versions) stored in the file."""
        self._writer.add_metadata(name, {str(k): str(v) for k, v in data.items()})

    def flush(self) -> None:
        """Ends the open chunk and writes everything so far to disk."""
        if not self._finished:
            self._writer.flush()

    def finish(self) -> None:
        """Writes the summary and footer and closes the file (idempotent)."""
        if not self._finished:
            self._writer.finish()
            self._file.close()
            self._finished = True


@dataclasses.dataclass(frozen=True)
class LoggedMessage:
    topic: str
    schema_name: str
    log_time: int  # [ns]
    publish_time: int  # [ns]
    data: dict


@dataclasses.dataclass(frozen=True)
class McapContents:
    messages: list[LoggedMessage]
    complete: bool  # the footer was reached (False: the writer never finished, or a cut tail)

    def topic(self, topic: str) -> list[LoggedMessage]:
        return [m for m in self.messages if m.topic == topic]


def read_messages(path) -> McapContents:
    """Reads every message front to back, in file order; tolerates an unfinished file."""
    messages = []
    complete = False
    with open(path, "rb") as stream:
        reader = NonSeekingReader(stream)
        try:
            for schema, channel, message in reader.iter_messages(log_time_order=False):
                messages.append(LoggedMessage(
                    topic=channel.topic,
                    schema_name=schema.name if schema else "",
                    log_time=message.log_time,
                    publish_time=message.publish_time,
                    data=json.loads(message.data),
                ))
            complete = True
        except (EndOfFile, struct.error):
            pass  # the file ends before its footer: keep what was fully written
    return McapContents(messages=messages, complete=complete)
