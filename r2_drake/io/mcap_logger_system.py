"""McapLogger: a publish-only system that samples its inputs into the run's MCAP log."""

import dataclasses
from collections.abc import Sequence

from pydrake.common.value import AbstractValue
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import EventStatus, InputPort, LeafSystem

from r2_drake.io.mcap_log import STANDARD_FIELDS, McapRunLog, jsonable


@dataclasses.dataclass(frozen=True)
class McapLoggerParams:
    period: float = 0.02  # time between samples written to the log [s] (50 Hz)


def _port_prefix(topic: str) -> str:
    return topic.strip("/").replace("/", "_")


class McapLogger(LeafSystem):
    """Writes its inputs to an `McapRunLog` from a periodic publish event, one message per
    topic per period (the first at t = 0), at log time = sim time [ns].

    .. pydrake_system::

        name: McapLogger
        input_ports:
        - <topic>_<field> (one per field of each vector topic, e.g. joint_states_position)
        - <topic> (abstract: a JSON-able mapping per JSON topic, e.g. monitor)
        - transforms (abstract: the plant's body_poses, for /transforms)

    Ports are declared by `add_vector_topic`, `add_json_topic` and `add_transforms_topic`,
    which a builder may call after adding the logger, before building. The logger has no
    state and only publishes, so adding it leaves discrete-time results (the SAP plant,
    periodic controllers) bit-identical; with continuous state, the integrator also stops at
    each publish time, which moves its steps (an integration-error-sized change). Every
    declared port must be connected (Drake raises at the first sample otherwise).

    The caller owns the log (opens it before the run, finishes it after); JSON topics by
    default write only when the record changed since the last sample (events stay single),
    and that memory is kept in this object, so use one logger per simulation.

    Use::

        with McapRunLog(out / "climb.mcap") as log:
            logger = builder.AddSystem(McapLogger(log, McapLoggerParams(period=0.02)))
            ports = logger.add_vector_topic("/joint_states", names)  # position, velocity, effort
            builder.Connect(state_source, ports["position"])  # ... and the other fields
            builder.Connect(plant.get_body_poses_output_port(),
                            logger.add_transforms_topic(plant))
            simulator = Simulator(builder.Build())
            advance_with_progress(simulator, end_time)
    """

    def __init__(self, log: McapRunLog, params: McapLoggerParams | None = None):
        super().__init__()
        params = params or McapLoggerParams()
        if not params.period > 0.0:
            raise ValueError(f"McapLoggerParams.period: {params.period} s; must be > 0")
        self._log = log
        self._vector_topics: dict[str, tuple[list[str], dict[str, InputPort]]] = {}
        self._json_topics: dict[str, tuple[InputPort, bool]] = {}
        self._last_json: dict[str, dict] = {}
        self._transforms = None  # (topic, port, parent id, [(body index, child id)])
        self.DeclarePeriodicPublishEvent(params.period, 0.0, self._publish)

    def _check_new(self, topic: str) -> None:
        if not topic.startswith("/"):
            raise ValueError(f"topic: {topic!r}; must start with '/'")
        taken = set(self._vector_topics) | set(self._json_topics)
        if self._transforms is not None:
            taken.add(self._transforms[0])
        if topic in taken:
            raise ValueError(f"topic: {topic!r} is already declared")

    def add_vector_topic(
        self, topic: str, names: Sequence[str], fields: Sequence[str] | None = None
    ) -> dict[str, InputPort]:
        """Declares one vector input port per field, each of size len(names), and returns
        them by field. `fields` defaults to the standard topic's (STANDARD_FIELDS)."""
        self._check_new(topic)
        if fields is None:
            if topic not in STANDARD_FIELDS:
                standard = sorted(STANDARD_FIELDS)
                raise ValueError(f"fields: None for {topic!r}; give them, or use one of {standard}")
            fields = STANDARD_FIELDS[topic]
        if not names or not fields:
            raise ValueError(f"{topic}: names {list(names)} and fields {fields}; need both")
        if len(set(names)) != len(names):
            raise ValueError(f"{topic} names: {list(names)}; must be unique")
        prefix = _port_prefix(topic)
        ports = {f: self.DeclareVectorInputPort(f"{prefix}_{f}", len(names)) for f in fields}
        self._vector_topics[topic] = (list(names), ports)
        return dict(ports)

    def add_json_topic(self, topic: str, *, on_change_only: bool = True) -> InputPort:
        """Declares an abstract input (a Value[object] holding a JSON-able mapping)."""
        self._check_new(topic)
        port = self.DeclareAbstractInputPort(_port_prefix(topic), AbstractValue.Make({}))
        self._json_topics[topic] = (port, on_change_only)
        return port

    def add_transforms_topic(
        self, plant, bodies=None, *, topic: str = "/transforms", parent_frame_id: str = "world"
    ) -> InputPort:
        """Declares the input for `plant.get_body_poses_output_port()` and logs each body's
        pose in world as a Foxglove FrameTransform (child frame = body name, or its scoped
        name where names repeat). `bodies`: default every body but the world body."""
        if self._transforms is not None:
            raise ValueError(f"topic: {topic!r}; a transforms topic is already declared")
        self._check_new(topic)
        if bodies is None:
            bodies = [plant.get_body(BodyIndex(i)) for i in range(1, plant.num_bodies())]
        if not bodies:
            raise ValueError("bodies: none selected; need at least one")
        short = [b.name() for b in bodies]
        children = [
            b.name() if short.count(b.name()) == 1 else b.scoped_name().get_full() for b in bodies
        ]
        port = self.DeclareAbstractInputPort(
            _port_prefix(topic), plant.get_body_poses_output_port().Allocate()
        )
        entries = [(int(b.index()), c) for b, c in zip(bodies, children, strict=True)]
        self._transforms = (topic, port, parent_frame_id, entries)
        return port

    def get_topic_input_port(self, topic: str, field: str | None = None) -> InputPort:
        """The port of a declared topic (its `field` for a vector topic)."""
        if topic in self._vector_topics:
            ports = self._vector_topics[topic][1]
            if field not in ports:
                raise ValueError(f"field: {field!r} of {topic}; must be one of {list(ports)}")
            return ports[field]
        if topic in self._json_topics:
            return self._json_topics[topic][0]
        if self._transforms is not None and topic == self._transforms[0]:
            return self._transforms[1]
        raise ValueError(f"topic: {topic!r} is not declared")

    def _publish(self, context) -> EventStatus:
        t = context.get_time()
        for topic, (names, ports) in self._vector_topics.items():
            fields = {f: p.Eval(context) for f, p in ports.items()}
            self._log.log_fields(topic, t, names, **fields)
        for topic, (port, on_change_only) in self._json_topics.items():
            record = jsonable(port.Eval(context))
            if on_change_only and self._last_json.get(topic) == record:
                continue
            self._last_json[topic] = record
            self._log.log_json(topic, t, record)
        if self._transforms is not None:
            topic, port, parent, entries = self._transforms
            poses = port.Eval(context)
            self._log.log_transforms(
                t, [(parent, child, poses[i]) for i, child in entries], topic=topic
            )
        return EventStatus.Succeeded()

