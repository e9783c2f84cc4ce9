"""Config of the ATI Net F/T receiver (``vfdrake.hardware.NetFTReceiver``, RDT over UDP), of the
LCM ``lcmt_force_torque`` receiver, which shares its health rules, and of the faults the
simulated Net F/T (``RdtServer``) injects.

Example (a scenario's YAML)::

    netft:
      address: 192.168.1.1
      counts_per_force: 1000000
      counts_per_torque: 1000000
"""

import dataclasses
import ipaddress

from vfdrake.config.checked import Checked, check_ranges, field_path
from vfdrake.config.limits import MAX_DURATION
from vfdrake.config.timing import CONTROLLER_PERIOD
from vfdrake.core.checks import (
    is_real,
    require,
    require_choice,
    require_int,
    require_number,
    require_period,
)

RDT_PORT = 49152
"""The Net F/T's RDT port (ATI's manual; the sensor listens on it, not configurable there)."""

MAX_COUNTS = 2**31 - 1
"""The largest magnitude an int32 count can carry."""

NETFT_RANGES = {
    "counts_per_force": (1.0, 1e9, "counts/N"),
    "counts_per_torque": (1.0, 1e9, "counts/(N*m)"),
    "stale_timeout": (1e-3, 10.0, "s"),
    "lost_window": (0.01, 60.0, "s"),
    "max_lost_share": (0.0, 1.0, ""),
}
"""NetFTParams' number fields -> (low, high, unit)."""


@dataclasses.dataclass
class NetFTParams(Checked):
    """Where the Net F/T is, its calibration, and when its data count as unhealthy.

    Args:
        address: the sensor's IPv4 address (ATI's factory default 192.168.1.1); 127.0.0.1
            for the rehearsal's simulated sensor.
        port: the sensor's RDT port, an integer in [1, 65535] (49152 on every Net F/T).
        bind_address: the local IPv4 address the receiver's socket binds; "" (default): 127.0.0.1
            when ``address`` is a loopback address, else all interfaces (0.0.0.0).
        local_port: the local UDP port, an integer in [0, 65535]; 0: any free port.
        counts_per_force: counts per N, in [1, 1e9] (the sensor's calibration, "Counts per
            Force" on its web page; 1000000 is ATI's usual setting for N, est: check yours).
        counts_per_torque: counts per N*m, in [1, 1e9] ("Counts per Torque"; 1000000 is ATI's
            usual setting for N*m, est: check yours).
        saturation_counts: a record any of whose six counts has this magnitude or more counts
            as saturated, an integer in [1, 2**31 - 1] (default 2**31 - 1: only a pinned
            int32; set it to the calibration's range in counts, e.g. 145 N x counts_per_force
            for a mini45's Fx, est).
        period: the receiver's tick, s, in [1e-5, 1] s (the controller's 200 Hz by default).
        stale_timeout: STALE when no record arrived for this long, s, in [1e-3, 10] s
            (est: 50 ms, ten controller ticks; the sensor streams at up to 7 kHz).
        lost_window: the window over which lost records are counted, s, in [0.01, 60] s
            (0.5 s as issue 21 states).
        max_lost_share: RECORDS_LOST when more than this share of the records the window
            should have held were lost, in [0, 1] (est).
        max_records_per_tick: the most records one tick reads (the loop is bounded; the rest
            wait for the next tick), an integer in [1, 100000].
    """

    address: str = "192.168.1.1"
    port: int = RDT_PORT
    bind_address: str = ""
    local_port: int = 0
    counts_per_force: float = 1e6
    counts_per_torque: float = 1e6
    saturation_counts: int = MAX_COUNTS
    period: float = CONTROLLER_PERIOD
    stale_timeout: float = 0.05
    lost_window: float = 0.5
    max_lost_share: float = 0.1
    max_records_per_tick: int = 4096

    def check(self, path):
        require_ipv4(field_path(path, "address"), self.address)
        if self.bind_address != "":
            require_ipv4(field_path(path, "bind_address"), self.bind_address)
        require_int(field_path(path, "port"), self.port, 1, 65535)
        require_int(field_path(path, "local_port"), self.local_port, 0, 65535)
        check_ranges(self, path, NETFT_RANGES)
        require_int(field_path(path, "saturation_counts"), self.saturation_counts, 1,
                    MAX_COUNTS)
        require_period(field_path(path, "period"), self.period)
        require_int(field_path(path, "max_records_per_tick"), self.max_records_per_tick, 1,
                    100000)

    def local_bind_address(self) -> str:
        """The address the receiver binds (``bind_address``, or the automatic choice)."""
        if self.bind_address:
            return self.bind_address
        return "127.0.0.1" if ipaddress.IPv4Address(self.address).is_loopback else "0.0.0.0"


def require_ipv4(field: str, value) -> None:
    """Raises ``'<field>: expected an IPv4 address such as 192.168.1.1, got <value>'``."""
    try:
        ok = isinstance(value, str) and bool(ipaddress.IPv4Address(value).packed)
    except ValueError:
        ok = False
    require(ok, field, "an IPv4 address such as 192.168.1.1", value)


RDT_FAULT_KINDS = ("drop", "delay", "freeze", "status", "saturate")


@dataclasses.dataclass
class RdtFaultParams(Checked):
    """One fault the simulated Net F/T (``vfdrake.hardware.RdtServer``) injects into the
    records it would send in ``[start, start + duration)`` (s since streaming started).

    Kinds:
        drop: a share ``value`` in (0, 1] of the records is not sent (1: all; otherwise a
            seeded random choice); ``rdt_sequence`` still advances, as when the network
            loses them.
        delay: each record is sent ``value`` s late, in order (a congested link).
        freeze: ``rdt_sequence`` stops advancing (records keep coming, all repeats).
        status: the status word is ``value`` (a non-zero integer: a sensor fault).
        saturate: every count is pinned at the int32 limit of its sign.

    Args:
        kind: one of "drop", "delay", "freeze", "status", "saturate".
        start: when the fault begins, s, in [0, 3600].
        duration: how long it lasts, s, in (0, 3600].
        value: the share dropped, in (0, 1]; the delay, s, in (0, 10]; the status word, an
            integer in [1, 2**32 - 1]; unused by "freeze" and "saturate".
    """

    kind: str = "drop"
    start: float = 0.0
    duration: float = 0.1
    value: float = 1.0

    def check(self, path):
        require_choice(field_path(path, "kind"), self.kind, RDT_FAULT_KINDS)
        require_number(field_path(path, "start"), self.start, 0.0, MAX_DURATION, "s")
        require_number(field_path(path, "duration"), self.duration, 0.0, MAX_DURATION, "s",
                       open_low=True)
        value = field_path(path, "value")
        if self.kind == "drop":
            require_number(value, self.value, 0.0, 1.0, open_low=True)
        elif self.kind == "delay":
            require_number(value, self.value, 0.0, 10.0, "s", open_low=True)
        elif self.kind == "status":
            require(is_real(self.value) and float(self.value).is_integer()
                    and 1 <= self.value < 2**32, value,
                    "a status word, an integer in [1, 2**32 - 1]", self.value)

    def active(self, t: float) -> bool:
        """Whether the fault acts at ``t`` (s since streaming started)."""
        return self.start <= t < self.start + self.duration
