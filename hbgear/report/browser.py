"""A page in headless Chromium (Selenium, the system's browser and driver): for the tests
and the screenshots of the explorer.

Selenium is the ``browser`` extra (``pip install hbgear[browser]``); the browser is
the system's (Debian: ``apt-get install chromium chromium-driver``), or the files named
by ``HBGEAR_CHROMIUM`` and ``HBGEAR_CHROMEDRIVER``.  Nothing is
downloaded: the driver's path is given, so Selenium's own driver manager never runs.
"""
from __future__ import annotations

import importlib.util
import json
import os
import shutil

CHROMIUM = ("chromium", "chromium-browser", "google-chrome")
CHROMEDRIVER = ("chromedriver",)
WINDOW = (1500, 1100)        # the window of the screenshots (CSS px)


def _which(names, env):
    if os.environ.get(env):         # an explicit path: used only if it is there
        return os.environ[env] if os.path.isfile(os.environ[env]) else None
    for n in names:
        p = shutil.which(n) or (f"/usr/bin/{n}" if os.path.exists(f"/usr/bin/{n}") else None)
        if p:
            return p
    return None


def missing():
    """None when headless Chromium can be driven here, else what is missing (a sentence)."""
    if importlib.util.find_spec("selenium") is None:
        return "selenium is not installed (pip install 'hbgear[browser]')"
    if _which(CHROMIUM, "HBGEAR_CHROMIUM") is None:
        return "no chromium binary (apt-get install chromium)"
    if _which(CHROMEDRIVER, "HBGEAR_CHROMEDRIVER") is None:
        return "no chromedriver (apt-get install chromium-driver)"
    return None


def chromium(window=WINDOW, downloads=None):
    """A headless Chromium WebDriver that logs the console and the network events, and
    saves the page's downloads (its PNG and CSV exports) into the folder ``downloads``."""
    os.environ.setdefault("SE_OFFLINE", "true")     # Selenium's driver manager stays offline
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    problem = missing()
    if problem:
        raise RuntimeError(problem)
    opts = webdriver.ChromeOptions()
    opts.binary_location = _which(CHROMIUM, "HBGEAR_CHROMIUM")
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                f"--window-size={window[0]},{window[1]}", "--hide-scrollbars",
                "--force-device-scale-factor=1", "--no-first-run", "--disable-extensions",
                "--disable-background-networking", "--disable-component-update",
                "--disable-sync", "--disable-default-apps"):
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    if downloads is not None:
        opts.add_experimental_option("prefs", {
            "download.default_directory": os.path.abspath(os.fspath(downloads)),
            "download.prompt_for_download": False})
    return webdriver.Chrome(service=Service(_which(CHROMEDRIVER, "HBGEAR_CHROMEDRIVER")),
                            options=opts)


def requests(driver):
    """The URLs the page requested since the last call (Chrome's performance log)."""
    out = []
    for entry in driver.get_log("performance"):
        msg = json.loads(entry["message"])["message"]
        if msg.get("method") == "Network.requestWillBeSent":
            out.append(msg["params"]["request"]["url"])
    return out


def console_errors(driver):
    """The console messages of level SEVERE since the last call."""
    return [e for e in driver.get_log("browser") if e.get("level") == "SEVERE"]


__all__ = ["chromium", "console_errors", "missing", "requests"]
