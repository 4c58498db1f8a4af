"""A screenshot of a view.html (the 3D view pm-optimize writes) in headless Chromium:

    .venv/bin/python scripts/screenshot_view.py results/paper_example/view.html results/view_paper_example.png

Needs the ``browser`` extra (``pip install '.[browser]'``) and Debian's ``chromium`` and
``chromium-driver``; the view's plotly.min.js must be beside it (scripts/regenerate_results.py
writes it).  ``--pose N`` moves the pose slider to pose N first (views of several poses).
The PNG is written with 256 colours, as the run's own figures (output/plots.py).  The
browser's flags are those of tests/browser/test_view_in_browser.py: headless, no network
features, a fresh profile in a temporary folder.
"""

from __future__ import annotations

import argparse
import io
import shutil
import sys
import tempfile
from pathlib import Path

FLAGS = [
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",  # a picture of the page, not of the window
]
READY = """
var g = document.getElementById("plot");
return !!(g && g._fullLayout && document.querySelector("#plot canvas"));
"""


def screenshot(view: Path, out: Path, pose=None, size=(1400, 900)) -> None:
    from PIL import Image
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.support.ui import WebDriverWait

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    driver_path = shutil.which("chromedriver")
    if not chromium or not driver_path:
        raise SystemExit("screenshot_view: needs chromium and chromedriver (apt-get install chromium chromium-driver)")
    if not (view.parent / "plotly.min.js").is_file():
        raise SystemExit(f"screenshot_view: no plotly.min.js beside {view} (scripts/regenerate_results.py writes it)")
    with tempfile.TemporaryDirectory() as profile:
        options = webdriver.ChromeOptions()
        options.binary_location = chromium
        for flag in [*FLAGS, f"--window-size={size[0]},{size[1]}", f"--user-data-dir={profile}"]:
            options.add_argument(flag)
        driver = webdriver.Chrome(options=options, service=Service(executable_path=driver_path))
        try:
            driver.get(view.resolve().as_uri())
            WebDriverWait(driver, 120).until(lambda d: d.execute_script(READY))
            if pose is not None:
                driver.execute_script(
                    "var g = document.getElementById('plot');"
                    "return Plotly.animate(g, ['pose ' + arguments[0]], {mode: 'immediate', frame: {duration: 0,"
                    " redraw: true}, transition: {duration: 0}}).then(function () {"
                    " return Plotly.relayout(g, {'sliders[0].active': arguments[0] - 1}); });",
                    int(pose),
                )
            driver.execute_script("return new Promise(function (r) { setTimeout(r, 500); });")
            png = driver.get_screenshot_as_png()
        finally:
            driver.quit()
    buf = io.BytesIO()
    Image.open(io.BytesIO(png)).convert("RGB").quantize(256).save(buf, format="PNG", optimize=True)
    out.write_bytes(buf.getvalue())
    print(f"wrote {out} ({len(buf.getvalue()) // 1024} kB)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("view", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--pose", type=int, default=None, help="move the pose slider to this pose (1-based) first")
    args = ap.parse_args(argv)
    screenshot(args.view, args.out, args.pose)
    return 0


if __name__ == "__main__":
    sys.exit(main())
