"""Execute every notebook in notebooks/ top to bottom (they are stored without outputs).

Each notebook is run once (inline matplotlib backend, as in Jupyter); the tests then check
that it displays every figure it builds (count of PNG outputs) and that the numbers it prints
next to published values lie inside the tolerance the notebook states.
"""

import json
import re
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))

#: Figures each notebook builds (one PNG output each); a notebook forcing a non-interactive
#: backend (``matplotlib.use("Agg")``) shows none of them.
FIGURES = {
    "01_quickstart.ipynb": 2,
    "02_seed001_passengers.ipynb": 2,
    "03_coach37.ipynb": 5,
    "04_critical_velocities.ipynb": 4,
    "05_parameter_study.ipynb": 4,
    "06_measurement_loop.ipynb": 1,
}

_RATIO = re.compile(r"ratio (\d+\.\d+) \(tolerance (\d+\.\d+)[–-](\d+\.\d+)\)")


def test_every_notebook_has_a_figure_count():
    assert sorted(FIGURES) == [p.name for p in NOTEBOOKS]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_has_no_stored_outputs(path):
    cells = json.loads(path.read_text())["cells"]
    assert not any(c.get("outputs") for c in cells if c["cell_type"] == "code")
    assert not any('matplotlib.use("Agg")' in "".join(c["source"]) for c in cells)


#: Notebooks whose PSD figures have been checked to use a logarithmic frequency axis.
LOG_FREQUENCY = ("01_quickstart.ipynb",)


@pytest.mark.parametrize("name", LOG_FREQUENCY)
def test_psd_is_plotted_on_a_log_frequency_axis(name):
    """Every plot of a PSD against frequency is log-log (issue 25: not a linear axis)."""
    cells = json.loads((NOTEBOOKS[0].parent / name).read_text())["cells"]
    calls = [
        line
        for c in cells
        if c["cell_type"] == "code"
        for line in "".join(c["source"]).splitlines()
        if re.search(r"\.(plot|semilogy|semilogx|loglog)\(\s*(ds\.)?f(requency)?\b", line)
    ]
    assert calls  # the PSD figure is found
    assert all(".loglog(" in line for line in calls), calls


_RUN: dict = {}


def _executed(path: Path, tmp_path_factory):
    """The notebook executed once per session (the inline backend, as in Jupyter)."""
    if path.name not in _RUN:
        import nbclient
        import nbformat

        nb = nbformat.read(path, as_version=4)
        where = tmp_path_factory.mktemp(path.stem)
        client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                         resources={"metadata": {"path": str(where)}})
        client.execute()
        _RUN[path.name] = nb
    return _RUN[path.name]


def _outputs(nb):
    for c in nb.cells:
        if c.cell_type == "code":
            yield from c.get("outputs", [])


def _text(nb) -> str:
    parts = []
    for o in _outputs(nb):
        parts.append(o.get("text", "") or o.get("data", {}).get("text/plain", ""))
    return "\n".join(parts)


def _rows(text: str, first: str) -> list[list[str]]:
    """Whitespace-split rows of a printed DataFrame whose lines start with ``first``."""
    return [ln.split() for ln in text.splitlines() if re.match(first, ln.strip())]


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_displays_its_figures(path, tmp_path_factory):
    nb = _executed(path, tmp_path_factory)
    images = sum("image/png" in o.get("data", {}) for o in _outputs(nb))
    assert images == FIGURES[path.name]


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_printed_comparisons_within_stated_tolerance(path, tmp_path_factory):
    text = _text(_executed(path, tmp_path_factory))
    # generic form "ratio R (tolerance lo–hi)"
    for r, lo, hi in _RATIO.findall(text):
        assert float(lo) <= float(r) <= float(hi), (r, lo, hi)
    if path.name == "01_quickstart.ipynb":
        # seed 001: 0.2179 (m/s²)²/Hz at the bending peak; stated tolerance 0.85-1.15
        assert len(_RATIO.findall(text)) == 1
    elif path.name == "02_seed001_passengers.ipynb":
        # the same empty-car peak as notebook 01, printed with its seed value
        m = re.search(r"rideq (\d\.\d+) \(m/s²\)²/Hz at .*seed 001: 0\.2179; ratio (\d\.\d+)", text)
        assert m and 0.85 <= float(m[2]) <= 1.15
        assert abs(float(m[1]) / 0.2179 - float(m[2])) < 1e-3
    elif path.name == "03_coach37.ipynb":
        # time domain vs frequency domain: r.m.s. within 3 %, median Welch/PSD 0.9-1.1
        rows = _rows(text, r"\d+\s+carbody\.")
        assert len(rows) >= 3
        for row in rows:
            rms_ratio, welch = float(row[4]), float(row[5])
            assert 0.97 <= rms_ratio <= 1.03 and 0.9 <= welch <= 1.1, row
    elif path.name == "04_critical_velocities.ipynb":
        # seed 003 440/220/145 km/h from p f1/m, rounded to 5 km/h: equal
        rows = _rows(text, r"[123]\s+(440|220|145)\.0\s")
        assert len(rows) >= 3
        for row in rows[:3]:
            assert float(row[1]) == float(row[3]), row
