"""The explorer in a real browser: ``frictionwrench explore`` in a child process, headless Chromium
through Selenium moves a joint slider with the keyboard, and the numbers the page then shows are
those of ``frictionwrench maxima --json`` for the new posture. The page's screenshot is saved
(``FRICTIONWRENCH_SCREENSHOT=path`` copies it there; docs/figures/explore.png is one)."""

import base64
import json
import os
import shutil
import subprocess
import sys

import pytest

from frictionwrench.explore.browser import (ExploreServer, chromium_driver, chromium_paths, data_value, element,
                                            slider_handle, wait_for)

pytestmark = [pytest.mark.browser, pytest.mark.subprocess, pytest.mark.slow]


@pytest.fixture
def driver():
    missing = None
    if chromium_paths() is None:
        missing = "Debian's chromium and chromium-driver (apt-get install -y chromium chromium-driver)"
    else:
        try:
            import selenium  # noqa: F401
        except ImportError:
            missing = "Selenium (pip install '.[test]')"
    if missing:
        reason = f"the browser test needs {missing}; .ci/run installs it"
        if os.environ.get("CI"):
            pytest.fail(reason + ": CI must run this test, not skip it")
        pytest.skip(reason)
    d = chromium_driver(1500, 1250)      # tall enough for the whole page in the screenshot
    yield d
    d.quit()


def maxima_json(joints):
    out = subprocess.run([sys.executable, "-m", "frictionwrench", "maxima", "--problem", "reyes2017",
                          f"--joints={joints}", "--json"], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def test_moving_a_slider_shows_the_maxima_of_the_posture(driver, tmp_path):
    from selenium.webdriver.common.keys import Keys

    with ExploreServer("--problem", "reyes2017") as server:
        driver.get(server.url)
        wait_for(lambda: data_value(driver, "#settings", "joints") == "-135,-135", what="the page's first numbers")
        handle = wait_for(lambda: slider_handle(driver, "fw-phi_1"), what="the phi_1 slider")
        for _ in range(5):                       # five steps of 1 deg: phi_1 from -135 to -130 deg
            handle.send_keys(Keys.ARROW_RIGHT)
        wait_for(lambda: data_value(driver, "#settings", "joints") == "-130,-135", what="the update after the slider")
        shown = {(key, s): (data_value(driver, f"#{key}-{s}"), element(driver, f"#{key}-{s}").text)
                 for s in ("1", "2", "3") for key in ("psi_max", "omega_max", "psi_max_upper", "omega_max_upper")}
        href = element(driver, "#download-json").get_attribute("href")
        shot = tmp_path / "explore.png"
        driver.save_screenshot(str(shot))
    expected = maxima_json("-130,-135")["scenarios"]
    for (key, s), (value, text) in shown.items():
        want = expected[s][key]
        assert float(value) == pytest.approx(want, rel=1e-12, abs=0), (key, s)
        assert text == f"{want:.6g}", (key, s)
    downloaded = json.loads(base64.b64decode(href.split("base64,", 1)[1]))
    assert downloaded["joints_deg"] == [-130.0, -135.0]
    assert downloaded["scenarios"]["2"]["psi_max"] == pytest.approx(expected["2"]["psi_max"], rel=1e-12)
    assert shot.stat().st_size > 50_000, f"the screenshot {shot} looks empty"
    print(f"screenshot: {shot}")
    if os.environ.get("FRICTIONWRENCH_SCREENSHOT"):
        shutil.copyfile(shot, os.environ["FRICTIONWRENCH_SCREENSHOT"])
