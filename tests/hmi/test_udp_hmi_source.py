"""UdpHmiSource over a real loopback socket: valid packets drive it, hostile ones are
dropped and counted, silence times out to zero."""

import math
import socket
import struct

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from assistive_drake.hmi import UdpHmiParams, UdpHmiSource, pack_packet, parse_packet
from assistive_drake.hmi.udp_hmi_source import DROP_REASONS, MAGIC, PACKET


class Rig:
    """A source bound to 127.0.0.1:0, its context, and a sending socket."""

    def __init__(self, **kw):
        self.src = UdpHmiSource(UdpHmiParams(host="127.0.0.1", port=0, **kw))
        self.ctx = self.src.CreateDefaultContext()
        self.tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.addr = ("127.0.0.1", self.src.port)
        self.k = 0

    def send(self, *datagrams):
        for d in datagrams:
            self.tx.sendto(d, self.addr)

    def step(self, n=1):
        for _ in range(n):
            self.ctx.SetTime(self.k * self.src.params.bin_s)
            self.ctx.SetDiscreteState(self.src.EvalUniquePeriodicDiscreteUpdate(self.ctx))
            self.k += 1
        return (self.src.get_output_port_velocity().Eval(self.ctx).copy(),
                self.src.get_output_port_trigger().Eval(self.ctx)[0],
                self.src.stats_dict(self.ctx))

    def close(self):
        self.tx.close()
        self.src.close()


@pytest.fixture
def rig():
    r = Rig()
    yield r
    r.close()


def test_ports_and_packet_layout(rig):
    src = rig.src
    assert [src.get_output_port(i).get_name() for i in range(src.num_output_ports())] == [
        "velocity", "trigger", "stats", "stale"]
    assert src.get_output_port_stats().size() == len(UdpHmiSource.STATS)
    assert src.get_output_port_stale().size() == 1
    assert PACKET.size == 44
    data = pack_packet(7, [0.1, -0.2, 0.3], True, 12.5)
    assert data[:4] == b"ADHM" and data[4] == 1 and data[5] == 1
    assert struct.unpack_from("<I", data, 8)[0] == 7
    assert struct.unpack_from("<d", data, 12)[0] == 12.5
    assert struct.unpack_from("<3d", data, 20) == (0.1, -0.2, 0.3)


def test_valid_packets_drive_the_output(rig):
    v, trig, stats = rig.step()
    np.testing.assert_array_equal(v, 0.0)  # nothing yet
    rig.send(pack_packet(1, [0.1, 0.0, -0.05], True))
    v, trig, stats = rig.step()
    np.testing.assert_allclose(v, [0.1, 0.0, -0.05])
    assert trig == 1.0 and stats["accepted"] == 1
    # Two packets in one bin: the newest velocity, the trigger of either.
    rig.send(pack_packet(2, [0.0, 0.2, 0.0], True), pack_packet(3, [0.0, 0.1, 0.0], False))
    v, trig, _ = rig.step()
    np.testing.assert_allclose(v, [0.0, 0.1, 0.0])
    assert trig == 1.0
    rig.send(pack_packet(4, [0.0, 0.1, 0.0], False))
    v, trig, _ = rig.step()
    assert trig == 0.0
    # No packet: the velocity holds until the timeout…
    v, _, _ = rig.step(5)
    np.testing.assert_allclose(v, [0.0, 0.1, 0.0])


def test_timeout_gives_zero_velocity_and_no_trigger(rig):
    def stale():
        return rig.src.get_output_port_stale().Eval(rig.ctx)[0]
    assert stale() == 1.0                        # nothing has come yet
    rig.send(pack_packet(1, [0.2, 0.2, 0.2], True))
    v, trig, _ = rig.step()
    assert trig == 1.0 and stale() == 0.0
    timeout_bins = int(round(rig.src.params.timeout_s / rig.src.params.bin_s))
    v, trig, stats = rig.step(timeout_bins)      # exactly the timeout: still held
    np.testing.assert_allclose(v, 0.2)
    assert stale() == 0.0
    v, trig, stats = rig.step()                  # beyond it: zero
    np.testing.assert_array_equal(v, 0.0)
    assert trig == 0.0 and stats["stale"] == 1 and stale() == 1.0
    rig.send(pack_packet(2, [0.0, 0.0, 0.1]))    # it comes back with the next packet
    v, _, _ = rig.step()
    np.testing.assert_allclose(v, [0, 0, 0.1])
    assert stale() == 0.0


