"""report.html stands alone: every image is an embedded PNG, every internal link finds its target.

The parse runs everywhere; the same checks in headless Chromium (Debian's ``chromium``, which
.ci/run installs) run where it is installed and skip with a message where it is not, saving a
screenshot of the rendered report in the run folder.
"""

import base64
import json
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from neurofuzzy.analysis import figures
from neurofuzzy.analysis.report import flight_summary, write_report


class _Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.images, self.hrefs, self.ids = [], [], set()

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if "id" in attrs:
            self.ids.add(attrs["id"])
        if tag == "img":
            self.images.append(attrs.get("src", ""))
        if tag == "a":
            self.hrefs.append(attrs.get("href", ""))


def _run_folder(run_dir: Path) -> Path:
    """A small run folder with a figure, Tables 2-4, a data series and an identifiability table."""
    t = np.arange(80) * 0.25
    processed = pd.DataFrame({"t": t, "V": 70 - 0.05 * t, "h": np.maximum(60 - 3 * t, 2.0),
                              "alpha": 0.05 + 0.01 * np.sin(t), "beta": 0.03 * np.sin(0.5 * t),
                              "de": -0.05 + 0 * t, "airborne": t < 18.0})
    png = figures.flight_overview(processed, run_dir / "fig01_flight.png")
    table2 = pd.DataFrame({"t_rel": [-1.0, -0.0, 1.0], "t": [17.0, 18.0, 19.0], "WS_est_kt": [20.0, 21.0, 30.0],
                           "WD_est_deg": [10.0, 12.0, 14.0], "Wx_est_kt": [19.0, 20.0, 28.0],
                           "Wy_est_kt": [-2.0, 0.4, 6.0], "WS_true_kt": [20.5, 21.0, 22.0],
                           "WD_true_deg": [10.0, 11.0, 12.0], "Wx_true_kt": [19.0, 20.0, 21.0],
                           "Wy_true_kt": [-2.0, 0.0, 1.0]})
    table4 = pd.DataFrame({"derivative": ["Cma", "Cma"], "condition": ["alpha=0 deg"] * 2, "model": ["FLM", "FFNN"],
                           "estimate": [-1.1, 0.3], "lower": [-1.2, 0.2], "upper": [-1.0, 0.4], "truth": [-1.0, -1.0]})
    verdicts = table4.assign(identifiable=[True, False], reason=["identified", "models disagree"])
    write_report(run_dir, flight=flight_summary(processed, {"aircraft": "Test jet", "touchdown_time": 18.0}),
                 facts={"aircraft": "Test jet", "phase": "landing", "touchdown_s": "18.0"},
                 table2=table2, table4=table4, figures={png: None},
                 extra_tables={"identifiability": verdicts},
                 data_tables={"windshear": pd.DataFrame({"t": t, "F": 0 * t, "F_bar": 0.01 + 0 * t})})
    return run_dir / "report.html"


def test_report_html_embeds_every_image_and_every_internal_link_resolves(tmp_path):
    report = _run_folder(tmp_path)
    page = _Links()
    page.feed(report.read_text(encoding="utf-8"))
    assert page.images, "the report shows no figure"
    for src in page.images:
        assert src.startswith("data:image/png;base64,"), src[:60]
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    internal = [h for h in page.hrefs if "://" not in h]
    assert any(h.startswith("#") for h in internal) and any(h.endswith(".csv") for h in internal)
    for href in internal:
        if href.startswith("#"):
            assert href[1:] in page.ids, f"no element with id {href[1:]!r}"
        else:
            assert (tmp_path / href).is_file(), f"link to a missing file {href}"
    text = (tmp_path / "report.md").read_text()
    # Table 2 with the truth beside the estimate, no "-0", the 8-kt miss after touchdown flagged
    assert "| 0 | 18 |" in text and "| -0 |" not in text
    assert "estimate +8 kt off the truth; after touchdown (on the ground)" in text
    assert "FFNN sign implausible" in text
    assert "**Windshear: none.** The 1-km average F factor (F-bar, Eq. 12) peaks at 0.010 (" in text
    assert text.startswith("# Aerodynamic analysis of a Test jet landing, from its flight data")


_CHECK = """<script>
window.addEventListener("load", () => {
  const images = Array.from(document.images);
  const broken = images.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.alt);
  const missing = Array.from(document.querySelectorAll('a[href^="#"]'))
    .map(a => a.getAttribute("href").slice(1)).filter(id => !document.getElementById(id));
  const out = document.createElement("pre");
  out.id = "browser-check";
  out.textContent = JSON.stringify({images: images.length, broken: broken, missing: missing});
  document.body.appendChild(out);
});
</script>"""


def _chromium() -> str | None:
    return next((path for path in map(shutil.which, ("chromium", "chromium-browser", "google-chrome")) if path), None)


@pytest.mark.skipif(_chromium() is None, reason="headless Chromium not installed (Debian: apt-get install chromium; "
                                                "the CI script installs it where apt is available)")
def test_report_renders_in_headless_chromium(tmp_path):
    """Every image of report.html loads and every internal link finds its target in a real browser;
    the screenshot lands in the run folder."""
    report = _run_folder(tmp_path)
    probe = tmp_path / "report_check.html"
    probe.write_text(report.read_text(encoding="utf-8").replace("</body>", _CHECK + "</body>"), encoding="utf-8")
    flags = [_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
             "--virtual-time-budget=5000", "--window-size=1280,1800"]
    dom = subprocess.run([*flags, "--dump-dom", probe.as_uri()], capture_output=True, text=True, timeout=120)
    assert dom.returncode == 0, dom.stderr[-2000:]
    found = dom.stdout.split('<pre id="browser-check">', 1)
    assert len(found) == 2, "the page's check did not run: " + dom.stderr[-2000:]
    check = json.loads(found[1].split("</pre>", 1)[0].replace("&quot;", '"'))
    assert check["images"] >= 1 and check["broken"] == [] and check["missing"] == [], check
    shot = tmp_path / "report_screenshot.png"
    done = subprocess.run([*flags, f"--screenshot={shot}", report.as_uri()], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0 and shot.is_file() and shot.read_bytes()[:4] == b"\x89PNG", done.stderr[-2000:]
