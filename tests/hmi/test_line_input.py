"""stdin lines as HMI input: blank and comment lines, the trigger, non-finite values."""

import pytest

from assistive_drake.hmi.line_input import parse_line


def test_parse_line():
    assert parse_line("  # nothing") is None
    assert parse_line("1 2 3 1") == ([1.0, 2.0, 3.0], True)
    with pytest.raises(ValueError, match="finite"):
        parse_line("nan 0 0")
