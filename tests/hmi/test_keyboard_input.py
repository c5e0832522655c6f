"""The keyboard as HMI input: escape sequences, a key held for hold_s, stop and quit."""

from assistive_drake.hmi.keyboard_input import KeyboardMapper, parse_keys


def test_keys_and_mapper():
    assert parse_keys(b"w\x1b[Dq \x1b[5~") == ["w", "left", "q", "space", "pgup"]
    keys = KeyboardMapper(speed=0.05, hold_s=0.5)
    keys.press("w", 0.0)
    keys.press("left", 0.1)
    keys.press("space", 0.1)
    v, trig = keys.sample(0.2)
    assert v == [0.05, 0.05, 0.0] and trig
    v, trig = keys.sample(0.55)  # x expired (pressed at 0), y still held
    assert v == [0.0, 0.05, 0.0] and not trig
    keys.press("x", 0.6)
    assert keys.sample(0.6)[0] == [0.0, 0.0, 0.0]
    keys.press("q", 0.7)
    assert keys.quit
