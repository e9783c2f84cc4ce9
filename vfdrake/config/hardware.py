"""Config of the hardware station (``vfdrake run SCENARIO --hardware``): a scenario's
``hardware:`` field, in the spirit of manipulation's ``lcm_buses`` and ``model_drivers``.

The LCM buses are named, each with an explicit URL (never LCM's default multicast by
omission); the arm's driver names one of them, its channels and its command mode; the F/T
source is the ATI Net F/T (RDT over UDP) or an ``lcmt_force_torque`` channel on a bus; the
real-time section gives the loop's budget and the ages that latch a fault.
"""

import dataclasses
import re
import typing

from vfdrake.config.checked import Checked, field_path
from vfdrake.config.limits import MAX_DURATION
from vfdrake.config.netft import NetFTParams
from vfdrake.config.sensing import ToolParams
from vfdrake.config.timing import CONTROLLER_PERIOD
from vfdrake.core.checks import require, require_choice, require_int, require_number

LCM_SCHEMES = ("memq", "tcpq", "udpm")
"""LCM providers a bus URL may name: in-process queue, TCP through a relay, UDP multicast."""

ARM_DRIVERS = ("", "iiwa", "panda")
"""ArmDriverParams.kind: none ("", a scenario for simulation only), Drake's iiwa LCM driver
(lcmt_iiwa_*), Franka's Panda through Drake's lcmt_panda_* bridge."""

CONTROL_MODES = ("position", "velocity")
"""ArmDriverParams.control_mode: the command the arm is sent (velocity: the Panda only)."""

FT_SOURCES = ("netft", "lcm")
"""FTSourceParams.kind: the ATI Net F/T over UDP (RDT), or lcmt_force_torque on a bus."""

DEFAULT_CHANNELS = {"iiwa": ("IIWA_STATUS", "IIWA_COMMAND"),
                    "panda": ("PANDA_STATUS", "PANDA_COMMAND")}
"""kind -> (status, command) channels, as Drake's drivers name them by default."""

_HOST_PORT = re.compile(r"^(?P<host>[A-Za-z0-9.\-]+):(?P<port>[0-9]{1,5})(\?.*)?$")


def lcm_url_problem(url: object) -> str | None:
    """Why ``url`` is not an LCM URL vfdrake accepts ("memq://", "tcpq://HOST:PORT",
    "udpm://GROUP:PORT[?ttl=N]"), or None when it is one."""
    if not isinstance(url, str) or "://" not in url:
        return "no '<provider>://' prefix"
    scheme, rest = url.split("://", 1)
    if scheme not in LCM_SCHEMES:
        return f"unknown provider {scheme!r}"
    if scheme == "memq":
        return None if rest == "" else "memq:// takes no address"
    match = _HOST_PORT.match(rest)
    if match is None or not 0 < int(match["port"]) < 65536:
        return "no HOST:PORT with a port in [1, 65535]"
    return None


@dataclasses.dataclass
class LcmBusParams(Checked):
    """One LCM bus (pydrake's ``DrakeLcm(lcm_url)``).

    Args:
        lcm_url: the bus's URL, explicit: ``memq://`` (both ends in one process),
            ``tcpq://127.0.0.1:PORT`` (two processes through a relay such as
            ``vfdrake.hardware.tcpq_relay``) or ``udpm://239.255.76.67:7667?ttl=0`` (the
            lab's multicast, what drake-iiwa-driver and Drake's Panda bridge use).
    """

    lcm_url: str = "memq://"

    def check(self, path):
        problem = lcm_url_problem(self.lcm_url)
        require(problem is None, field_path(path, "lcm_url"),
                f"an LCM URL memq://, tcpq://HOST:PORT or udpm://GROUP:PORT ({problem})",
                self.lcm_url)


