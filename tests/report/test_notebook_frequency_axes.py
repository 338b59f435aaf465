"""Issue 25 §3: every PSD (and response) the notebooks plot against frequency is on a
logarithmic frequency axis.

Read from the stored notebooks (what the user opens), without executing them: every code
cell that labels its x axis ``frequency [Hz]`` draws with ``loglog`` only.
"""

import json
import re
from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"
CHANGED = ("02_seed001_passengers.ipynb", "03_coach37.ipynb", "04_critical_velocities.ipynb")

_X_FREQUENCY = re.compile(r"""(xlabel\s*=\s*|set_xlabel\(\s*)["']frequency \[Hz\]""")
_CALL = re.compile(r"\.(plot|semilogy|semilogx|loglog|step|bar)\(")


def _cells(name: str) -> list[str]:
    cells = json.loads((NOTEBOOKS / name).read_text(encoding="utf-8"))["cells"]
    assert not any(c.get("outputs") for c in cells if c["cell_type"] == "code")  # stored bare
    return ["".join(c["source"]) for c in cells if c["cell_type"] == "code"]


@pytest.mark.parametrize("name", CHANGED)
def test_plots_against_frequency_are_log_log(name):
    frequency_cells = [src for src in _cells(name) if _X_FREQUENCY.search(src)]
    assert frequency_cells, "no plot against frequency found"
    for src in frequency_cells:
        calls = _CALL.findall(src)
        assert calls and set(calls) == {"loglog"}, (calls, src[:200])
