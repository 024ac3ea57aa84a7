"""Read a recorded run back (:func:`read_run`), also a file without its summary: a writer that
crashed or was killed, a truncated or damaged file is read with ``mcap``'s stream reader up to
the damage (:func:`scan_mcap`), and one line says what was lost (:func:`read_run_report`)."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

from .cdr import NS_PER_S, typestore

MCAP_MAGIC = b"\x89MCAP0\r\n"


class RecordingError(ValueError):
    """A file that is not a readable recording (empty, not MCAP, nothing recoverable)."""


def read_run(
    path: str | os.PathLike, topics: Iterable[str] | None = None
) -> dict[str, list[tuple[float, object]]]:
    """Read a recorded run: ``{topic: [(t_s, msg), ...]}`` in log-time order.

    Messages are decoded with the definitions embedded in the file (``rosbags``
    ``AnyReader``), so fields are attributes named as in the ``.msg`` files
    (``msg.position``, ``msg.header.stamp.sec``); numeric arrays come back as numpy arrays.
    ``path`` is a bare ``.mcap`` file or a rosbag2 directory with ``metadata.yaml``.
    ``topics`` restricts the result to those topics. A file without its summary (a writer
    that crashed or was killed) is salvaged: see :func:`read_run_report`, which also says
    what was lost. An empty or non-MCAP file raises :class:`RecordingError`.
    """
    return read_run_report(path, topics)[0]


@dataclass
class McapScan:
    """What a stream scan of an MCAP file recovered (:func:`scan_mcap`)."""

    path: Path
    complete: bool  # summary and footer present: nothing lost
    schemas: dict = field(default_factory=dict)  # id -> mcap Schema record
    channels: dict = field(default_factory=dict)  # id -> mcap Channel record
    messages: list = field(default_factory=list)  # mcap Message records, log-time order
    size_bytes: int = 0
    readable_bytes: int = 0  # bytes up to the end of the last complete record
    problem: str = ""  # why the scan stopped early
    damaged_chunks: int = 0  # chunks that could not be decompressed (skipped)
    footer: bool = False  # the file ends with its footer (the writer finished)

    @property
    def lost(self) -> str:
        """One line on what is missing ('' for a complete file)."""
        if self.complete:
            return ""
        span = ""
        if self.messages:
            span = f" up to t = {self.messages[-1].log_time / NS_PER_S:.3f} s"
        damaged = f", {self.damaged_chunks} damaged chunk(s) skipped" if self.damaged_chunks else ""
        what = (
            "damaged recording"
            if self.footer
            else "incomplete recording (no summary: the writer did not finish; " + self.problem + ")"
        )
        return (
            f"{self.path}: {what}; "
            f"recovered {len(self.messages)} messages{span}{damaged}, "
            f"{self.size_bytes - self.readable_bytes} trailing bytes unreadable"
        )


def _check_magic(path: Path) -> int:
    """Size of the file; :class:`RecordingError` when it is empty or not MCAP."""
    try:
        size = path.stat().st_size
        with open(path, "rb") as f:
            head = f.read(len(MCAP_MAGIC))
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if size == 0:
        raise RecordingError(f"{path}: empty file, not an MCAP recording")
    if head != MCAP_MAGIC[: len(head)] or len(head) < len(MCAP_MAGIC):
        if head == MCAP_MAGIC[: len(head)]:
            raise RecordingError(f"{path}: only {size} bytes, nothing recorded")
        raise RecordingError(f"{path}: not an MCAP file (starts with {head[:8]!r})")
    return size


check_mcap_file = _check_magic
"""``check_mcap_file(path) -> size``: :class:`RecordingError` unless the file starts as an MCAP file."""


def scan_mcap(path: str | os.PathLike) -> McapScan:
    """Read every record an MCAP file still holds, in file order, with ``mcap``'s stream reader
    (no summary needed): a crashed or truncated file yields what precedes the damage."""
    from mcap.records import Channel, Chunk, Footer, Message, Schema
    from mcap.stream_reader import StreamReader, breakup_chunk

    path = Path(path)
    size = _check_magic(path)
    scan = McapScan(path=path, complete=False, size_bytes=size)

    def take(record) -> None:
        if isinstance(record, Message):
            scan.messages.append(record)
        elif isinstance(record, Schema):
            scan.schemas[record.id] = record
        elif isinstance(record, Channel):
            scan.channels[record.id] = record

    with open(path, "rb") as f:
        reader = StreamReader(f, emit_chunks=True, record_size_limit=size)
        try:
            for record in reader.records:
                if isinstance(record, Chunk):
                    try:  # a damaged chunk (bad compression, CRC) is skipped, not the rest
                        inner = breakup_chunk(record, validate_crc=True)
                    except Exception:  # noqa: BLE001
                        scan.damaged_chunks += 1
                        inner = ()
                    for item in inner:
                        take(item)
                elif isinstance(record, Footer):
                    scan.complete = scan.footer = True
                else:
                    take(record)
                scan.readable_bytes = f.tell()
        except Exception as exc:  # noqa: BLE001 - damage to the record stream ends the scan; what came before is kept
            scan.problem = f"stopped at byte {scan.readable_bytes}: {type(exc).__name__}"
    if scan.complete and not scan.damaged_chunks:
        scan.readable_bytes = size
    elif not scan.problem:
        scan.problem = (
            f"{scan.damaged_chunks} damaged chunk(s) skipped" if scan.damaged_chunks else "no footer"
        )
    scan.complete = scan.complete and not scan.damaged_chunks
    scan.messages.sort(key=lambda m: m.log_time)
    return scan


def read_run_report(
    path: str | os.PathLike, topics: Iterable[str] | None = None
) -> tuple[dict[str, list[tuple[float, object]]], str]:
    """:func:`read_run` and one line on what was lost ('' when the file is complete)."""
    path = Path(path)
    wanted = None if topics is None else set(topics)
    if path.is_dir():
        if not (path / "metadata.yaml").is_file():
            raise RecordingError(f"{path}: a directory without metadata.yaml is not a rosbag2 bag")
        return _read_any(path, wanted), ""
    _check_magic(path)
    try:
        return _read_any(path, wanted), ""
    except Exception:  # noqa: BLE001 - no summary or a damaged index: salvage with the stream reader
        pass
    scan = scan_mcap(path)
    out: dict[str, list[tuple[float, object]]] = {}
    channels = {cid: ch for cid, ch in scan.channels.items() if wanted is None or ch.topic in wanted}
    for ch in channels.values():
        out.setdefault(ch.topic, [])
    ts = typestore()
    skipped: dict[str, int] = {}
    for message in scan.messages:
        ch = channels.get(message.channel_id)
        if ch is None:
            continue
        schema = scan.schemas.get(ch.schema_id)
        typename = schema.name if schema is not None else ""
        try:
            msg = ts.deserialize_cdr(bytes(message.data), typename)
        except Exception:  # noqa: BLE001 - unknown type or damaged bytes
            skipped[ch.topic] = skipped.get(ch.topic, 0) + 1
            continue
        out[ch.topic].append((message.log_time / NS_PER_S, msg))
    lost = scan.lost
    if skipped:
        lost += "; undecodable: " + ", ".join(f"{t} {n}" for t, n in sorted(skipped.items()))
    if not scan.messages and not scan.complete:
        raise RecordingError(f"{lost}: nothing to read")
    return out, lost


def _read_any(path: Path, wanted) -> dict[str, list[tuple[float, object]]]:
    from rosbags.highlevel import AnyReader

    out: dict[str, list[tuple[float, object]]] = {}
    with AnyReader([path], default_typestore=typestore()) as reader:
        conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
        for c in conns:
            out.setdefault(c.topic, [])
        if not conns:
            return out
        deserialize = reader.deserialize
        for conn, ns, raw in reader.messages(connections=conns):
            out[conn.topic].append((ns / NS_PER_S, deserialize(raw, conn.msgtype)))
    return out