@dataclasses.dataclass
class ArmDriverParams(Checked):
    """The arm's LCM driver: which messages, on which bus and channels, in which mode.

    Args:
        kind: "iiwa" (drake-iiwa-driver's lcmt_iiwa_status / lcmt_iiwa_command, status at
            200 Hz), "panda" (Drake's Franka bridge, lcmt_panda_status / lcmt_panda_command),
            or "" (the default: none; ``--hardware`` then refuses the scenario).
        lcm_bus: the name of the bus in ``hardware.lcm_buses`` the driver is on.
        status_channel: the LCM channel of the arm's status; "" (default): Drake's,
            IIWA_STATUS or PANDA_STATUS.
        command_channel: the LCM channel of the commands; "" (default): Drake's,
            IIWA_COMMAND or PANDA_COMMAND.
        control_mode: "position" (the default; the joint velocity command integrated into
            a position command each tick, never farther than ``max_position_step`` from the
            measured position) or "velocity" (the Panda only: joint velocities sent as
            they are).
        max_position_step: rad: the largest distance of a position command from the
            measured position, per joint, in (0, 0.1] rad (0.01 rad at 200 Hz allows
            2 rad/s of command lead; est).
        status_timeout: s: robot status older than this latches STALE_ROBOT_STATUS, in
            [0.005, 1] s (default 0.05 s, ten status periods; est).
    """

    kind: str = ""
    lcm_bus: str = "default"
    status_channel: str = ""
    command_channel: str = ""
    control_mode: str = "position"
    max_position_step: float = 0.01
    status_timeout: float = 0.05

    def check(self, path):
        require_choice(field_path(path, "kind"), self.kind, ARM_DRIVERS)
        for name in ("lcm_bus", "status_channel", "command_channel"):
            require(isinstance(getattr(self, name), str), field_path(path, name), "a string",
                    getattr(self, name))
        require_choice(field_path(path, "control_mode"), self.control_mode, CONTROL_MODES)
        require(self.control_mode == "position" or self.kind == "panda",
                field_path(path, "control_mode"),
                "'position' for the iiwa (its driver takes positions)", self.control_mode)
        require_number(field_path(path, "max_position_step"), self.max_position_step, 0.0,
                       0.1, "rad", open_low=True)
        require_number(field_path(path, "status_timeout"), self.status_timeout, 0.005, 1.0,
                       "s")

    def channels(self) -> tuple[str, str]:
        """(status, command) channels, Drake's defaults for the kind where not given."""
        status, command = DEFAULT_CHANNELS[self.kind]
        return self.status_channel or status, self.command_channel or command


@dataclasses.dataclass
class FTSourceParams(Checked):
    """Where the hardware station's F/T wrench comes from (``robot.wrench_source:
    ft_sensor``).

    Args:
        kind: "netft" (the ATI Net F/T over UDP, RDT protocol; ``netft`` gives its address
            and calibration: NetFTParams) or "lcm" (Drake's lcmt_force_torque on ``lcm_bus`` /
            ``lcm_channel``, for a lab that bridges its sensor onto LCM).
        netft: NetFTParams of the "netft" source: the sensor's address, calibration
            (counts per N and per N*m) and health rules.
        lcm_bus: the bus of the "lcm" source, a name in ``hardware.lcm_buses``.
        lcm_channel: the "lcm" source's channel.
        keep_sensor_bias: False (the default): bias the reading at rest at start-up
            (``preprocessing.bias_time``); True: keep the sensor's own bias (no start-up
            bias).
        tool: the identified tool beyond the sensor (ToolParams: mass, kg, and centre of
            mass in S, m; from ``vfdrake.identify_tool`` on your handle), whose weight the
            preprocessing takes off at each orientation; null (the default): the scenario
            model's tool (``RobotModel.tool_params``).
    """

    kind: str = "netft"
    netft: NetFTParams = dataclasses.field(default_factory=NetFTParams)
    lcm_bus: str = "default"
    lcm_channel: str = "FT_SENSOR"
    keep_sensor_bias: bool = False
    tool: typing.Optional[ToolParams] = None  # Optional, not "| None": the YAML loader reads it

    def check(self, path):
        require_choice(field_path(path, "kind"), self.kind, FT_SOURCES)
        for name in ("lcm_bus", "lcm_channel"):
            value = getattr(self, name)
            require(isinstance(value, str) and value != "", field_path(path, name),
                    "a non-empty string", value)
        require(isinstance(self.keep_sensor_bias, bool), field_path(path, "keep_sensor_bias"),
                "true or false", self.keep_sensor_bias)


