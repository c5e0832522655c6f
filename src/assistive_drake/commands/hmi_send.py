"""``assistive-drake hmi-send``: forward keyboard, joystick or scripted input to a
:class:`~assistive_drake.hmi.UdpHmiSource` as UDP packets (format: ``hmi/README.md``).

    assistive-drake hmi-send [--host 127.0.0.1] [--port 47474] [--rate 50] [--speed 0.05]
                             [--stdin | --joystick /dev/input/js0] [--count N] [--duration S]

The keyboard (the default; needs a terminal: :mod:`assistive_drake.hmi.keyboard_input`), a
Linux joystick (:mod:`assistive_drake.hmi.joystick_input`) or stdin lines ``vx vy vz
[trigger]`` (:mod:`assistive_drake.hmi.line_input`), sent by
:class:`~assistive_drake.hmi.udp_hmi_sender.UdpHmiSender`.
"""

from __future__ import annotations

import math
import sys

from ..hmi.joystick_input import JoystickReader
from ..hmi.keyboard_input import KeyboardMapper
from ..hmi.udp_hmi_source import DEFAULT_PORT
from ..hmi.udp_hmi_sender import UdpHmiSender

__all__ = ["register"]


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
    port = DEFAULT_PORT if args.port is None else args.port
    if not (0 < port < 65536):
        return _fail(f"--port must be in 1..65535, got {port}")
    if not (math.isfinite(args.rate) and 0 < args.rate <= 10000):
        return _fail(f"--rate must be in (0, 10000] packets/s, got {args.rate}")
    if not (math.isfinite(args.speed) and 0 < args.speed <= 0.5):
        return _fail(f"--speed must be in (0, 0.5] m/s (the receiver's limit), got "
                     f"{args.speed}")
    try:
        sender = UdpHmiSender(args.host, port, args.rate, count=args.count,
                              duration=args.duration)
    except OSError:
        return _fail(f"unknown host {args.host!r}")
    host = f"{sender.address[0]}:{port}"
    try:
        if args.stdin:
            try:
                sender.send_lines(sys.stdin)
            except ValueError as e:
                return _fail(f"stdin {e}")
        elif args.joystick:
            try:
                stick = JoystickReader(args.joystick, args.speed)
            except OSError as e:
                return _fail(f"cannot open joystick {args.joystick}: {e.strerror or e}")
            print(f"sending joystick {args.joystick} to {host} at {args.rate:g} Hz "
                  f"(Ctrl-C stops)", file=sys.stderr)
            try:
                sender.send_joystick(stick)
            finally:
                stick.close()
        else:
            if not sys.stdin.isatty():
                return _fail("stdin is not a terminal: use --stdin to send lines "
                             "'vx vy vz [trigger]', or --joystick DEV")
            print(f"sending keys to {host} at {args.rate:g} Hz — w/s ±x, a/d ±y, r/f ±z, "
                  "space trigger, x stop, q quit", file=sys.stderr)
            sender.send_keyboard(KeyboardMapper(args.speed, args.hold), sys.stdin.fileno())
    except KeyboardInterrupt:
        pass
    finally:
        sender.close()
    print(f"sent {sender.sent} packets to {host}", file=sys.stderr)
    return 0


def _fail(message: str) -> int:
    print(f"error: {message}", file=sys.stderr)
    return 2
