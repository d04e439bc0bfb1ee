"""A real headless Chromium driven over the Chrome DevTools protocol, for the report tests.

No Python dependency: the browser is started with ``--remote-debugging-pipe`` and speaks
the protocol (JSON messages ended by a NUL byte) on its file descriptors 3 (commands in)
and 4 (replies and events out). The browser is Debian's ``chromium`` package
(``apt-get install chromium``), found as ``$RECOIL_UQ_CHROMIUM``, ``chromium``,
``chromium-browser`` or ``google-chrome`` on the PATH, or ``/usr/bin/chromium``.

    with Browser.launch(tmp_path / "profile") as browser:
        page = browser.open(path_to_html)       # loads it offline, waits for the load event
        page.evaluate("document.title")
        page.screenshot(tmp_path / "page.png")
        page.console_errors                     # console.error, exceptions, failed loads
        page.requests                           # every URL the page asked for
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import subprocess
import threading
import time
from pathlib import Path
from typing import Any

#: Flags of every launch: headless, no network side channels, a fresh profile.
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-dev-shm-usage", "--disable-extensions", "--no-default-browser-check",
         "--hide-scrollbars", "--mute-audio")
_CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
TIMEOUT = 60.0


class BrowserError(RuntimeError):
    """The browser reported an error or did not answer in time."""


def find_chromium() -> "str | None":
    """Path of a Chromium executable, or None."""
    given = os.environ.get("RECOIL_UQ_CHROMIUM")
    if given:
        return given if os.access(given, os.X_OK) else None
    for name in _CANDIDATES:
        found = shutil.which(name)
        if found:
            return found
    return "/usr/bin/chromium" if os.access("/usr/bin/chromium", os.X_OK) else None


class Browser:
    """One Chromium process and its DevTools pipe."""

    def __init__(self, process: subprocess.Popen, commands: int, replies: int):
        self.process = process
        self._commands = os.fdopen(commands, "wb", buffering=0)
        self._replies = os.fdopen(replies, "rb", buffering=0)
        self._next_id = 0
        self._lock = threading.Lock()
        self._answers: dict[int, dict] = {}
        self._answered = threading.Condition()
        self.events: list[dict] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    @classmethod
    def launch(cls, profile: "str | os.PathLike[str]", executable: "str | None" = None,
               width: int = 1400, height: int = 1000) -> "Browser":
        executable = executable or find_chromium()
        if executable is None:
            raise FileNotFoundError("no Chromium executable found")
        to_browser_read, to_browser_write = os.pipe()
        from_browser_read, from_browser_write = os.pipe()

        def plumb():  # in the child: the protocol's descriptors 3 and 4
            os.dup2(to_browser_read, 3)
            os.dup2(from_browser_write, 4)

        args = [executable, *FLAGS, f"--user-data-dir={os.fspath(profile)}",
                "--remote-debugging-pipe", f"--window-size={width},{height}", "about:blank"]
        process = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                   stderr=subprocess.PIPE, pass_fds=(3, 4),
                                   preexec_fn=plumb, env={**os.environ, "LANG": "C.UTF-8"})
        os.close(to_browser_read)
        os.close(from_browser_write)
        return cls(process, to_browser_write, from_browser_read)

    # --- protocol ---------------------------------------------------------------------
    def _read(self) -> None:
        buffer = b""
        while True:
            try:
                chunk = self._replies.read(65536)
            except (OSError, ValueError):
                chunk = b""
            if not chunk:
                with self._answered:
                    self._answered.notify_all()
                return
            buffer += chunk
            while b"\0" in buffer:
                raw, buffer = buffer.split(b"\0", 1)
                message = json.loads(raw)
                with self._answered:
                    if "id" in message:
                        self._answers[message["id"]] = message
                    else:
                        self.events.append(message)
                    self._answered.notify_all()

    def send(self, method: str, params: "dict | None" = None, session: "str | None" = None,
             timeout: float = TIMEOUT) -> dict:
        with self._lock:
            self._next_id += 1
            number = self._next_id
        message = {"id": number, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        self._commands.write(json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        with self._answered:
            while number not in self._answers:
                left = deadline - time.monotonic()
                if left <= 0 or self.process.poll() is not None:
                    raise BrowserError(f"{method}: no answer from the browser "
                                       f"(exit code {self.process.poll()})")
                self._answered.wait(min(left, 0.5))
            answer = self._answers.pop(number)
        if "error" in answer:
            raise BrowserError(f"{method}: {answer['error']}")
        return answer.get("result", {})

    def wait_for(self, method: str, session: str, after: int = 0,
                 timeout: float = TIMEOUT) -> dict:
        """The first event ``method`` of ``session`` at position >= ``after`` in events."""
        deadline = time.monotonic() + timeout
        with self._answered:
            while True:
                for event in self.events[after:]:
                    if event.get("method") == method and event.get("sessionId") == session:
                        return event
                left = deadline - time.monotonic()
                if left <= 0 or self.process.poll() is not None:
                    raise BrowserError(f"no {method} event within {timeout} s")
                self._answered.wait(min(left, 0.5))

    # --- pages ------------------------------------------------------------------------
    def open(self, path: "str | os.PathLike[str]", *, offline: bool = True,
             width: int = 1400, height: int = 1000) -> "Page":
        target = self.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self.send("Target.attachToTarget", {"targetId": target,
                                                      "flatten": True})["sessionId"]
        for domain in ("Runtime", "Log", "Network", "Page"):
            self.send(f"{domain}.enable", session=session)
        if offline:
            self.send("Network.emulateNetworkConditions",
                      {"offline": True, "latency": 0, "downloadThroughput": -1,
                       "uploadThroughput": -1}, session=session)
        self.send("Emulation.setDeviceMetricsOverride",
                  {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False},
                  session=session)
        page = Page(self, session, len(self.events))
        url = Path(path).resolve().as_uri()
        self.send("Page.navigate", {"url": url}, session=session)
        self.wait_for("Page.loadEventFired", session, page.first_event)
        return page

    def close(self) -> None:
        try:
            if self.process.poll() is None:
                try:
                    self.send("Browser.close", timeout=10)
                except BrowserError:
                    pass
                try:
                    self.process.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    self.process.kill()
                    self.process.wait(timeout=10)
        finally:
            for handle in (self._commands, self._replies):
                try:
                    handle.close()
                except OSError:
                    pass
            if self.process.stderr:
                self.process.stderr.close()

    def __enter__(self) -> "Browser":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class Page:
    """A page opened by :meth:`Browser.open`."""

    def __init__(self, browser: Browser, session: str, first_event: int):
        self.browser = browser
        self.session = session
        self.first_event = first_event

    def _events(self) -> list[dict]:
        return [e for e in self.browser.events[self.first_event:]
                if e.get("sessionId") == self.session]

    def evaluate(self, expression: str, *, await_promise: bool = False) -> Any:
        result = self.browser.send("Runtime.evaluate",
                                   {"expression": expression, "returnByValue": True,
                                    "awaitPromise": await_promise}, session=self.session)
        if "exceptionDetails" in result:
            raise BrowserError(f"{expression[:60]}...: {result['exceptionDetails']}")
        return result["result"].get("value")

    def screenshot(self, path: "str | os.PathLike[str]", *, full_page: bool = False) -> Path:
        params: dict[str, Any] = {"format": "png"}
        if full_page:
            size = self.evaluate("[document.documentElement.scrollWidth, "
                                 "document.documentElement.scrollHeight]")
            params.update(captureBeyondViewport=True,
                          clip={"x": 0, "y": 0, "width": size[0], "height": size[1],
                                "scale": 1})
        data = self.browser.send("Page.captureScreenshot", params, session=self.session)
        path = Path(path)
        path.write_bytes(base64.b64decode(data["data"]))
        return path

    @property
    def console_errors(self) -> list[str]:
        """console.error / console.assert calls, uncaught exceptions, and errors the
        browser logged (failed loads, blocked requests, ...)."""
        errors = []
        for event in self._events():
            method, params = event.get("method"), event.get("params", {})
            if method == "Runtime.consoleAPICalled" and params.get("type") in ("error",
                                                                               "assert"):
                errors.append("console: " + " ".join(str(a.get("value", a.get("description")))
                                                     for a in params.get("args", [])))
            elif method == "Runtime.exceptionThrown":
                details = params.get("exceptionDetails", {})
                errors.append("exception: " + str(details.get("exception", {}).get(
                    "description", details.get("text"))))
            elif method == "Log.entryAdded" and params.get("entry", {}).get("level") == "error":
                entry = params["entry"]
                errors.append(f"log: {entry.get('text')} {entry.get('url', '')}".strip())
            elif method == "Network.loadingFailed":
                errors.append(f"network: {params.get('errorText')} "
                              f"{params.get('type', '')}".strip())
        return errors

    @property
    def requests(self) -> list[str]:
        """URLs of every request the page made (the document itself included)."""
        return [e["params"]["request"]["url"] for e in self._events()
                if e.get("method") == "Network.requestWillBeSent"]
