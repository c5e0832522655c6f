"""A Linux joystick as an HMI input device (``assistive-drake hmi-send --joystick``): the
``/dev/input/jsN`` device's 8-byte ``js_event`` records read directly, no library. Left stick
= x (forward) / y (left), right stick vertical = z, button 0 = trigger.
"""

from __future__ import annotations

import os
import struct

__all__ = ["JoystickReader"]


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
        """Reads every event waiting on the device (it never blocks)."""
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
        """(velocity (3,), trigger) to send now: the sticks outside the dead zone, and the
        trigger if button 0 is down or was pressed since the last sample."""
        def axis(i):
            a = self.axes.get(i, 0.0)
            return 0.0 if abs(a) < self.deadzone else a

        v = [-self.speed * axis(1), -self.speed * axis(0), -self.speed * axis(4)]
        trigger = self._pressed or self.buttons.get(0, False)
        self._pressed = False
        return v, trigger

    def close(self):
        os.close(self.fd)
