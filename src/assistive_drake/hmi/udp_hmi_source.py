"""A network HMI: velocity and trigger from UDP packets, so an external process can drive a
real-time simulation (a real decoder, a joystick, ``assistive-drake hmi-send``).

Packet format (version 1): one UDP datagram of exactly 44 bytes, little-endian, no padding
(``struct`` format ``<4sBBHId3d``):

======  ======  ==========  ===========================================================
offset  size    type        field
======  ======  ==========  ===========================================================
0       4       bytes       magic ``b"ADHM"``
4       1       uint8       version = 1
5       1       uint8       flags: bit 0 = trigger (pressed); bits 1–7 must be 0
6       2       uint16      reserved, must be 0
8       4       uint32      sequence number: +1 per packet (wraps at 2³²)
12      8       float64     timestamp: the sender's clock, s (informative; finite)
20      24      3×float64   velocity vx, vy, vz of the TCP in the world frame, m/s
======  ======  ==========  ===========================================================

A packet is accepted if every field is as above, all numbers are finite, every velocity
component is within ±``max_speed_mps``, and its sequence number is newer than the last
accepted one (RFC 1982 serial-number arithmetic, so the wrap at 2³² is fine; the first
packet is always newer). Every other datagram is dropped and counted under one reason,
in this order: ``bad_size``, ``bad_magic``, ``bad_version``, ``bad_field`` (flags/reserved),
``non_finite``, ``out_of_range``, ``duplicate`` (the same sequence number again),
``out_of_order`` (older). The sender should send at a steady rate (e.g. 50 Hz) while a
velocity or a pressed trigger is to hold; see ``assistive-drake hmi-send``.
"""

# No `from __future__ import annotations`: UdpHmiParams is loaded from scenario YAML.
import dataclasses
import math
import socket
import struct

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..validation import check_number

__all__ = ["UdpHmiSource", "UdpHmiParams", "pack_packet", "parse_packet", "PACKET",
           "MAGIC", "VERSION", "DROP_REASONS", "DEFAULT_PORT"]

MAGIC = b"ADHM"
VERSION = 1
PACKET = struct.Struct("<4sBBHId3d")
DEFAULT_PORT = 47474
#: Why a datagram was dropped, in the order the checks are made; ``stats`` counts them.
DROP_REASONS = ("bad_size", "bad_magic", "bad_version", "bad_field", "non_finite",
                "out_of_range", "duplicate", "out_of_order")
_STATS = ("accepted",) + DROP_REASONS + ("stale",)
_MAX_DATAGRAM = 2048


def pack_packet(sequence: int, velocity, trigger: bool = False,
                timestamp: float = 0.0) -> bytes:
    """The datagram of one HMI sample (see the module docstring)."""
    v = [float(x) for x in velocity]
    if len(v) not in (2, 3):
        raise ValueError(f"pack_packet: velocity needs 2 or 3 components, got {len(v)}")
    v = (v + [0.0])[:3]
    return PACKET.pack(MAGIC, VERSION, 1 if trigger else 0, 0, int(sequence) & 0xFFFFFFFF,
                       float(timestamp), *v)


def parse_packet(data: bytes, max_speed_mps: float = math.inf):
    """(fields, None) for a well-formed datagram, else (None, reason). Never raises.

    fields = (sequence, timestamp, (vx, vy, vz), trigger). The sequence check is the
    receiver's (it needs the last accepted number), so it is not done here.
    """
    if len(data) != PACKET.size:
        return None, "bad_size"
    magic, version, flags, reserved, seq, stamp, vx, vy, vz = PACKET.unpack(data)
    if magic != MAGIC:
        return None, "bad_magic"
    if version != VERSION:
        return None, "bad_version"
    if flags & ~1 or reserved:
        return None, "bad_field"
    if not all(math.isfinite(x) for x in (stamp, vx, vy, vz)):
        return None, "non_finite"
    if max(abs(vx), abs(vy), abs(vz)) > max_speed_mps:
        return None, "out_of_range"
    return (seq, stamp, (vx, vy, vz), bool(flags & 1)), None


def _newer(seq: int, last: int) -> int:
    """+1 if seq is newer than last, 0 if equal, −1 if older (RFC 1982, 32 bits)."""
    diff = (seq - last) & 0xFFFFFFFF
    return 0 if diff == 0 else (1 if diff < 0x80000000 else -1)


@dataclasses.dataclass(frozen=True)
class UdpHmiParams:
    host: str = "127.0.0.1"
    """Address to bind (loopback by default; "0.0.0.0" listens on every interface)."""
    port: int = DEFAULT_PORT
    """UDP port to bind; 0 picks a free one (see :attr:`UdpHmiSource.port`)."""
    dims: int = 3
    """Velocity components output (the packet always carries three)."""
    timeout_s: float = 0.25
    """No accepted packet for this long (simulation time) ⇒ zero velocity, no trigger."""
    max_speed_mps: float = 0.5
    """Packets with a larger velocity component are dropped (``out_of_range``)."""
    bin_s: float = 0.02
    """The socket is drained every bin."""
    max_packets_per_bin: int = 10000
    """At most this many datagrams are read per bin (the rest wait for the next)."""
    receive_buffer_bytes: int = 1 << 20
    """SO_RCVBUF asked for, so a burst is not lost in the kernel."""

    def check(self, where: str = "UdpHmiParams", key: str = "") -> None:
        p = f"{key}." if key else ""
        check_number(where, f"{p}port", self.port, low=0, high=65535)
        if self.dims not in (2, 3):
            raise ValueError(f"{where}: {p}dims: expected 2 or 3, got {self.dims!r}")
        for name in ("timeout_s", "max_speed_mps", "bin_s"):
            check_number(where, f"{p}{name}", getattr(self, name), low=0.0, low_open=True)
        check_number(where, f"{p}max_packets_per_bin", self.max_packets_per_bin, low=1)
        check_number(where, f"{p}receive_buffer_bytes", self.receive_buffer_bytes, low=0)


