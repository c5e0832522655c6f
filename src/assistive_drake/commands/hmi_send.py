"""``assistive-drake hmi-send``: forward keyboard, joystick or scripted input to a
:class:`~assistive_drake.hmi.UdpHmiSource` as UDP packets (format: ``hmi/README.md``).

    assistive-drake hmi-send [--host 127.0.0.1] [--port 47474] [--rate 50] [--speed 0.05]
                             [--stdin | --joystick /dev/input/js0] [--count N] [--duration S]

Keyboard (the default; needs a terminal, no library): w/s or ↑/↓ = ±x, a/d or ←/→ = ±y,
r/f or PgUp/PgDn = ±z, space = trigger, x = stop, q = quit. A terminal reports key presses,
not releases, so a key commands its velocity for ``--hold`` seconds (auto-repeat keeps it
alive while the key is held).

Joystick: the Linux joystick device (``/dev/input/jsN``, 8-byte ``js_event`` records read
directly, no library): left stick = x (forward) / y (left), right stick vertical = z,
button 0 = trigger.

``--stdin``: one packet per line ``vx vy vz [trigger]`` (m/s; trigger 0/1), sent at
``--rate``; for scripts and tests.
"""

from __future__ import annotations

import argparse
import math
import os
import select
import socket
import struct
import sys
import time

__all__ = ["register", "KeyboardMapper", "parse_keys", "JoystickReader", "parse_line"]

_KEYS = {  # key → (axis, sign)
    "w": (0, 1), "s": (0, -1), "up": (0, 1), "down": (0, -1),
    "a": (1, 1), "d": (1, -1), "left": (1, 1), "right": (1, -1),
    "r": (2, 1), "f": (2, -1), "pgup": (2, 1), "pgdn": (2, -1),
}
_ESCAPES = {b"\x1b[A": "up", b"\x1b[B": "down", b"\x1b[C": "right", b"\x1b[D": "left",
            b"\x1b[5~": "pgup", b"\x1b[6~": "pgdn"}


def parse_keys(data: bytes) -> list[str]:
    """Key names in a chunk read from a raw terminal (escape sequences for the arrows)."""
    keys, i = [], 0
    while i < len(data):
        for seq, name in _ESCAPES.items():
            if data.startswith(seq, i):
                keys.append(name)
                i += len(seq)
                break
        else:
            ch = data[i:i + 1]
            i += 1
            if ch == b" ":
                keys.append("space")
            elif ch == b"\x1b":
                keys.append("esc")
            elif ch == b"\x03":
                keys.append("q")  # Ctrl-C in raw mode
            else:
                keys.append(ch.decode("latin-1").lower())
    return keys


class KeyboardMapper:
    """Key presses → (velocity, trigger, quit) at any time (a key holds for ``hold_s``)."""

    def __init__(self, speed: float, hold_s: float, dims: int = 3):
        self.speed, self.hold_s, self.dims = speed, hold_s, dims
        self._until = [-math.inf] * 3
        self._sign = [0] * 3
        self._trigger = False
        self.quit = False

    def press(self, key: str, now: float) -> None:
        if key in _KEYS:
            axis, sign = _KEYS[key]
            if axis < self.dims:
                self._sign[axis], self._until[axis] = sign, now + self.hold_s
        elif key == "space":
            self._trigger = True
        elif key == "x":
            self._until = [-math.inf] * 3
        elif key in ("q", "esc"):
            self.quit = True

    def sample(self, now: float):
        """(velocity (3,), trigger) to send now; the trigger is sent once per press."""
        v = [self.speed * s if now < u else 0.0 for s, u in zip(self._sign, self._until)]
        trigger, self._trigger = self._trigger, False
        return v, trigger


class JoystickReader:
    """Reads Linux ``js_event`` records (u32 time, s16 value, u8 type, u8 number)."""

    EVENT = struct.Struct("<IhBB")

    def __init__(self, path: str, speed: float, deadzone: float = 0.1):
        self.fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        self.speed, self.deadzone = speed, deadzone
        self.axes: dict[int, float] = {}
        self.buttons: dict[int, bool] = {}
        self._pressed = False

    def poll(self) -> None:
        while True:
            try:
                data = os.read(self.fd, self.EVENT.size * 64)
            except BlockingIOError:
                return
            if not data:
                return
            for off in range(0, len(data) - self.EVENT.size + 1, self.EVENT.size):
                _, value, kind, number = self.EVENT.unpack_from(data, off)
                kind &= ~0x80  # JS_EVENT_INIT
                if kind == 0x02:
                    self.axes[number] = value / 32767.0
                elif kind == 0x01:
                    self.buttons[number] = bool(value)
                    self._pressed |= bool(value) and number == 0

    def sample(self):
        def axis(i):
            a = self.axes.get(i, 0.0)
            return 0.0 if abs(a) < self.deadzone else a

        v = [-self.speed * axis(1), -self.speed * axis(0), -self.speed * axis(4)]
        trigger = self._pressed or self.buttons.get(0, False)
        self._pressed = False
        return v, trigger

    def close(self):
        os.close(self.fd)


