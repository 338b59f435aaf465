"""Draw the README's API figures: docs/figures/modes_icf_gs.png (carbody mode shapes and
damping ratio against speed of the ICF coach) and docs/figures/compare_cs.png (the
indices of shinkansen100 with its secondary damping halved, against the declared one).

Run from the repository root:  python docs/figures/make_api_figures.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import rideq
from rideq.analysis.compare import compare_sweeps
from rideq.report.compare import comparison_vs_speed
from rideq.report.figures import modes_figure, save_figure

HERE = Path(__file__).parent


def main() -> list[Path]:
    out = [save_figure(modes_figure("icf_gs", np.arange(20, 161, 10)), HERE / "modes_icf_gs.png")]
    veh = rideq.load_vehicle("shinkansen100")
    speeds = np.arange(160, 321, 20)
    a = rideq.sweep(veh, "german-low", speed_kmh=speeds)
    b = rideq.sweep(veh.with_changes(cs=0.5 * veh.params["cs"]), "german-low", speed_kmh=speeds)
    table = compare_sweeps(a, b, names=("declared", "cs / 2"))
    out.append(save_figure(comparison_vs_speed(table), HERE / "compare_cs.png"))
    return out


if __name__ == "__main__":
    for p in main():
        print(f"wrote {p}")
