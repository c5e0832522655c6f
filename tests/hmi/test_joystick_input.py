"""A Linux joystick as HMI input: js_event records read from a device file."""

import numpy as np

from assistive_drake.hmi.joystick_input import JoystickReader


def test_joystick_events_from_a_device_file(tmp_path):
    ev = JoystickReader.EVENT
    dev = tmp_path / "js0"
    dev.write_bytes(b"".join([
        ev.pack(0, 0, 0x82, 0),           # init axis 0 = 0
        ev.pack(10, -32767, 0x02, 1),     # stick forward: axis 1 negative → +x
        ev.pack(20, 16384, 0x02, 0),      # stick right: → −y
        ev.pack(30, 1000, 0x02, 4),       # inside the dead zone
        ev.pack(40, 1, 0x01, 0),          # button 0 pressed
        ev.pack(50, 0, 0x01, 0),          # …and released before the sample
    ]))
    stick = JoystickReader(str(dev), speed=0.1)
    try:
        stick.poll()
        v, trig = stick.sample()
        np.testing.assert_allclose(v, [0.1, -0.1 * 16384 / 32767, 0.0])
        assert trig  # a click between two samples is not lost
        assert stick.sample()[1] is False
    finally:
        stick.close()
