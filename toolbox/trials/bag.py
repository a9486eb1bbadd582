"""ROS 2 bags (rosbag2 directories or bare ``.mcap`` files) into trials.

Messages are decoded by ``rosbags`` (a maintained pure-Python rosbag2 reader and
CDR deserialiser; it reads MCAP and SQLite storage, with or without
``metadata.yaml``, about 2.5 times faster than ``mcap-ros2-support`` on the
shared trials). The message types come from the definitions the bag embeds, so
any ROS 2 distribution's (or a custom) type decodes; a bag without definitions
falls back to the ROS 2 Humble types. Only the topics the mapping names are
decoded.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from toolbox.errors import ConfigError, first_line
from toolbox.trials.frames import (
    body_sign,
    euler_zyx,
    frames_from_ids,
    heading_to_ned,
    rotation_matrices,
    to_ned_frd,
)
from toolbox.trials.mapping import SIGNALS, TO_SI, BagSignal, TrialMapping
from toolbox.trials.trial import Trial, check_stamps, finish_frame

#: Body axis of the velocity and rate signals (the frame conversion flips y and z of FLU).
BODY_AXIS = {"u": 0, "v": 1, "r": 2}


def _open(path: Path) -> Any:
    from rosbags.rosbag2 import Reader

    try:
        reader = Reader(path)
        reader.open()
    except Exception as exc:  # rosbags raises its own and OS errors; one line either way
        raise ConfigError(f"{path}: not a readable ROS 2 bag ({first_line(exc)})") from None
    return reader


def _typestore(connections: Sequence[Any]) -> Any:
    from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore

    store = get_typestore(Stores.EMPTY)
    for conn in connections:
        msgdef = getattr(conn, "msgdef", None)
        if msgdef is None or not msgdef.data:
            return get_typestore(Stores.ROS2_HUMBLE)
        if msgdef.format.name == "IDL":
            types = get_types_from_idl(msgdef.data)
        else:
            types = get_types_from_msg(msgdef.data, conn.msgtype)
        store.register(types)
    return store


def _field(msg: Any, path: str, where: str) -> Any:
    value = msg
    for part in path.split("."):
        if not hasattr(value, part):
            raise ConfigError(f"{where}: the message ({msg.__msgtype__}) has no field '{path}'")
        value = getattr(value, part)
    return value


def _pick(value: Any, msg: Any, sig: BagSignal, where: str) -> float:
    """One number from a field value: a scalar, or a sequence entry by joint name or index."""
    if isinstance(value, (int, float, np.floating, np.integer)):
        return float(value)
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
        raise ConfigError(f"{where}: the field holds {value!r:.40}, not a number")
    seq = list(value)
    if sig.joint:
        names = list(getattr(msg, "name", []))
        if sig.joint not in names:
            raise ConfigError(f"{where}: no joint '{sig.joint}' in name {names}")
        i = names.index(sig.joint)
    else:
        i = sig.index
    if i >= len(seq):
        raise ConfigError(f"{where}: '{sig.field}' has {len(seq)} entries, no entry {i}")
    if not isinstance(seq[i], (int, float, np.floating, np.integer)):
        raise ConfigError(f"{where}: entry {i} of '{sig.field}' is {seq[i]!r:.40}, not a number")
    return float(seq[i])


def _stamp(msg: Any, log_ns: int, time_source: str) -> int:
    if time_source == "log":
        return log_ns
    header = getattr(msg, "header", None)
    if header is None:
        return log_ns
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _decode_topic(
    reader: Any,
    store: Any,
    topic: str,
    wanted: dict[str, BagSignal],
    mapping: TrialMapping,
    src: Path,
) -> tuple[np.ndarray, dict[str, np.ndarray], dict[str, str]]:
    """Stamps (int ns), the values of each wanted signal and the topic's frame ids."""
    conns = [c for c in reader.connections if c.topic == topic]
    stamps: list[int] = []
    values: dict[str, list[Any]] = {name: [] for name in wanted}
    ids: dict[str, str] = {}
    for conn, log_ns, raw in reader.messages(connections=conns):
        msg = store.deserialize_cdr(raw, conn.msgtype)
        if not ids:
            header = getattr(msg, "header", None)
            ids = {
                "frame_id": getattr(header, "frame_id", ""),
                "child": getattr(msg, "child_frame_id", ""),
            }
        stamps.append(_stamp(msg, log_ns, mapping.time))
        for name, sig in wanted.items():
            where = f"{src}: {topic} {sig.field}"
            value = _field(msg, sig.field, where)
            if sig.unit == "quaternion":
                if not all(hasattr(value, k) for k in "xyzw"):
                    raise ConfigError(f"{where}: the field holds {value!r:.40}, not a quaternion")
                values[name].append((value.x, value.y, value.z, value.w))
            else:
                values[name].append(_pick(value, msg, sig, where))
    return np.array(stamps, dtype=np.int64), {k: np.array(v, float) for k, v in values.items()}, ids