class UdpHmiSource(LeafSystem):
    """Velocity and trigger received over UDP (packet format: module docstring).

    .. pydrake_system::

        name: UdpHmiSource
        output_ports:
        - velocity
        - trigger
        - stats
        - stale

    Every ``bin_s`` the (non-blocking) socket is drained: every datagram is parsed and
    checked; ``velocity`` becomes that of the newest accepted packet (its first ``dims``
    components) and ``trigger`` is 1 if any packet accepted in this bin had the trigger flag
    (a click between two bins is not lost), else 0. If no packet was accepted during the
    last ``timeout_s`` (simulation time: run the simulator at realtime rate 1), ``velocity``
    is zero and ``trigger`` 0. ``stats`` counts, since the start: accepted, each drop reason
    of :data:`DROP_REASONS`, and ``stale`` (bins output as stale after a packet had come).
    ``stale`` is 1 while no packet has been accepted for ``timeout_s`` (before the first, too).

    The socket is opened (bound) by the constructor and closed by :meth:`close` (or ``with``).
    The packets are outside the context: a run with this source is reproducible only up to
    what arrives when. Not scalar-convertible (it owns a socket).
    """

    STATS = _STATS

    def __init__(self, params: UdpHmiParams | None = None):
        super().__init__()
        self._params = params = params or UdpHmiParams()
        params.check()
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            if params.receive_buffer_bytes:
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF,
                                int(params.receive_buffer_bytes))
            sock.bind((params.host, int(params.port)))
        except OSError as e:
            sock.close()
            raise ValueError(f"UdpHmiSource: cannot bind UDP {params.host}:{params.port}: "
                             f"{e.strerror or e}") from None
        sock.setblocking(False)
        self._socket = sock
        self._buffer = bytearray(_MAX_DATAGRAM)
        d = params.dims
        self._v_state = self.DeclareDiscreteState(num_state_variables=d)
        self._trig_state = self.DeclareDiscreteState(num_state_variables=1)
        self._stats_state = self.DeclareDiscreteState(num_state_variables=len(_STATS))
        # [have a sequence number, last sequence number, time of the last accepted packet]
        self._internal = self.DeclareDiscreteState(vector=np.array([0.0, 0.0, -np.inf]))
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=params.bin_s, offset_sec=0.0,
                                                update=self._update)
        self._velocity = self.DeclareStateOutputPort(name="velocity", state_index=self._v_state)
        self._trigger = self.DeclareStateOutputPort(name="trigger",
                                                    state_index=self._trig_state)
        self._stats = self.DeclareStateOutputPort(name="stats", state_index=self._stats_state)
        self._stale = self.DeclareVectorOutputPort(
            name="stale", size=1, prerequisites_of_calc={self.xd_ticket()},
            calc=lambda context, out: out.SetAtIndex(0, float(
                context.get_time() - context.get_discrete_state(self._internal).get_value()[2]
                > params.timeout_s)))

    @property
    def params(self) -> UdpHmiParams:
        return self._params

    @property
    def port(self) -> int:
        """The bound UDP port (useful with ``port=0``)."""
        return self._socket.getsockname()[1]

    def close(self) -> None:
        self._socket.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def get_output_port_velocity(self):
        return self._velocity

    def get_output_port_trigger(self):
        return self._trigger

    def get_output_port_stats(self):
        return self._stats

    def get_output_port_stale(self):
        return self._stale

    def stats_dict(self, context) -> dict:
        """``stats`` of this system's context as {name: count}."""
        values = self._stats.Eval(context)
        return {name: int(v) for name, v in zip(_STATS, values)}

    def _receive(self):
        """Datagrams waiting on the socket (at most ``max_packets_per_bin``)."""
        out = []
        if self._socket.fileno() < 0:
            return out
        for _ in range(int(self._params.max_packets_per_bin)):
            try:
                n = self._socket.recv_into(self._buffer)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:  # e.g. ICMP errors surfacing on Linux: skip, keep draining
                continue
            out.append(bytes(self._buffer[:n]))
        return out

    def _update(self, context, discrete_state):
        p = self._params
        t = context.get_time()
        stats = context.get_discrete_state(self._stats_state).get_value().copy()
        have, last, t_last = context.get_discrete_state(self._internal).get_value()
        have, last = bool(have), int(last)
        v = context.get_discrete_state(self._v_state).get_value().copy()
        trigger = 0.0
        for data in self._receive():
            fields, reason = parse_packet(data, p.max_speed_mps)
            if fields is not None and have:
                order = _newer(fields[0], last)
                reason = None if order > 0 else ("duplicate" if order == 0 else "out_of_order")
            if reason is not None:
                stats[_STATS.index(reason)] += 1
                continue
            stats[0] += 1
            have, last, t_last = True, fields[0], t
            v = np.asarray(fields[2][:p.dims], dtype=float)
            trigger = max(trigger, 1.0 if fields[3] else 0.0)
        if t - t_last > p.timeout_s:
            if have and np.isfinite(t_last):
                stats[_STATS.index("stale")] += 1
            v, trigger = np.zeros(p.dims), 0.0
        discrete_state.get_mutable_vector(self._internal).SetFromVector(
            [1.0 if have else 0.0, float(last), t_last])
        discrete_state.get_mutable_vector(self._stats_state).SetFromVector(stats)
        discrete_state.get_mutable_vector(self._v_state).SetFromVector(v)
        discrete_state.get_mutable_vector(self._trig_state).SetAtIndex(0, trigger)
