"""Drive the explorer's page from a script: the server in a child process, headless Chromium through
Selenium, and reading the page as a user sees it (its tests, its benchmark, screenshots).

Chromium and its driver are Debian's ``chromium`` and ``chromium-driver`` (``apt-get install -y
chromium chromium-driver``); Selenium is ``pip install selenium`` (the ``test`` extra has it).
Chromium runs headless with a fresh profile and every background network feature off, so it
talks to nothing but the page on 127.0.0.1.
"""

import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

from ..errors import FrictionWrenchError, MissingDependency

#: the flags of a headless Chromium that never reaches the network on its own (and runs as root)
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--disable-dev-shm-usage")

#: ``deep(root, selector)``: the first element matching ``selector``, looking into shadow roots too
#: (Bokeh draws each widget inside its own shadow root)
DEEP_JS = """
function deep(root, selector) {
  const found = root.querySelector(selector);
  if (found) return found;
  for (const el of root.querySelectorAll('*')) {
    if (el.shadowRoot) { const inner = deep(el.shadowRoot, selector); if (inner) return inner; }
  }
  return null;
}
"""


def chromium_paths():
    """``(chromium, chromedriver)`` paths, or None where either is not installed."""
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    return (browser, driver) if browser and driver else None


def chromium_driver(width=1500, height=1000):
    """A headless Chromium WebDriver (Selenium) with a fresh profile; the caller quits it."""
    paths = chromium_paths()
    if paths is None:
        raise MissingDependency("headless Chromium is not installed: apt-get install -y chromium chromium-driver")
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError as exc:
        raise MissingDependency("driving the page needs Selenium: pip install selenium") from exc
    options = webdriver.ChromeOptions()
    options.binary_location = paths[0]
    for flag in CHROMIUM_FLAGS + (f"--window-size={width},{height}", f"--user-data-dir={tempfile.mkdtemp()}"):
        options.add_argument(flag)
    return webdriver.Chrome(service=Service(paths[1]), options=options)


def wait_for(predicate, timeout=60.0, interval=0.02, what="the page"):
    """Poll ``predicate()`` until it returns something true (returned), at most ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise TimeoutError(f"{what} did not happen within {timeout:g} s")
        time.sleep(interval)


def element(driver, selector):
    """The first element of the page matching the CSS ``selector`` (shadow roots too), or None."""
    return driver.execute_script(DEEP_JS + "return deep(document, arguments[0]);", selector)


def data_value(driver, selector, key="value"):
    """The ``data-<key>`` attribute of the element ``selector`` (None where there is none)."""
    return driver.execute_script(DEEP_JS + "const e = deep(document, arguments[0]); "
                                 "return e ? e.dataset[arguments[1]] : null;", selector, key)


def slider_handle(driver, css_class):
    """The handle of the Bokeh slider with CSS class ``css_class`` (focusable: arrow keys move it)."""
    return driver.execute_script(DEEP_JS + "const h = deep(document, '.' + arguments[0]); "
                                 "return h && h.shadowRoot ? h.shadowRoot.querySelector('.noUi-handle') : null;",
                                 css_class)


class ExploreServer:
    """``frictionwrench explore --no-browser --port 0`` in a child process (a context manager):
    ``url`` is the page's address once it listens; leaving the context stops the process."""

    def __init__(self, *args, timeout=120.0, env=None):
        self.args, self.timeout, self.env = args, timeout, env
        self.process, self.url = None, None

    def __enter__(self):
        self._err = tempfile.TemporaryFile(mode="w+")
        self.process = subprocess.Popen([sys.executable, "-m", "frictionwrench", "explore", "--no-browser",
                                         "--port", "0", *self.args], stdout=subprocess.DEVNULL, stderr=self._err,
                                        stdin=subprocess.DEVNULL, env=self.env or os.environ.copy())
        try:
            self.url = wait_for(self._listening, self.timeout, 0.1, "the explore server's start")
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def _listening(self):
        self._err.seek(0)
        text = self._err.read()
        if self.process.poll() is not None:
            raise FrictionWrenchError(f"frictionwrench explore ended with code {self.process.returncode}: {text}")
        found = re.search(r"serving (http://127\.0\.0\.1:\d+/)", text)
        return found.group(1) if found else None

    def stderr(self):
        self._err.seek(0)
        return self._err.read()

    def __exit__(self, *exc):
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self._err.close()
        return False
