"""The end of an MCAP file: data end, summary section (with its offsets) and footer.

The layout follows the ``mcap`` package's ``Writer.finish``: schemas, channels,
statistics, chunk indexes, attachment indexes and metadata indexes, one
summary offset record per group, then the footer with the summary CRC.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    AttachmentIndex,
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    McapRecord,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)


def header_record(library: str) -> Header:
    """The header record (no profile)."""
    return Header(profile="", library=library)


@dataclass
class Summary:
    """What the summary section of a file being written will hold."""

    schemas: list[Schema] = field(default_factory=list)
    channels: list[Channel] = field(default_factory=list)
    chunks: list[ChunkIndex] = field(default_factory=list)
    attachments: list[AttachmentIndex] = field(default_factory=list)
    metadata: list[MetadataIndex] = field(default_factory=list)
    message_counts: dict[int, int] = field(default_factory=dict)
    start_ns: int = 0
    end_ns: int = 0

    def count_messages(self, channel_id: int, t_ns: np.ndarray) -> None:
        """Add a batch of messages to the statistics."""
        if t_ns.size == 0:
            return
        low, high = int(t_ns.min()), int(t_ns.max())
        self.start_ns = low if not self.message_counts else min(self.start_ns, low)
        self.end_ns = max(self.end_ns, high)
        self.message_counts[channel_id] = self.message_counts.get(channel_id, 0) + t_ns.size

    def statistics(self) -> Statistics:
        """The statistics record."""
        return Statistics(
            attachment_count=len(self.attachments),
            channel_count=len(self.channels),
            channel_message_counts=dict(self.message_counts),
            chunk_count=len(self.chunks),
            message_count=sum(self.message_counts.values()),
            message_end_time=self.end_ns,
            message_start_time=self.start_ns,
            metadata_count=len(self.metadata),
            schema_count=len(self.schemas),
        )

    def groups(self) -> list[tuple[Opcode, Sequence[McapRecord]]]:
        """The summary groups in file order."""
        return [
            (Opcode.SCHEMA, self.schemas),
            (Opcode.CHANNEL, self.channels),
            (Opcode.STATISTICS, [self.statistics()]),
            (Opcode.CHUNK_INDEX, self.chunks),
            (Opcode.ATTACHMENT_INDEX, self.attachments),
            (Opcode.METADATA_INDEX, self.metadata),
        ]

    def closing_bytes(self, offset: int) -> bytes:
        """Data end, summary and footer records, for a data section ending at ``offset``.

        Parameters
        ----------
        offset : int
            Byte offset in the file where the data end record goes.
        """
        data_end = RecordBuilder()
        DataEnd(0).write(data_end)
        start = offset + data_end.count
        builder = RecordBuilder()
        offsets = []
        for opcode, records in self.groups():
            group_start = builder.count
            for record in records:
                record.write(builder)
            offsets.append(SummaryOffset(opcode, start + group_start, builder.count - group_start))
        offsets_start = start + builder.count
        for record in offsets:
            record.write(builder)
        summary = builder.end()
        footer_head = struct.pack("<BQQQ", Opcode.FOOTER, 8 + 8 + 4, start, offsets_start)
        crc = zlib.crc32(footer_head, zlib.crc32(summary))
        footer = RecordBuilder()
        Footer(summary_start=start, summary_offset_start=offsets_start, summary_crc=crc).write(
            footer
        )
        return data_end.end() + summary + footer.end()