def test_sequence_numbers_wrap(rig):
    rig.send(pack_packet(2**32 - 1, [0.1, 0, 0]))
    rig.step()
    rig.send(pack_packet(0, [0.2, 0, 0]), pack_packet(2**32 - 2, [0.3, 0, 0]))
    v, _, stats = rig.step()
    np.testing.assert_allclose(v, [0.2, 0, 0])
    assert stats["accepted"] == 2 and stats["out_of_order"] == 1


def hostile(rng, reason, seq_last):
    """One datagram that must be dropped for ``reason``."""
    if reason == "bad_size":
        n = int(rng.choice([0, 1, 43, 45, 88, 1500, int(rng.integers(2, 44))]))
        return rng.bytes(n)
    base = [MAGIC, 1, 0, 0, (seq_last + 1) & 0xFFFFFFFF, 0.0, 0.01, 0.0, 0.0]
    if reason == "bad_magic":
        base[0] = rng.bytes(4).replace(b"A", b"B")
    elif reason == "bad_version":
        base[1] = int(rng.integers(2, 256))
    elif reason == "bad_field":
        if rng.random() < 0.5:
            base[2] = int(rng.integers(2, 256))
        else:
            base[3] = int(rng.integers(1, 65536))
    elif reason == "non_finite":
        base[int(rng.integers(5, 9))] = float(rng.choice([np.nan, np.inf, -np.inf]))
    elif reason == "out_of_range":
        base[int(rng.integers(6, 9))] = float(rng.choice([-1, 1])) * float(rng.uniform(0.51, 1e300))
    elif reason == "duplicate":
        base[4] = seq_last
    elif reason == "out_of_order":
        base[4] = (seq_last - int(rng.integers(1, 2**31))) & 0xFFFFFFFF
    return PACKET.pack(*base)


def test_ten_thousand_hostile_packets_are_dropped_and_counted(rig):
    rng = np.random.default_rng(11)
    expected = dict.fromkeys(DROP_REASONS, 0)
    seq = 1000
    rig.send(pack_packet(seq, [0.05, 0.0, 0.0]))
    rig.step()
    valid = 1
    sent = 0
    while sent < 10_000:
        seq += 1                                  # one good packet, then 100 hostile ones
        batch = [pack_packet(seq, [0.05, 0.01, 0.0])]
        valid += 1
        for _ in range(100):
            reason = DROP_REASONS[int(rng.integers(len(DROP_REASONS)))]
            batch.append(hostile(rng, reason, seq))
            expected[reason] += 1
            sent += 1
        rig.send(*batch)
        v, trig, stats = rig.step()
        assert np.all(np.isfinite(v)) and np.all(np.abs(v) <= 0.5) and trig == 0.0
    v, trig, stats = rig.step()
    for reason in DROP_REASONS:
        assert stats[reason] == expected[reason], (reason, stats, expected)
    assert stats["accepted"] == valid
    assert sum(stats[r] for r in DROP_REASONS) == 10_000
    np.testing.assert_allclose(v, [0.05, 0.01, 0.0])  # the good packets still drive it


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=64) | st.builds(
    PACKET.pack, st.binary(min_size=4, max_size=4) | st.just(MAGIC), st.integers(0, 255),
    st.integers(0, 255), st.integers(0, 65535), st.integers(0, 2**32 - 1),
    st.floats(allow_nan=True), st.floats(allow_nan=True), st.floats(allow_nan=True),
    st.floats(allow_nan=True)))
def test_parse_packet_never_raises(data):
    fields, reason = parse_packet(data, 0.5)
    assert (fields is None) != (reason is None)
    if fields is not None:
        seq, stamp, v, trig = fields
        assert all(math.isfinite(x) and abs(x) <= 0.5 for x in v) and math.isfinite(stamp)


def test_dims_two_and_a_busy_port():
    r = Rig(dims=2)
    try:
        r.send(pack_packet(1, [0.1, 0.2, 0.3]))
        v, _, _ = r.step()
        np.testing.assert_allclose(v, [0.1, 0.2])
        with pytest.raises(ValueError, match="cannot bind UDP 127.0.0.1:"):
            UdpHmiSource(UdpHmiParams(port=r.src.port))
    finally:
        r.close()
