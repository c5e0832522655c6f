"""The keyboard as an HMI input device: key presses read from a raw terminal, mapped to a
velocity and a trigger (``assistive-drake hmi-send``; no library).

w/s or ↑/↓ = ±x, a/d or ←/→ = ±y, r/f or PgUp/PgDn = ±z, space = trigger, x = stop,
q (or Esc, Ctrl-C) = quit. A terminal reports key presses, not releases, so a key commands
its velocity for ``hold_s`` seconds (auto-repeat keeps it alive while the key is held).
"""

from __future__ import annotations

import math

__all__ = ["KeyboardMapper", "parse_keys"]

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
