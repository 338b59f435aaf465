"""Screenshot the first screen of two sweep reports into docs/figures/.

* ``report_default.png`` — ``rideq sweep --report`` with the defaults
  (shinkansen100 on german-low, 100–300 km/h);
* ``report_icf_gs.png`` — ``rideq sweep --vehicle icf_gs --track indian --speeds 40:160:10``.

Needs a Chromium (Debian: ``apt-get install chromium``).  Run from the
repository root:  python docs/figures/make_report_screenshots.py
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
WINDOW = "1280,1000"  # one laptop screen, CSS pixels

REPORTS = {
    "report_default.png": [],
    "report_icf_gs.png": ["--vehicle", "icf_gs", "--track", "indian", "--speeds", "40:160:10"],
}


def chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome", "chrome"):
        path = shutil.which(name)
        if path:
            return path
    raise SystemExit("no Chromium found: apt-get install chromium")


def screenshot(html: Path, png: Path, browser: str) -> None:
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(
            [
                browser,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-quic",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--hide-scrollbars",
                f"--user-data-dir={profile}",
                f"--window-size={WINDOW}",
                f"--screenshot={png}",
                html.as_uri(),
            ],
            check=True,
            capture_output=True,
            timeout=180,
        )


def main() -> None:
    browser = chromium()
    with tempfile.TemporaryDirectory() as tmp:
        for name, args in REPORTS.items():
            html = Path(tmp) / (Path(name).stem + ".html")
            subprocess.run(
                [sys.executable, "-m", "rideq", "sweep", *args, "--out", "", "--report",
                 str(html), "--quiet"],
                check=True,
                cwd=ROOT,
            )
            screenshot(html, HERE / name, browser)
            print(f"wrote {HERE / name}")


if __name__ == "__main__":
    main()
