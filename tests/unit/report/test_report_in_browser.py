"""The HTML report as a reader sees it: rendered in headless Chromium, offline, every
figure loaded. Chromium is installed by .ci/setup; without it this test fails, it never
skips (a report whose images break would otherwise pass unseen)."""

import base64
import re
import shutil
import struct
import subprocess
import zlib

import pytest

from orchestrator.calibrate.factorial import Factorial
from orchestrator.report.calibration_plots import calibration_figures
from orchestrator.report.html import write_report
from orchestrator.workflow.targets import Target
from tests.unit.analytic import SPACE, TRUTH, angle, drive, mass

FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--virtual-time-budget=10000",
]

#: In the load event (which waits for every image), the body records how many images
#: there are and how many the browser could not show (not complete, or no pixels).
#: Synchronous on purpose: Chromium dumps the DOM right after the load event, so an
#: awaited check would race the dump.
PROBE = """<script>
window.addEventListener("load", () => {
  const images = [...document.images];
  const body = document.body;
  body.setAttribute("data-images", images.length);
  body.setAttribute("data-broken", images.filter(i => !i.complete || i.naturalWidth === 0).length);
  body.setAttribute("data-probed", "yes");
});
</script>"""


def browser_view(html_path, profile) -> dict[str, str]:
    """The probe's attributes after Chromium loaded ``html_path`` (its DOM dumped)."""
    browser = shutil.which("chromium")
    if browser is None:
        pytest.fail("chromium is not installed: .ci/setup installs it (apt-get install chromium)")
    probed = html_path.with_name("probed.html")
    probed.write_text(html_path.read_text().replace("</body>", PROBE + "</body>"))
    dom = subprocess.run(
        [browser, *FLAGS, f"--user-data-dir={profile}", "--dump-dom", probed.as_uri()],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    ).stdout
    body = re.search(r"<body([^>]*)>", dom)
    assert body, f"no <body> in Chromium's DOM: {dom[:300]!r}"
    return dict(re.findall(r'data-(\w+)="([^"]*)"', body.group(1)))


def png_size(data: bytes) -> tuple[int, int]:
    """Width and height of a whole PNG: signature, IHDR first, every chunk's CRC right,
    IEND last; a truncated or damaged file raises."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "no PNG signature"
    at, chunks, size = 8, [], None
    while at < len(data):
        length, kind = struct.unpack(">I4s", data[at : at + 8])
        body = data[at + 8 : at + 8 + length]
        (crc,) = struct.unpack(">I", data[at + 8 + length : at + 12 + length])
        assert zlib.crc32(kind + body) == crc, f"bad CRC in {kind!r}"
        if kind == b"IHDR":
            size = struct.unpack(">II", body[:8])
        chunks.append(kind)
        at += 12 + length
    assert chunks[0] == b"IHDR" and chunks[-1] == b"IEND", chunks
    return size


@pytest.fixture
def report_with_figures(staged_out):
    """The staged report with a factorial stage's real figures beside its result."""
    targets = {
        "aor_deg": Target(value=angle(TRUTH), error=0.7),
        "mass_kg": Target(value=mass(TRUTH), error=0.15),
    }
    cal = Factorial(SPACE, targets, levels=4)
    result = drive(cal)
    figures = staged_out / "stages" / "bulk_friction" / "calibration"
    written = calibration_figures(cal, result, figures, units={"aor_deg": "deg"})
    pngs = [p for p in written if p.suffix == ".png"]
    return write_report(staged_out)[0], pngs


def test_the_report_renders_in_headless_chromium_with_every_image_loaded(
    report_with_figures, tmp_path
):
    """Each img is a whole embedded PNG (offline, no file beside the report), and the
    browser shows every one of them. One test, as the report's figures take seconds."""
    html_path, pngs = report_with_figures
    sources = re.findall(r'<img[^>]*\ssrc="([^"]*)"', html_path.read_text())
    assert len(sources) == len(pngs) == 2
    for src in sources:
        assert src.startswith("data:image/png;base64,"), src[:60]
        width, height = png_size(base64.b64decode(src.split(",", 1)[1], validate=True))
        assert width > 100 and height > 100
    view = browser_view(html_path, tmp_path / "profile")
    assert view == {"images": str(len(pngs)), "broken": "0", "probed": "yes"}


def test_the_browser_probe_sees_a_broken_image(tmp_path):
    """The probe is not vacuous: an image that is no PNG counts as broken."""
    page = tmp_path / "page.html"
    junk = base64.b64encode(b"not a png" * 20).decode()
    page.write_text(f'<!doctype html><html><body><img src="data:image/png;base64,{junk}"></body>')
    view = browser_view(page, tmp_path / "profile")
    assert view == {"images": "1", "broken": "1", "probed": "yes"}
