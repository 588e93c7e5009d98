"""A drive log: every 5 kHz signal one drive senses, by segment, and its description.

The shape `r2-sim identify` reads and `r2-sim joint-bench --excite` writes (README, "Drive
logs"), so a real drive's log can be written the same way:

- MCAP: topic `/drive/description` (one JSON message at t = 0: the DESCRIPTION keys and
  `segments`, a list of {name, index, start [s], duration [s], mode, link}); topic `/drive`,
  one message per tick {timestamp, name: [joint], segment: [index], <COLUMNS>: [value]}.
- CSV: a header row `time,segment,<COLUMNS>` and one row per tick; the description as JSON
  in a file of the same name with the suffix `.json`.

Time is continuous across segments; each segment starts from rest.
"""

import csv
import json
from pathlib import Path

import numpy as np

from r2_drake.errors import ConfigError
from r2_drake.io.mcap_log import McapRunLog, read_messages

# name -> unit and meaning (what the drive senses; never the plant's state)
COLUMNS = {
    "phase_current_a": "A, bridge phase a current (ADC)",
    "phase_current_b": "A, bridge phase b current (ADC)",
    "bridge_voltage": "V, q-axis voltage the drive commanded over the tick",
    "motor_position": "rad, motor side, motor encoder (whole counts)",
    "electrical_angle": "rad, pole_pairs * motor_position (the commutation angle)",
    "counts": "counts, motor encoder",
    "motor_velocity": "rad/s, motor side, the drive's speed estimate",
    "link_position": "rad, absolute link encoder",
    "link_velocity": "rad/s, link speed",
    "spring_deflection": "rad, motor coordinate - link angle (deflection encoder)",
}
# what the description holds (known, datasheet or stand figures; SI units)
DESCRIPTION = ("joint", "group", "period", "gear_ratio", "torque_constant", "pole_pairs",
               "bus_voltage", "encoder_counts_per_rev", "flange_inertia", "link_inertia",
               "link_mass", "nominal", "sensors", "excitation")
DESCRIPTION_TOPIC, DRIVE_TOPIC = "/drive/description", "/drive"


def write_drive_log(path, description: dict, segments: list) -> Path:
    """`segments`: (name, mode, link, columns) with columns {COLUMNS name: (ticks,) array}
    sampled at description["period"]; writes the MCAP `path`."""
    period, joint = description["period"], description["joint"]
    listing, start = [], 0.0
    for index, (name, mode, link, columns) in enumerate(segments):
        ticks = len(columns["motor_velocity"])
        listing.append({"name": name, "index": index, "start": start,
                        "duration": (ticks - 1) * period, "mode": mode, "link": link})
        start += ticks * period
    with McapRunLog(path) as log:
        log.log_json(DESCRIPTION_TOPIC, 0.0, {**description, "segments": listing})
        for entry, (_, _, _, columns) in zip(listing, segments, strict=True):
            values = np.column_stack([columns[c] for c in COLUMNS])
            for k, row in enumerate(values):
                log.log_fields(DRIVE_TOPIC, entry["start"] + k * period, [joint],
                               segment=[entry["index"]],
                               **{c: [v] for c, v in zip(COLUMNS, row, strict=True)})
    return Path(path)


def read_drive_log(path, joint: str) -> tuple[dict, dict]:
    """(description, {segment name: {"time": [s, from the segment's start], COLUMNS...}})
    of an MCAP or CSV drive log; ValueError naming the file for a missing topic, column,
    joint or segment."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: no such file")
    if path.suffix == ".csv":
        description, table = _read_csv(path)
    else:
        description, table = _read_mcap(path, joint)
    if description.get("joint") != joint:
        raise ConfigError(f"{path}: the log is of joint {description.get('joint')!r}, not "
                          f"{joint!r} (--joint)")
    missing = [k for k in DESCRIPTION if k not in description]
    if missing:
        raise ConfigError(f"{path}: description lacks {missing}")
    segments = {}
    for entry in description.get("segments", []):
        rows = table["segment"] == entry["index"]
        if rows.sum() < 2:
            raise ConfigError(f"{path}: segment {entry['name']!r} has {int(rows.sum())} ticks")
        columns = {c: table[c][rows] for c in COLUMNS}
        columns["time"] = table["time"][rows] - table["time"][rows][0]
        segments[entry["name"]] = columns
    if not segments:
        raise ConfigError(f"{path}: description lists no segments")
    return description, segments


def _read_mcap(path: Path, joint: str):
    contents = read_messages(path)
    described = contents.topic(DESCRIPTION_TOPIC)
    ticks = contents.topic(DRIVE_TOPIC)
    if not described or not ticks:
        raise ConfigError(f"{path}: needs topics {DESCRIPTION_TOPIC} and {DRIVE_TOPIC}")
    description = {k: v for k, v in described[0].data.items() if k != "timestamp"}
    names = ticks[0].data["name"]
    if joint not in names:
        raise ConfigError(f"{path}: {DRIVE_TOPIC} holds {names}, not {joint!r} (--joint)")
    column = names.index(joint)
    lacking = [c for c in ("segment", *COLUMNS) if c not in ticks[0].data]
    if lacking:
        raise ConfigError(f"{path}: {DRIVE_TOPIC} lacks columns {lacking}")
    table = {c: np.array([m.data[c][column] for m in ticks], dtype=float)
             for c in ("segment", *COLUMNS)}
    table["time"] = np.array([m.log_time for m in ticks], dtype=float) * 1e-9
    return description, table


def _read_csv(path: Path):
    side = path.with_suffix(".json")
    if not side.is_file():
        raise ConfigError(f"{path}: a CSV drive log needs its description in {side}")
    description = json.loads(side.read_text())
    with open(path, newline="") as stream:
        reader = csv.DictReader(stream)
        lacking = [c for c in ("time", "segment", *COLUMNS) if c not in (reader.fieldnames or [])]
        if lacking:
            raise ConfigError(f"{path}: lacks columns {lacking}")
        rows = list(reader)
    table = {c: np.array([float(r[c]) for r in rows]) for c in ("time", "segment", *COLUMNS)}
    return description, table


def write_drive_csv(path, description: dict, segments: dict) -> Path:
    """The CSV shape of a drive log (`segments` as `read_drive_log` returns them)."""
    path = Path(path)
    path.with_suffix(".json").write_text(json.dumps(description, indent=1) + "\n")
    starts = {e["name"]: (e["index"], e["start"]) for e in description["segments"]}
    with open(path, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["time", "segment", *COLUMNS])
        for name, columns in segments.items():
            index, start = starts[name]
            for k in range(columns["time"].size):
                writer.writerow([repr(float(start + columns["time"][k])), index,
                                 *(repr(float(columns[c][k])) for c in COLUMNS)])
    return path
