"""A real headless Chromium for the report tests, driven by Selenium through chromedriver.

The browser and its driver are Debian's packages (``apt-get install chromium
chromium-driver``): ``/usr/bin/chromium`` and ``/usr/bin/chromedriver``, or
``$RECOIL_UQ_CHROMIUM`` and ``$RECOIL_UQ_CHROMEDRIVER``. Selenium is given both paths, so
Selenium Manager never looks for (or downloads) a browser.

    with Browser.launch(tmp_path / "profile") as browser:
        page = browser.open(path_to_html)       # loads it offline, waits for the load event
        page.evaluate("document.title")         # a promise is awaited (WebDriver spec)
        page.screenshot(tmp_path / "page.png")
        page.console_errors                     # console.error, exceptions, failed loads
        page.requests                           # every URL the page asked for
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

from selenium import webdriver
from selenium.webdriver.chrome.service import Service

#: Flags of every launch: headless in a sandbox run as root without network, no side
#: channels (updates, sync, first-run pages).
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-dev-shm-usage",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--hide-scrollbars",
    "--mute-audio",
)
TIMEOUT = 60.0  # page load and script timeout [s]


def _executable(variable: str, names: tuple[str, ...], default: str) -> str | None:
    given = os.environ.get(variable)
    if given:
        return given if os.access(given, os.X_OK) else None
    for name in names:
        found = shutil.which(name)
        if found:
            return found
    return default if os.access(default, os.X_OK) else None


def find_chromium() -> str | None:
    """Path of a Chromium executable, or None."""
    return _executable("RECOIL_UQ_CHROMIUM", ("chromium", "chromium-browser"), "/usr/bin/chromium")


def find_chromedriver() -> str | None:
    """Path of the chromedriver executable (Debian's chromium-driver), or None."""
    return _executable("RECOIL_UQ_CHROMEDRIVER", ("chromedriver",), "/usr/bin/chromedriver")


def missing() -> str | None:
    """Why the browser tests cannot run here (what to install), or None when they can."""
    if find_chromium() is None:
        return "chromium not found (apt-get install -y chromium, or set RECOIL_UQ_CHROMIUM)"
    if find_chromedriver() is None:
        return (
            "chromedriver not found (apt-get install -y chromium-driver, or set "
            "RECOIL_UQ_CHROMEDRIVER)"
        )
    return None


class Browser:
    """One headless Chromium, with a fresh profile, driven by Selenium."""

    def __init__(self, driver: webdriver.Chrome):
        self.driver = driver

    @classmethod
    def launch(
        cls,
        profile: str | os.PathLike[str],
        executable: str | None = None,
        width: int = 1400,
        height: int = 1000,
    ) -> Browser:
        options = webdriver.ChromeOptions()
        options.binary_location = executable or find_chromium() or "/usr/bin/chromium"
        for flag in FLAGS:
            options.add_argument(flag)
        options.add_argument(f"--user-data-dir={os.fspath(profile)}")
        options.add_argument(f"--window-size={width},{height}")
        # the browser log gives the console errors, the performance log the requests
        options.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
        service = Service(executable_path=find_chromedriver() or "/usr/bin/chromedriver")
        driver = webdriver.Chrome(options=options, service=service)
        driver.set_page_load_timeout(TIMEOUT)
        driver.set_script_timeout(TIMEOUT)
        return cls(driver)

    def open(self, path: str | os.PathLike[str], *, offline: bool = True) -> Page:
        """Load ``path`` (network switched off unless ``offline=False``) and wait for its load
        event; the page's logs start empty."""
        self.driver.get("about:blank")
        self.driver.execute_cdp_cmd("Network.enable", {})
        self.driver.execute_cdp_cmd(
            "Network.emulateNetworkConditions",
            {"offline": offline, "latency": 0, "downloadThroughput": -1, "uploadThroughput": -1},
        )
        page = Page(self.driver)
        page.drain()  # what about:blank logged
        page.console, page.urls = [], []
        self.driver.get(Path(path).resolve().as_uri())
        return page

    def close(self) -> None:
        self.driver.quit()

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class Page:
    """The page loaded by :meth:`Browser.open`, with what it logged since."""

    def __init__(self, driver: webdriver.Chrome):
        self.driver = driver
        self.console: list[str] = []
        self.urls: list[str] = []

    def drain(self) -> None:
        """Collect the logs (Selenium hands each entry out once)."""
        for entry in self.driver.get_log("browser"):
            if entry.get("level") == "SEVERE":
                self.console.append(f"{entry.get('source', 'log')}: {entry.get('message')}")
        for entry in self.driver.get_log("performance"):
            message = json.loads(entry["message"])["message"]
            if message.get("method") == "Network.requestWillBeSent":
                self.urls.append(message["params"]["request"]["url"])

    def evaluate(self, expression: str) -> Any:
        """The value of a JavaScript expression (a promise is awaited)."""
        return self.driver.execute_script(f"return (\n{expression.rstrip().rstrip(';')}\n);")

    def screenshot(self, path: str | os.PathLike[str]) -> Path:
        path = Path(path)
        if not self.driver.save_screenshot(os.fspath(path)):
            raise OSError(f"{path}: the browser did not write the screenshot")
        return path

    @property
    def console_errors(self) -> list[str]:
        """Errors the page logged: console.error / console.assert, uncaught exceptions,
        failed or blocked loads."""
        self.drain()
        return list(self.console)

    @property
    def requests(self) -> list[str]:
        """URLs of every request the page made (the document itself included)."""
        self.drain()
        return list(self.urls)
