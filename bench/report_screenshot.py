"""Render a calibration's HTML report in headless Chromium and save a screenshot.

    python bench/report_screenshot.py OUT [--png report.png]

Needs Debian's `chromium` (apt-get install -y chromium). The report must open offline:
Chromium runs with networking features off, so a missing embedded image shows as broken.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import tempfile
from pathlib import Path

from orchestrator.report.html import write_report

FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
]


def screenshot(html: Path, png: Path, width: int = 1280, height: int = 2400) -> Path:
    browser = shutil.which("chromium")
    if browser is None:
        raise SystemExit("chromium is not installed: apt-get install -y chromium")
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(
            [
                browser,
                *FLAGS,
                f"--user-data-dir={profile}",
                f"--window-size={width},{height}",
                f"--screenshot={png}",
                html.resolve().as_uri(),
            ],
            check=True,
            capture_output=True,
            timeout=120,
        )
    return png


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--png", type=Path, default=None)
    args = parser.parse_args()
    html = write_report(args.out)[0]
    png = screenshot(html, args.png or args.out / "report.png")
    print(png)


if __name__ == "__main__":
    main()
