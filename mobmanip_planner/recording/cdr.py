"""CDR (XCDR1, little-endian) encoding of the recorded fields, and the ``rosbags`` typestore of
ROS 2 Jazzy that serialises and decodes every other message; simulated time in nanoseconds.

rosbags' generic serialiser costs ~20 us for a JointState; these hand-written encoders of the
primitive fields of the five hot message types cost a few us. test_recording.py checks the
messages built from them byte for byte against rosbags' serialize_cdr. Layout: encapsulation
``00 01 00 00``, every primitive aligned to its size measured from the end of the encapsulation
header; a sequence is a uint32 count, then its elements (no alignment when it is empty).
"""

from __future__ import annotations

import math
import struct
from typing import Any

import numpy as np

NS_PER_S = 1_000_000_000

_TYPESTORE = None


def typestore():
    """The shared ``rosbags`` typestore of ROS 2 Jazzy (built once, ~0.1 s)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        from rosbags.typesys import Stores, get_typestore

        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


def to_ns(t_s: float) -> int:
    """Simulated time ``t_s`` (s) as nanoseconds; ValueError unless finite and non-negative."""
    t = float(t_s)
    if not math.isfinite(t) or t < 0.0:
        raise ValueError(f"timestamp t_s={t_s!r} must be a finite, non-negative number of seconds")
    return int(round(t * NS_PER_S))


ENCAP = b"\x00\x01\x00\x00"
U32 = struct.Struct("<I")
TIME = struct.Struct("<iI")
I32X3 = struct.Struct("<iii")
F64X3 = struct.Struct("<3d")
F64X7 = struct.Struct("<7d")
F64X4 = struct.Struct("<4d")
F32X4 = struct.Struct("<4f")
ZEROS = bytes(8)


def pad(b: bytearray, n: int) -> None:
    # Offsets count from the end of the 4-byte encapsulation header.
    r = (len(b) - 4) % n
    if r:
        b += ZEROS[: n - r]


def put_str(b: bytearray, s: str) -> None:
    data = s.encode()
    r = len(b) & 3  # == (len(b) - 4) % 4
    if r:
        b += ZEROS[: 4 - r]
    b += U32.pack(len(data) + 1) + data + b"\x00"


_STR_CACHE: dict[str, bytes] = {}


def put_str_cached(b: bytearray, s: str) -> None:
    """:func:`put_str` for strings that recur (keys, names, states): encoded once."""
    enc = _STR_CACHE.get(s)
    if enc is None:
        data = s.encode()
        enc = U32.pack(len(data) + 1) + data + b"\x00"
        if len(_STR_CACHE) < 4096:
            _STR_CACHE[s] = enc
    r = len(b) & 3
    if r:
        b += ZEROS[: 4 - r]
    b += enc


def put_f64_seq(b: bytearray, arr: np.ndarray) -> None:
    pad(b, 4)
    n = arr.shape[0]
    b += U32.pack(n)
    if n:
        pad(b, 8)
        b += arr.tobytes()


def put_stamp(b: bytearray, ns: int) -> None:
    b += TIME.pack(ns // NS_PER_S, ns % NS_PER_S)


def as_f64(values: Any) -> np.ndarray:
    """Values as a contiguous little-endian float64 vector."""
    return np.ascontiguousarray(values, dtype="<f8").reshape(-1)