def _frames(mapping: TrialMapping, ids: dict[str, str], where: str) -> tuple[str, str]:
    """The world and body frames: the mapping's, or read from the frame ids (``auto``)."""
    world_id = ids.get("frame_id", "") if ids.get("child") else ""
    body_id = ids.get("child") or ids.get("frame_id", "")
    guess_world, guess_body = frames_from_ids(world_id, body_id)
    world = guess_world if mapping.world_frame == "auto" else mapping.world_frame
    body = guess_body if mapping.body_frame == "auto" else mapping.body_frame
    for chosen, frame_id, key in ((world, world_id, "world_frame"), (body, body_id, "body_frame")):
        stated = next(
            (s for s in ("ned", "enu", "frd", "flu") if frame_id.lower().endswith(s)), None
        )
        if stated is not None and stated != chosen:
            raise ConfigError(
                f"{where}: frame id '{frame_id}' says {stated.upper()} but the mapping's "
                f"{key} is '{chosen}'"
            )
    return world, body


def read_bag(path: str | Path, mapping: TrialMapping, name: str | None = None) -> Trial:
    """One trial from a ROS 2 bag (a rosbag2 folder or a ``.mcap`` file) under ``mapping``."""
    src = Path(path)
    reader = _open(src)
    try:
        topics = {c.topic for c in reader.connections}
        signals = {s: getattr(mapping.bag, s) for s in SIGNALS if getattr(mapping.bag, s).topic}
        for s, sig in list(signals.items()):
            if sig.topic not in topics:
                if sig.required:
                    raise ConfigError(
                        f"{src}: topic {sig.topic} (for {s}) is not in the bag "
                        f"(topics: {', '.join(sorted(topics))})"
                    )
                del signals[s]
        if "psi" not in signals:
            raise ConfigError(f"{src}: the mapping gives no topic for psi")
        store = _typestore(
            [c for c in reader.connections if c.topic in {s.topic for s in signals.values()}]
        )
        by_topic: dict[str, dict[str, BagSignal]] = {}
        for s, sig in signals.items():
            by_topic.setdefault(sig.topic, {})[s] = sig
        decoded = {t: _decode_topic(reader, store, t, w, mapping, src) for t, w in by_topic.items()}
        info = {"start_ns": int(reader.start_time), "ros_distro": getattr(reader, "ros_distro", "")}
    finally:
        reader.close()
    return _assemble(src, name or _stem(src), mapping, signals, decoded, info)


def _stem(src: Path) -> str:
    return src.stem if src.suffix == ".mcap" else src.name


def _assemble(
    src: Path,
    name: str,
    mapping: TrialMapping,
    signals: dict[str, BagSignal],
    decoded: dict[str, tuple[np.ndarray, dict[str, np.ndarray], dict[str, str]]],
    info: dict[str, Any],
) -> Trial:
    """Convert units and frames, put every signal on the heading topic's time base."""
    psi_topic = signals["psi"].topic
    base_ns, _, ids = decoded[psi_topic]
    for topic, (stamps, _, _) in decoded.items():
        check_stamps((stamps - base_ns[0]) * 1e-9, f"{src}: {topic}", mapping.gap_factor)
    world, body = _frames(mapping, ids, f"{src}: {psi_topic}")
    t = (base_ns - base_ns[0]) * 1e-9
    columns: dict[str, np.ndarray] = {"t": t}
    origin = {"t": f"{psi_topic} {'header.stamp' if mapping.time == 'header' else 'log time'}"}
    for s, sig in signals.items():
        stamps, values, _ = decoded[sig.topic]
        raw = values[s]
        origin[s] = f"{sig.topic} {sig.field}" + (f"[{sig.joint}]" if sig.joint else "")
        if sig.unit == "quaternion":
            R = to_ned_frd(rotation_matrices(raw, f"{src}: {origin[s]}"), world, body)
            phi, theta, psi = euler_zyx(R)
            converted = {"psi": psi, "phi": phi, "theta": theta}
        else:
            x = sig.sign * raw * TO_SI[sig.unit]
            if s in BODY_AXIS:
                x = body_sign(body, BODY_AXIS[s]) * x
            elif s == "psi":
                x = heading_to_ned(x, world)
            converted = {s: x}
        for col, x in converted.items():
            columns[col] = _on_base(x, stamps, base_ns, sig.interpolate, f"{src}: {origin[s]}")
            origin.setdefault(col, origin[s])
    if "psi" in columns:  # unwrap before any interpolation artefact matters
        columns["psi"] = np.unwrap(columns["psi"])
    meta = {
        "source": str(src),
        "format": "ros2",
        "frames": {"world": world, "body": body, "frame_ids": ids},
        "mapping": mapping.source or "default",
        **info,
    }
    return finish_frame(columns, name, str(src), origin, meta)


def _on_base(
    x: np.ndarray, stamps: np.ndarray, base_ns: np.ndarray, how: str, where: str
) -> np.ndarray:
    """``x`` sampled at ``stamps`` (int ns) on the time base ``base_ns``."""
    if stamps.shape == base_ns.shape and np.array_equal(stamps, base_ns):
        return x
    if stamps[0] > base_ns[0] or stamps[-1] < base_ns[-1]:
        raise ConfigError(
            f"{where}: covers {(stamps[0] - base_ns[0]) * 1e-9:.6g} to "
            f"{(stamps[-1] - base_ns[0]) * 1e-9:.6g} s, not the heading's whole span"
        )
    tb = (base_ns - base_ns[0]) * 1e-9
    ts = (stamps - base_ns[0]) * 1e-9
    if how == "previous":
        return x[np.searchsorted(ts, tb, side="right") - 1]
    return np.interp(tb, ts, x)
