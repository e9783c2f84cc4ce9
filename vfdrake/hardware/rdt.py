"""The ATI Net F/T's RDT (Raw Data Transfer) protocol over UDP, port 49152: pure codec.

Request (client -> sensor), 8 bytes, big-endian: uint16 header 0x1234, uint16 command
(``STOP`` 0, ``START_REALTIME`` 2 real-time streaming, ``SET_SOFTWARE_BIAS`` 0x42), uint32
sample count (0: stream until stopped).

Record (sensor -> client), 36 bytes, big-endian: uint32 rdt_sequence (one per UDP record sent),
uint32 ft_sequence (one per internal sample), uint32 status (0: healthy; any bit set is a
sensor fault), int32 Fx, Fy, Fz, Tx, Ty, Tz in counts. Force = counts / counts_per_force,
torque = counts / counts_per_torque (the sensor's calibration, on its web page and in its
``netftapi2.xml``).

Note the wire order is force first; vfdrake's wrenches are Drake's ``[tau; f]``
(:func:`wrench_of_counts` reorders).
"""

import dataclasses
import struct

PORT = 49152
HEADER = 0x1234
STOP = 0x0000
START_REALTIME = 0x0002
SET_SOFTWARE_BIAS = 0x0042
COMMANDS = (STOP, START_REALTIME, SET_SOFTWARE_BIAS)

_REQUEST = struct.Struct(">HHI")
_RECORD = struct.Struct(">III6i")
REQUEST_SIZE = _REQUEST.size  # 8
RECORD_SIZE = _RECORD.size  # 36
INT32_MAX = 2**31 - 1
SEQUENCE_MODULUS = 2**32


@dataclasses.dataclass(frozen=True)
class Request:
    """One RDT request: ``command`` (one of ``COMMANDS``) and ``sample_count`` (0: endless)."""

    command: int
    sample_count: int = 0


@dataclasses.dataclass(frozen=True)
class Record:
    """One RDT record as sent: sequences, status word and the six counts in wire order
    (Fx, Fy, Fz, Tx, Ty, Tz)."""

    rdt_sequence: int
    ft_sequence: int
    status: int
    counts: tuple[int, int, int, int, int, int]


def encode_request(command: int, sample_count: int = 0) -> bytes:
    """The 8-byte request; ValueError for an unknown command or a count outside uint32."""
    if command not in COMMANDS:
        raise ValueError(f"RDT command: expected one of {[hex(c) for c in COMMANDS]}, "
                         f"got {command!r}")
    if not 0 <= sample_count < SEQUENCE_MODULUS:
        raise ValueError(f"RDT sample_count: expected an integer in [0, 2**32 - 1], "
                         f"got {sample_count!r}")
    return _REQUEST.pack(HEADER, command, sample_count)


def decode_request(data: bytes) -> Request:
    """The request in ``data`` (exactly 8 bytes, header 0x1234); ValueError otherwise.
    An unknown command decodes (a server decides what to do with it)."""
    if len(data) != REQUEST_SIZE:
        raise ValueError(f"RDT request: expected {REQUEST_SIZE} bytes, got {len(data)}")
    header, command, sample_count = _REQUEST.unpack(data)
    if header != HEADER:
        raise ValueError(f"RDT request: expected header 0x1234, got {header:#06x}")
    return Request(command, sample_count)


def encode_record(rdt_sequence: int, ft_sequence: int, status: int,
                  counts: tuple[int, ...]) -> bytes:
    """The 36-byte record; ``counts`` are six int32 in wire order (Fx Fy Fz Tx Ty Tz)."""
    if len(counts) != 6:
        raise ValueError(f"RDT record counts: expected 6 integers, got {len(counts)}")
    return _RECORD.pack(rdt_sequence % SEQUENCE_MODULUS, ft_sequence % SEQUENCE_MODULUS,
                        status, *counts)


def unpack_record(data: bytes) -> tuple[int, ...]:
    """The record in ``data`` (exactly 36 bytes) as a flat tuple (rdt_sequence, ft_sequence,
    status, Fx, Fy, Fz, Tx, Ty, Tz): :func:`decode_record` without the object, for a
    receiver's hot loop; struct.error for another size."""
    return _RECORD.unpack(data)


def decode_record(data: bytes) -> Record:
    """The record in ``data`` (exactly 36 bytes); ValueError for another size."""
    if len(data) != RECORD_SIZE:
        raise ValueError(f"RDT record: expected {RECORD_SIZE} bytes, got {len(data)}")
    rdt_sequence, ft_sequence, status, *counts = _RECORD.unpack(data)
    return Record(rdt_sequence, ft_sequence, status, tuple(counts))


def wrench_of_counts(counts: tuple[int, ...], counts_per_force: float,
                     counts_per_torque: float) -> list[float]:
    """``[tau; f]`` (N*m, N) in the sensor frame from wire-order counts (Fx..Tz)."""
    return ([c / counts_per_torque for c in counts[3:]]
            + [c / counts_per_force for c in counts[:3]])


def counts_of_wrench(wrench: list[float], counts_per_force: float,
                     counts_per_torque: float) -> tuple[int, ...]:
    """Wire-order counts (Fx..Tz, rounded, clipped to int32) of ``[tau; f]`` (N*m, N): what
    a sensor sends; the inverse of :func:`wrench_of_counts` up to rounding."""
    raw = ([f * counts_per_force for f in wrench[3:]]
           + [t * counts_per_torque for t in wrench[:3]])
    return tuple(max(-INT32_MAX - 1, min(INT32_MAX, round(c))) for c in raw)


def sequence_gap(previous: int, current: int) -> int:
    """``current - previous`` modulo 2**32 as a signed step: 1 for the next record, > 1 when
    records were lost between, <= 0 for a repeated or out-of-order record."""
    step = (current - previous) % SEQUENCE_MODULUS
    return step - SEQUENCE_MODULUS if step >= SEQUENCE_MODULUS // 2 else step