@dataclasses.dataclass
class RealtimeParams(Checked):
    """The real-time loop's budget and the waits of a hardware session.

    Args:
        deadline: s: a tick whose command is sent later than this after its due time is a
            deadline miss, in [1e-4, 0.1] s (default 0.005 s, one controller period).
        max_consecutive_misses: this many deadline misses in a row latch MISSED_DEADLINES,
            an integer in [1, 1000] (default 3).
        startup_timeout: s: how long to wait for the first robot status and F/T record
            before giving up (exit 1), in [0.1, 3600] s (default 5 s).
        spin: s before each tick's due time that the loop busy-waits (pumping LCM) instead
            of sleeping, in [0, 0.005] s (default 0: it sleeps to the tick). Spinning keeps
            the controller's core awake and its caches warm, which shortens the tick, at
            the cost of that share of a core (0.005: all of it); README "Real time,
            measured" has the figures.
        warm_period: s between the ticks of a warm twin (vfdrake.hardware.warm_twin: the
            same station on a private bus, fed the arm's newest status) while the loop
            spins before a tick, in [0, 0.005] s (default 0: no twin); it needs ``spin``
            greater than ``warm_guard``. Ticking it keeps the controller's code in the
            caches that a pause loses.
        warm_guard: s before a tick's due time after which no twin tick starts, in [0,
            0.005] s (default 0.001 s: more than a warm twin tick takes).
        prime_lead: s before a tick's due time at which the loop computes the controller's
            tick once ahead of time on the session's own Context (HardwareStation.Prime:
            nothing changes, nothing is sent), so that the tick finds the controller's data
            in the caches too, in [0, 0.005] s (default 0: never); it needs ``spin`` at
            least as long, and with a warm twin at most ``warm_guard`` (the twin's last
            tick comes first).
    """

    deadline: float = 0.005
    max_consecutive_misses: int = 3
    startup_timeout: float = 5.0
    spin: float = 0.0
    warm_period: float = 0.0
    warm_guard: float = 0.001
    prime_lead: float = 0.0

    def check(self, path):
        require_number(field_path(path, "deadline"), self.deadline, 1e-4, 0.1, "s")
        require_int(field_path(path, "max_consecutive_misses"), self.max_consecutive_misses,
                    1, 1000)
        require_number(field_path(path, "startup_timeout"), self.startup_timeout, 0.1,
                       MAX_DURATION, "s")
        require_number(field_path(path, "spin"), self.spin, 0.0, CONTROLLER_PERIOD, "s")
        for name in ("warm_period", "warm_guard", "prime_lead"):
            require_number(field_path(path, name), getattr(self, name), 0.0,
                           CONTROLLER_PERIOD, "s")
        require(self.warm_period == 0.0 or self.spin > self.warm_guard,
                field_path(path, "warm_period"),
                f"0, or spin greater than warm_guard ({self.warm_guard:g} s: the warm twin "
                "ticks while the loop spins)", self.warm_period)
        require(self.prime_lead <= self.spin, field_path(path, "prime_lead"),
                f"at most spin ({self.spin:g} s: the loop primes while it spins)",
                self.prime_lead)
        require(self.warm_period == 0.0 or self.prime_lead <= self.warm_guard,
                field_path(path, "prime_lead"),
                f"at most warm_guard ({self.warm_guard:g} s: the warm twin's last tick comes "
                "before the prime)", self.prime_lead)


@dataclasses.dataclass
class HardwareParams(Checked):
    """A scenario's real robot and sensor (``vfdrake run SCENARIO --hardware``).

    Args:
        lcm_buses: bus name -> LcmBusParams; by default one bus "default" on ``memq://``.
        arm_driver: ArmDriverParams, the arm's LCM driver (none by default: set ``kind``).
        ft: FTSourceParams, the F/T sensor's source.
        realtime: RealtimeParams, the loop's budget and the start-up wait.
    """

    lcm_buses: dict[str, LcmBusParams] = dataclasses.field(
        default_factory=lambda: {"default": LcmBusParams()})
    arm_driver: ArmDriverParams = dataclasses.field(default_factory=ArmDriverParams)
    ft: FTSourceParams = dataclasses.field(default_factory=FTSourceParams)
    realtime: RealtimeParams = dataclasses.field(default_factory=RealtimeParams)

    def check(self, path):
        buses = self.lcm_buses
        require(isinstance(buses, dict) and buses, field_path(path, "lcm_buses"),
                "a mapping of bus names to {lcm_url: ...}", buses)
        for name, bus in buses.items():
            require(isinstance(bus, LcmBusParams), field_path(path, f"lcm_buses.{name}"),
                    "{lcm_url: ...}", bus)
            bus.check(field_path(path, f"lcm_buses.{name}"))
        for owner, bus in (("arm_driver", self.arm_driver.lcm_bus), ("ft", self.ft.lcm_bus)):
            if owner == "ft" and self.ft.kind != "lcm":
                continue
            require(bus in buses, field_path(path, f"{owner}.lcm_bus"),
                    f"one of hardware.lcm_buses ({', '.join(sorted(buses))})", bus)

    def require_arm_driver(self, path: str = "hardware") -> None:
        """ValueError naming ``hardware.arm_driver.kind`` unless the arm has a driver."""
        require(self.arm_driver.kind != "", field_path(path, "arm_driver.kind"),
                "'iiwa' or 'panda' (the arm's LCM driver; --hardware needs one)",
                self.arm_driver.kind)
