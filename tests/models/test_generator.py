"""The committed models/*.sdf are what tools/generate_models.py writes."""

import subprocess
import sys

from ._util import MODELS_DIR

GENERATOR = MODELS_DIR.parent / "tools" / "generate_models.py"


def test_committed_models_are_up_to_date():
    result = subprocess.run([sys.executable, str(GENERATOR), "--check"],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
