"""Import the study scripts (they live in studies/, outside the package) as modules."""

import importlib.util
import sys
from pathlib import Path

STUDIES = Path(__file__).resolve().parents[1] / "studies"
if str(STUDIES) not in sys.path:  # as when a study runs as a script: its helpers (_cli)
    sys.path.insert(0, str(STUDIES))


def load_study(name):
    """The module of ``studies/<name>.py``."""
    spec = importlib.util.spec_from_file_location(name, STUDIES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
