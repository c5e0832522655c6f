"""The sending end of a :class:`~assistive_drake.hmi.UdpHmiSource`: HMI packets (velocity +
trigger, format: ``hmi/README.md``) sent at a fixed rate from an input device
(``assistive-drake hmi-send``)."""

from __future__ import annotations

import os
import select
import socket
import time

from .joystick_input import JoystickReader
from .keyboard_input import KeyboardMapper, parse_keys
from .line_input import parse_line
from .udp_hmi_source import pack_packet

__all__ = ["UdpHmiSender"]


class UdpHmiSender:
    """Sends packets to ``host``:``port``, one each ``1/rate`` s, until ``count`` packets or
    ``duration`` seconds (None: no limit) or the input ends. Raises OSError for a host
    that cannot be resolved."""

    def __init__(self, host: str, port: int, rate: float, *, count: int | None = None,
                 duration: float | None = None):
        self.address = (socket.gethostbyname(host), port)
        self.period = 1.0 / rate
        self.count, self.duration = count, duration
        self.sent = 0
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._start = time.monotonic()

    def send(self, velocity, trigger: bool) -> None:
        self._socket.sendto(pack_packet(self.sent, velocity, trigger, time.monotonic()),
                            self.address)
        self.sent += 1

    def done(self) -> bool:
        """Whether ``count`` packets are sent or ``duration`` is over."""
        return ((self.count is not None and self.sent >= self.count) or
                (self.duration is not None
                 and time.monotonic() - self._start >= self.duration))

    def send_lines(self, lines) -> None:
        """One packet per line ``vx vy vz [trigger]`` (:func:`parse_line`; blank and comment
        lines skipped). Raises ValueError ``line N: ...`` at a malformed line."""
        for number, line in enumerate(lines, 1):
            try:
                sample = parse_line(line)
            except ValueError as e:
                raise ValueError(f"line {number}: {e}") from None
            if sample is None:
                continue
            self.send(*sample)
            if self.done():
                return
            time.sleep(self.period)

    def send_joystick(self, stick: JoystickReader) -> None:
        """The joystick's sample every period (until :meth:`done`)."""
        while not self.done():
            stick.poll()
            self.send(*stick.sample())
            time.sleep(self.period)

    def send_keyboard(self, keys: KeyboardMapper, fd: int) -> None:
        """The keys pressed on the terminal ``fd`` (put in raw mode meanwhile), mapped by
        ``keys``, every period (until q or :meth:`done`)."""
        # termios exists on POSIX only: imported where a terminal is read, so that the
        # other inputs work everywhere.
        import termios
        import tty

        saved = termios.tcgetattr(fd)
        try:
            tty.setraw(fd)
            next_send = time.monotonic()
            while not keys.quit and not self.done():
                timeout = max(0.0, next_send - time.monotonic())
                ready, _, _ = select.select([fd], [], [], timeout)
                now = time.monotonic()
                if ready:
                    for key in parse_keys(os.read(fd, 64)):
                        keys.press(key, now)
                if now >= next_send:
                    self.send(*keys.sample(now))
                    next_send += self.period
        finally:
            termios.tcsetattr(fd, termios.TCSADRAIN, saved)

    def close(self) -> None:
        self._socket.close()