def parse_line(line: str):
    """``vx vy vz [trigger]`` → (velocity, trigger); None for a blank or # comment line."""
    text = line.split("#", 1)[0].strip()
    if not text:
        return None
    parts = text.replace(",", " ").split()
    if len(parts) not in (3, 4):
        raise ValueError("expected 'vx vy vz [trigger]'")
    try:
        v = [float(x) for x in parts[:3]]
        trigger = bool(int(parts[3])) if len(parts) == 4 else False
    except ValueError:
        raise ValueError("expected numbers 'vx vy vz [trigger]'") from None
    if not all(math.isfinite(x) for x in v):
        raise ValueError("velocities must be finite")
    return v, trigger


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "hmi-send", help="send keyboard/joystick/scripted input to a UDP HMI",
        description="Send the HMI packets (velocity + trigger) that UdpHmiSource reads, "
                    "from the keyboard (default), a Linux joystick device, or stdin lines "
                    "'vx vy vz [trigger]'.",
        epilog="keys: w/s ↑/↓ ±x, a/d ←/→ ±y, r/f PgUp/PgDn ±z, space trigger, x stop, q quit")
    p.add_argument("--host", default="127.0.0.1", help="receiver address (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=None,
                   help="receiver UDP port (default 47474, UdpHmiParams.port)")
    p.add_argument("--rate", type=float, default=50.0, help="packets per second (default 50)")
    p.add_argument("--speed", type=float, default=0.05,
                   help="speed of a key or full stick, m/s (default 0.05)")
    p.add_argument("--hold", type=float, default=0.6,
                   help="a key press commands its velocity this long, s (default 0.6)")
    source = p.add_mutually_exclusive_group()
    source.add_argument("--stdin", action="store_true",
                        help="one packet per stdin line 'vx vy vz [trigger]'")
    source.add_argument("--joystick", metavar="DEV", default=None,
                        help="Linux joystick device, e.g. /dev/input/js0")
    p.add_argument("--count", type=int, default=None, help="stop after this many packets")
    p.add_argument("--duration", type=float, default=None, help="stop after this many s")
    p.set_defaults(handler=_run)


def _run(args) -> int:
    from ..hmi.udp_hmi_source import DEFAULT_PORT, pack_packet

    port = DEFAULT_PORT if args.port is None else args.port
    if not (0 < port < 65536):
        return _fail(f"--port must be in 1..65535, got {port}")
    if not (math.isfinite(args.rate) and 0 < args.rate <= 10000):
        return _fail(f"--rate must be in (0, 10000] packets/s, got {args.rate}")
    if not (math.isfinite(args.speed) and 0 < args.speed <= 0.5):
        return _fail(f"--speed must be in (0, 0.5] m/s (the receiver's limit), got "
                     f"{args.speed}")
    try:
        address = (socket.gethostbyname(args.host), port)
    except OSError:
        return _fail(f"unknown host {args.host!r}")
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    period = 1.0 / args.rate
    sent = 0
    start = time.monotonic()

    def send(v, trigger):
        nonlocal sent
        sock.sendto(pack_packet(sent, v, trigger, time.monotonic()), address)
        sent += 1

    def done():
        return ((args.count is not None and sent >= args.count) or
                (args.duration is not None and time.monotonic() - start >= args.duration))

    try:
        if args.stdin:
            for number, line in enumerate(sys.stdin, 1):
                try:
                    sample = parse_line(line)
                except ValueError as e:
                    return _fail(f"stdin line {number}: {e}")
                if sample is None:
                    continue
                send(*sample)
                if done():
                    break
                time.sleep(period)
        elif args.joystick:
            try:
                stick = JoystickReader(args.joystick, args.speed)
            except OSError as e:
                return _fail(f"cannot open joystick {args.joystick}: {e.strerror or e}")
            print(f"sending joystick {args.joystick} to {address[0]}:{port} at "
                  f"{args.rate:g} Hz (Ctrl-C stops)", file=sys.stderr)
            try:
                while not done():
                    stick.poll()
                    send(*stick.sample())
                    time.sleep(period)
            finally:
                stick.close()
        else:
            if not sys.stdin.isatty():
                return _fail("stdin is not a terminal: use --stdin to send lines "
                             "'vx vy vz [trigger]', or --joystick DEV")
            _keyboard(args, send, done, period, address)
    except KeyboardInterrupt:
        pass
    finally:
        sock.close()
    print(f"sent {sent} packets to {address[0]}:{port}", file=sys.stderr)
    return 0


def _keyboard(args, send, done, period, address) -> None:
    import termios
    import tty

    keys = KeyboardMapper(args.speed, args.hold)
    fd = sys.stdin.fileno()
    saved = termios.tcgetattr(fd)
    print(f"sending keys to {address[0]}:{address[1]} at {args.rate:g} Hz — w/s ±x, a/d ±y, "
          "r/f ±z, space trigger, x stop, q quit", file=sys.stderr)
    try:
        tty.setraw(fd)
        next_send = time.monotonic()
        while not keys.quit and not done():
            timeout = max(0.0, next_send - time.monotonic())
            ready, _, _ = select.select([fd], [], [], timeout)
            now = time.monotonic()
            if ready:
                for key in parse_keys(os.read(fd, 64)):
                    keys.press(key, now)
            if now >= next_send:
                send(*keys.sample(now))
                next_send += period
    finally:
        termios.tcsetattr(fd, termios.TCSADRAIN, saved)


def _fail(message: str) -> int:
    print(f"error: {message}", file=sys.stderr)
    return 2
