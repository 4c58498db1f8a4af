"""view.html in a real browser: Debian's headless Chromium, driven by Selenium through
Debian's chromedriver (the extra ``browser``; marker ``needs_browser``, skipped with the
reason where chromium, chromedriver or selenium is missing, tests/extras.py).

The view of a three-pose analysis is written into tmp_path (view.html and the
plotly.min.js beside it) and opened from file:// with a fresh profile and every network
feature off.  Checked: no JavaScript error (uncaught errors and rejections recorded from
before the page's first script, and the console's SEVERE entries); a WebGL canvas that is
not blank in a screenshot; the pose slider, dragged to its last step, shows the last pose:
the slider's state, the frame's title, the legs' coordinates equal to those of the figure
Python wrote, and changed pixels on the canvas.  A view.html copied without its
plotly.min.js says what is missing instead of failing silently.
"""

from __future__ import annotations

import io
import shutil

import numpy as np
import pytest

from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.output import view3d
from casadi_pm.results import build
from casadi_pm.spec import problem_from_dict
from extras import chromedriver_binary, chromium_binary, optional_module
from support import semi_regular_hexapod

pytestmark = [pytest.mark.needs_browser, pytest.mark.slow]  # 20-60 s: Chromium starting and drawing on 2 cores
webdriver = optional_module("selenium.webdriver")

FLAGS = [
    "--headless=new",
    "--no-sandbox",  # as root in CI
    "--disable-gpu",  # WebGL on SwiftShader, the CPU renderer
    "--enable-unsafe-swiftshader",  # ... which Chromium now wants asked for by name (trusted local content)
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=1200,900",
]
RECORD_ERRORS = """
window.__viewErrors = [];
window.addEventListener("error", function (e) { window.__viewErrors.push("error: " + e.message); });
window.addEventListener("unhandledrejection", function (e) {
  window.__viewErrors.push("unhandled rejection: " + String(e.reason));
});
"""
FRAMES_READY = """
var g = document.getElementById("plot");
return !!(g && g._transitionData && g._transitionData._frames && g._transitionData._frames.length);
"""
LOAD_S = 120  # a generous bound on plotly drawing the page on a loaded 2-core machine (not a timing assert)


@pytest.fixture(scope="module")
def view(tmp_path_factory):
    """(folder, result) of a three-pose analysis whose view.html is written into tmp_path."""
    problem = problem_from_dict(
        semi_regular_hexapod(
            name="three_poses",
            poses=[
                {"point": [0, 0, 1.1]},
                {"point": [0.1, -0.05, 1.2], "euler": [0.2, 0.1, 0]},
                {"point": [-0.3, 0.2, 0.9]},
            ],
        )
    )
    an = Analyzer(problem, codegen=False)
    p = np.asarray(problem.design_initial)
    result = build.analysis_result(problem, an, an.analyze_design(p, singular="record"), p)
    folder = tmp_path_factory.mktemp("view")
    view3d.write_view(folder / "view.html", result)
    return folder, result


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = chromium_binary()
    for flag in [*FLAGS, f"--user-data-dir={tmp_path_factory.mktemp('chromium_profile')}"]:
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    # the driver given by path: Selenium Manager is not asked to find or download one
    driver = webdriver.Chrome(options=options, service=Service(executable_path=chromedriver_binary()))
    driver.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument", {"source": RECORD_ERRORS})
    yield driver
    driver.quit()


def _errors(driver) -> list:
    """JavaScript errors of the page so far: uncaught ones and the console's SEVERE entries."""
    severe = [e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"]
    return list(driver.execute_script("return window.__viewErrors || ['error recorder missing'];")) + severe


def _canvas_pixels(driver) -> np.ndarray:
    """The RGB pixels of the page's screenshot inside the plot's WebGL canvas."""
    from PIL import Image

    rect = driver.execute_script(
        "var r = document.querySelector('#plot canvas').getBoundingClientRect();"
        "return [r.left, r.top, r.right, r.bottom, window.devicePixelRatio];"
    )
    left, top, right, bottom, ratio = rect
    image = Image.open(io.BytesIO(driver.get_screenshot_as_png())).convert("RGB")
    right, bottom = min(int(right * ratio), image.width), min(int(bottom * ratio), image.height)
    return np.asarray(image.crop((int(left * ratio), int(top * ratio), right, bottom)))


def _not_blank(pixels: np.ndarray) -> tuple:
    """(distinct colours, fraction of pixels unlike the most common colour)."""
    flat = pixels.reshape(-1, 3)
    colours, counts = np.unique(flat, axis=0, return_counts=True)
    return len(colours), 1.0 - counts.max() / len(flat)


def test_the_view_draws_without_errors_and_its_slider_shows_every_pose(browser, view):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    folder, result = view
    figure = view3d.read_view_figure((folder / "view.html").read_text(encoding="utf-8"))
    browser.get((folder / "view.html").as_uri())
    WebDriverWait(browser, LOAD_S).until(lambda d: d.execute_script(FRAMES_READY))
    assert _errors(browser) == []
    webgl = browser.execute_script(
        "return Array.from(document.querySelectorAll('#plot canvas')).map(function (c) {"
        " return !!c.getContext('webgl') && c.width > 0 && c.height > 0; });"
    )
    assert webgl and all(webgl)  # plotly's gl3d canvas, a WebGL context of its own
    before = _canvas_pixels(browser)
    n_colours, drawn = _not_blank(before)
    assert n_colours > 50 and drawn > 0.02, (n_colours, drawn)  # polygons, legs, axes: not one colour

    rail = browser.find_element(By.CSS_SELECTOR, "#plot .slider-rail-rect")
    ActionChains(browser).move_to_element_with_offset(rail, rail.rect["width"] // 2 - 1, 0).click().perform()
    last = len(result.poses) - 1
    # the slider's index changes before the frame's animation has drawn it (a fresh-clone CI run
    # read the title of pose 1 there): wait for both, then check what is drawn
    WebDriverWait(browser, LOAD_S).until(
        lambda d: (
            d.execute_script("return document.getElementById('plot').layout.sliders[0].active;") == last
            and f"pose {last + 1}:"
            in d.execute_script("return document.getElementById('plot')._fullLayout.annotations[0].text;")
        )
    )
    shown = browser.execute_script(
        "var g = document.getElementById('plot');"
        "var legs = g.data.filter(function (t) { return t.name === 'legs (initial)'; })[0];"
        "return [g._fullLayout.annotations[0].text, legs.x, legs.y, legs.z];"
    )
    assert f"pose {last + 1}:" in shown[0]
    (expected,) = [t for t in figure["frames"][last]["data"] if t["name"] == "legs (initial)"]
    for axis, got in zip("xyz", shown[1:]):
        assert got == expected[axis]  # the frame Python wrote for the last pose, drawn
    after = _canvas_pixels(browser)
    assert after.shape == before.shape and np.mean(np.any(after != before, axis=2)) > 0.005  # the drawing moved
    assert _not_blank(after)[1] > 0.02
    assert _errors(browser) == []


def test_a_view_copied_without_its_plotly_js_says_so(browser, view, tmp_path):
    folder, _ = view
    shutil.copy(folder / "view.html", tmp_path / "view.html")
    browser.get((tmp_path / "view.html").as_uri())
    text = browser.execute_script("return document.getElementById('plot').textContent;")
    assert text == view3d.MISSING_PLOTLY and "plotly.min.js" in text
    assert browser.execute_script("return window.__viewErrors;") == []  # said, not thrown
