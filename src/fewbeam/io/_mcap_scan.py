"""A forward scan of an MCAP file's records that survives truncation.

rosbags opens an MCAP file from its footer and summary, which a recording cut short (a
crash, a full disk) does not have. This scanner reads the records front to back, as the
MCAP specification lays them out (opcode u8, length u64, body), descends into chunks, and
stops at the first record that does not fit in the file, reporting its byte offset. Chunks
stored without compression are read record by record, so a truncated chunk still gives
the messages before the cut; a compressed chunk cut short is lost as a whole.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

__all__ = ["McapChannel", "McapMessage", "McapScanError", "McapSchema", "scan_mcap"]

MAGIC = b"\x89MCAP0\r\n"
OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK, OP_DATA_END = (
    0x02,
    0x03,
    0x04,
    0x05,
    0x06,
    0x0F,
)


@dataclass(frozen=True)
class McapSchema:
    """A schema record: id, type name, encoding (``ros2msg``) and definition text."""

    id: int
    name: str
    encoding: str
    data: bytes


@dataclass(frozen=True)
class McapChannel:
    """A channel record: id, schema id, topic and message encoding (``cdr``)."""

    id: int
    schema_id: int
    topic: str
    message_encoding: str


@dataclass(frozen=True)
class McapMessage:
    """A message record: channel id, log time (ns), serialised data."""

    channel_id: int
    log_time_ns: int
    data: bytes


class McapScanError(Exception):
    """The scan met a record that is cut short or malformed at ``offset`` (bytes)."""

    def __init__(self, message: str, offset: int) -> None:
        self.offset = offset
        super().__init__(f"{message} at byte {offset}")


class _Buf:
    def __init__(self, data: bytes, base: int) -> None:
        self.data, self.pos, self.base = data, 0, base

    def take(self, n: int, what: str) -> bytes:
        if self.pos + n > len(self.data):
            raise McapScanError(f"{what} cut short", self.base + self.pos)
        out = self.data[self.pos : self.pos + n]
        self.pos += n
        return out

    def u16(self) -> int:
        return int(struct.unpack("<H", self.take(2, "u16"))[0])

    def u32(self) -> int:
        return int(struct.unpack("<I", self.take(4, "u32"))[0])

    def u64(self) -> int:
        return int(struct.unpack("<Q", self.take(8, "u64"))[0])

    def string(self) -> str:
        return self.take(self.u32(), "string").decode("utf-8")


def _records(buf: _Buf, *, partial_ok: bool) -> Iterator[McapSchema | McapChannel | McapMessage]:
    while buf.pos < len(buf.data):
        start = buf.pos
        op = buf.take(1, "record opcode")[0]
        length = buf.u64()
        if buf.pos + length > len(buf.data):
            if op == OP_CHUNK and partial_ok:
                yield from _chunk(buf.data[buf.pos :], buf.base + buf.pos, truncated=True)
            raise McapScanError(
                f"record (opcode 0x{op:02x}, {length} bytes) cut short", buf.base + start
            )
        body = _Buf(buf.take(length, "record"), buf.base + buf.pos - length)
        if op == OP_SCHEMA:
            yield McapSchema(
                body.u16(), body.string(), body.string(), body.take(body.u32(), "data")
            )
        elif op == OP_CHANNEL:
            yield McapChannel(body.u16(), body.u16(), body.string(), body.string())
        elif op == OP_MESSAGE:
            cid = body.u16()
            body.u32()  # sequence
            log_time = body.u64()
            body.u64()  # publish time
            yield McapMessage(cid, log_time, body.data[body.pos :])
        elif op == OP_CHUNK and partial_ok:
            yield from _chunk(body.data, body.base, truncated=False)
        elif op in (OP_DATA_END, OP_FOOTER):
            return


def _chunk(
    data: bytes, base: int, *, truncated: bool
) -> Iterator[McapSchema | McapChannel | McapMessage]:
    head = _Buf(data, base)
    head.u64(), head.u64(), head.u64(), head.u32()  # start, end, uncompressed size, crc
    compression = head.string()
    size = head.u64()
    payload = data[head.pos : head.pos + size]
    if compression == "":
        yield from _records(_Buf(payload, base + head.pos), partial_ok=False)
        return
    if truncated or len(payload) < size:
        raise McapScanError(f"{compression}-compressed chunk cut short", base)
    if compression == "zstd":
        from backports import zstd  # type: ignore[import-not-found,unused-ignore]

        raw = zstd.decompress(payload)
    elif compression == "lz4":
        import lz4.frame  # type: ignore[import-untyped,unused-ignore]

        raw = lz4.frame.decompress(payload)
    else:
        raise McapScanError(f"unknown chunk compression {compression!r}", base)
    yield from _records(_Buf(raw, base + head.pos), partial_ok=False)


def scan_mcap(path: Path) -> Iterator[McapSchema | McapChannel | McapMessage]:
    """Yield the schema, channel and message records of ``path`` in file order.

    Raises
    ------
    McapScanError
        At the first record that is cut short or malformed (after yielding every record
        before it), or when the file does not start with the MCAP magic.
    """
    data = path.read_bytes()
    if not data.startswith(MAGIC):
        raise McapScanError("not an MCAP file (bad magic)", 0)
    yield from _records(_Buf(data[len(MAGIC) :], len(MAGIC)), partial_ok=True)
