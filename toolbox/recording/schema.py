"""Protobuf message types built at run time from field names (no code generation).

Each topic gets one proto3 message type in package ``auv_sosmc``:

* ``google.protobuf.Timestamp timestamp = 1``: the sample time (nanoseconds since
  the start of the scenario). Foxglove shows it as a time value;
* ``string scenario = 2``: the scenario the sample belongs to;
* then one field per signal, numbered from 3 in the order given: ``double`` for
  floats, ``int64``/``uint64`` for integers, ``bool`` and ``string``. They are
  proto3 ``optional`` (explicit presence) so that every value is written, even
  ``0.0`` and ``-0.0``: readers that apply proto3 defaults would otherwise turn
  ``-0.0`` into ``0.0``.

The schema stored in the MCAP file is the serialised ``FileDescriptorSet``
(the message's file and ``google/protobuf/timestamp.proto``), which is what the
``mcap_protobuf`` decoder, Foxglove and Rerun's MCAP reader expect.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory, timestamp_pb2

from toolbox.errors import ToolboxError
from toolbox.recording import wire
from toolbox.recording.wire import Piece

PACKAGE = "auv_sosmc"
_FDP = descriptor_pb2.FieldDescriptorProto
_TIMESTAMP_FILE = "google/protobuf/timestamp.proto"
_NS = 1_000_000_000

#: numpy dtype kind -> (protobuf field type, name used in error messages)
_KIND_TO_TYPE: dict[str, tuple[int, str]] = {
    "f": (_FDP.TYPE_DOUBLE, "double"),
    "i": (_FDP.TYPE_INT64, "int64"),
    "u": (_FDP.TYPE_UINT64, "uint64"),
    "b": (_FDP.TYPE_BOOL, "bool"),
    "U": (_FDP.TYPE_STRING, "string"),
}


def message_name(topic: str) -> str:
    """Protobuf message name for a topic: ``/auv/state`` -> ``AuvState``."""
    parts = topic.strip("/").replace("/", "_").split("_")
    return "".join(p[:1].upper() + p[1:] for p in parts if p)


def field_kind(topic: str, name: str, values: np.ndarray) -> str:
    """The numpy kind (``f``, ``i``, ``u``, ``b``, ``U``) a column is recorded as."""
    kind = "U" if values.dtype.kind in "OSU" else values.dtype.kind
    if kind not in _KIND_TO_TYPE:
        raise ToolboxError(f"{topic}.{name}: cannot record values of dtype {values.dtype}")
    return kind


@dataclass(frozen=True)
class TopicSchema:
    """A run-time protobuf message type for one topic.

    Attributes
    ----------
    topic : str
        MCAP topic.
    full_name : str
        Protobuf full name, e.g. ``auv_sosmc.ControllerState`` (the MCAP schema name).
    fields : tuple of (str, str)
        Signal field names and numpy kinds, in field-number order from 3.
    message_class : type
        The generated message class.
    schema_data : bytes
        Serialised ``FileDescriptorSet`` (the MCAP schema data).
    """

    topic: str
    full_name: str
    fields: tuple[tuple[str, str], ...]
    message_class: Any
    schema_data: bytes

    def encode(
        self, scenario: str, t_ns: np.ndarray, columns: Mapping[str, np.ndarray]
    ) -> list[bytes]:
        """Serialise one message per sample.

        Parameters
        ----------
        scenario : str
            Value of the ``scenario`` field of every message.
        t_ns : ndarray of int64, shape (N,)
            Sample times in nanoseconds.
        columns : mapping of str to ndarray, each shape (N,)
            One array per field of :attr:`fields`.

        Returns
        -------
        list of bytes
            N serialised messages.
        """
        msg = self.message_class()
        msg.scenario = scenario
        stamp = msg.timestamp
        stamp.SetInParent()
        names = [name for name, _kind in self.fields]
        seconds, nanos = np.divmod(t_ns, _NS)
        lists = [np.asarray(columns[name]).tolist() for name in names]
        out: list[bytes] = []
        for sec, nsec, *values in zip(seconds.tolist(), nanos.tolist(), *lists, strict=True):
            stamp.seconds = sec
            stamp.nanos = nsec
            for name, value in zip(names, values, strict=True):
                setattr(msg, name, value)
            out.append(msg.SerializeToString())
        return out

    def encode_pieces(
        self, scenario: str, t_ns: np.ndarray, columns: Mapping[str, np.ndarray]
    ) -> list[Piece]:
        """The serialised messages of a batch as wire pieces (see :mod:`~toolbox.recording.wire`).

        Batches without string fields are encoded column by column with numpy;
        others message by message with :meth:`encode`. The bytes are the same.
        """
        pieces = wire.message_pieces(self.fields, scenario, t_ns, columns)
        if pieces is None:
            pieces = [wire.from_messages(self.encode(scenario, t_ns, columns))]
        return pieces


class SchemaBuilder:
    """Builds :class:`TopicSchema` objects in its own descriptor pool (no global state)."""

    def __init__(self) -> None:
        self._pool = descriptor_pool.DescriptorPool()
        self._timestamp_proto = descriptor_pb2.FileDescriptorProto()
        timestamp_pb2.DESCRIPTOR.CopyToProto(self._timestamp_proto)
        self._pool.Add(self._timestamp_proto)
        self._names: set[str] = set()

    def _unique_name(self, topic: str) -> str:
        """A message name for ``topic`` not used yet in this builder."""
        base = name = message_name(topic)
        suffix = 1
        while name in self._names:
            suffix += 1
            name = f"{base}{suffix}"
        self._names.add(name)
        return name

    def build(self, topic: str, fields: tuple[tuple[str, str], ...]) -> TopicSchema:
        """Create the message type of ``topic`` with the given ``(name, kind)`` fields."""
        name = self._unique_name(topic)
        file_proto = descriptor_pb2.FileDescriptorProto(
            name=f"{PACKAGE}/{name}.proto", package=PACKAGE, syntax="proto3"
        )
        file_proto.dependency.append(_TIMESTAMP_FILE)
        message = file_proto.message_type.add(name=name)
        message.field.add(
            name="timestamp",
            number=1,
            type=_FDP.TYPE_MESSAGE,
            type_name=".google.protobuf.Timestamp",
            label=_FDP.LABEL_OPTIONAL,
        )
        message.field.add(
            name="scenario", number=2, type=_FDP.TYPE_STRING, label=_FDP.LABEL_OPTIONAL
        )
        for index, (field, kind) in enumerate(fields):
            message.oneof_decl.add(name=f"_{field}")
            message.field.add(
                name=field,
                number=index + 3,
                type=_KIND_TO_TYPE[kind][0],
                label=_FDP.LABEL_OPTIONAL,
                proto3_optional=True,
                oneof_index=index,
            )
        descriptor = self._pool.Add(file_proto).message_types_by_name[name]
        file_set = descriptor_pb2.FileDescriptorSet(file=[self._timestamp_proto, file_proto])
        return TopicSchema(
            topic=topic,
            full_name=f"{PACKAGE}.{name}",
            fields=fields,
            message_class=message_factory.GetMessageClass(descriptor),
            schema_data=file_set.SerializeToString(),
        )
