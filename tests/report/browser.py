"""Headless Chromium for the tests: open a local page offline, list its images, errors and requests, screenshot it.

Chromium is driven over its DevTools pipe (``--remote-debugging-pipe``): it reads protocol
commands from file descriptor 3 and writes replies and events to descriptor 4, each one JSON
text ended by a NUL byte. That needs no websocket and no Python package, only Debian's
``chromium``; a missing browser is a test failure, never a skip.
"""

from __future__ import annotations

import base64
import json
import os
import select
import shutil
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest

CHROMIUM = "chromium"
TIMEOUT_S = 60.0
IMAGES_JS = ("JSON.stringify(Array.from(document.images, i => ({src: i.currentSrc || i.src, complete: i.complete,"
             " width: i.naturalWidth, box: (r => [r.left, r.top, r.width, r.height])(i.getBoundingClientRect())})))")


def chromium_path() -> str:
    path = shutil.which(CHROMIUM)
    if path is None:
        pytest.fail("chromium is not installed (run `make setup`: it installs Debian's chromium);"
                    " the page tests must not be skipped", pytrace=False)
    return path


@dataclass
class PageVisit:
    """What loading one page showed: its images, the errors it raised and every URL it asked for."""

    images: list[dict]
    errors: list[str] = field(default_factory=list)
    requests: list[str] = field(default_factory=list)
    screenshot: Path | None = None


class Chromium:
    """One headless Chromium with a fresh profile in ``workdir``; use as a context manager."""

    def __init__(self, workdir: Path, width: int = 1280, height: int = 1000):
        self.width, self.height = width, height
        self.workdir = Path(workdir)
        self.log = self.workdir / "chromium.log"
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()

        def wire_pipe() -> None:  # in the child: its fd 3 reads our commands, its fd 4 takes its replies
            a, b = os.dup(to_browser_r), os.dup(from_browser_w)
            os.dup2(a, 3)
            os.dup2(b, 4)

        argv = [chromium_path(), "--headless", "--remote-debugging-pipe", "--no-sandbox", "--disable-gpu",
                "--disable-dev-shm-usage", "--no-first-run", "--no-default-browser-check", "--disable-extensions",
                "--disable-sync", "--disable-background-networking", "--disable-component-update", "--mute-audio",
                "--hide-scrollbars", f"--user-data-dir={self.workdir / 'profile'}", f"--window-size={width},{height}",
                "about:blank"]
        with open(self.log, "wb") as log:
            self.proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                                         preexec_fn=wire_pipe, close_fds=False)
        os.close(to_browser_r)
        os.close(from_browser_w)
        self._buffer = b""
        self._next_id = 0
        self._events: list[dict] = []

    def __enter__(self) -> "Chromium":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        if self.proc.poll() is None:
            try:
                self.call("Browser.close", timeout_s=10.0)
            except (AssertionError, OSError):
                pass
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        for fd in (self._to_browser, self._from_browser):
            try:
                os.close(fd)
            except OSError:
                pass

    def _fail(self, what: str) -> None:
        tail = self.log.read_text(errors="replace")[-2000:] if self.log.is_file() else ""
        raise AssertionError(f"chromium: {what}; the end of {self.log}:\n{tail}")

    def _read_message(self, deadline: float) -> dict:
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0:
                self._fail("no reply in time")
            ready, _, _ = select.select([self._from_browser], [], [], left)
            if ready:
                chunk = os.read(self._from_browser, 1 << 20)
                if not chunk:
                    self._fail(f"the browser closed its pipe (exit code {self.proc.poll()})")
                self._buffer += chunk
        text, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(text)

    def call(self, method: str, params: dict | None = None, session: str | None = None,
             timeout_s: float = TIMEOUT_S) -> dict:
        """Send one protocol command and return its result; events that arrive meanwhile are kept."""
        self._next_id += 1
        msg = {"id": self._next_id, "method": method, "params": params or {}}
        if session is not None:
            msg["sessionId"] = session
        os.write(self._to_browser, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + timeout_s
        while True:
            reply = self._read_message(deadline)
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    self._fail(f"{method} failed: {reply['error']}")
                return reply.get("result", {})
            self._events.append(reply)

    def wait_for(self, method: str, session: str, timeout_s: float = TIMEOUT_S) -> dict:
        deadline = time.monotonic() + timeout_s
        while True:
            for i, ev in enumerate(self._events):
                if ev.get("method") == method and ev.get("sessionId") == session:
                    return self._events.pop(i)
            self._events.append(self._read_message(deadline))

    def visit(self, page: Path, screenshot: Path | None = None) -> PageVisit:
        """Load ``page`` with the network off, wait for its load event, and report what it showed."""
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for domain in ("Page", "Runtime", "Log", "Network"):
            self.call(f"{domain}.enable", session=session)
        self.call("Network.emulateNetworkConditions", {"offline": True, "latency": 0, "downloadThroughput": -1,
                                                       "uploadThroughput": -1}, session=session)
        self.call("Emulation.setDeviceMetricsOverride", {"width": self.width, "height": self.height,
                                                         "deviceScaleFactor": 1, "mobile": False}, session=session)
        self._events.clear()
        self.call("Page.navigate", {"url": Path(page).resolve().as_uri()}, session=session)
        self.wait_for("Page.loadEventFired", session)
        images = json.loads(self.call("Runtime.evaluate", {"expression": IMAGES_JS, "returnByValue": True},
                                      session=session)["result"]["value"])
        visit = PageVisit(images)
        for ev in self._events:
            if ev.get("sessionId") != session:
                continue
            p = ev.get("params", {})
            if ev["method"] == "Runtime.exceptionThrown":
                details = p["exceptionDetails"]
                visit.errors.append(f"exception: {details.get('exception', {}).get('description') or details.get('text')}")
            elif ev["method"] == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                visit.errors.append("console." + p["type"] + ": "
                                    + " ".join(str(a.get("value", a.get("description"))) for a in p.get("args", [])))
            elif ev["method"] == "Log.entryAdded" and p["entry"]["level"] == "error":
                visit.errors.append(f"log: {p['entry']['text']} {p['entry'].get('url', '')}".rstrip())
            elif ev["method"] == "Network.requestWillBeSent":
                visit.requests.append(p["request"]["url"])
        if screenshot is not None:
            png = self.call("Page.captureScreenshot", {"format": "png"}, session=session)["data"]
            Path(screenshot).write_bytes(base64.b64decode(png))
            visit.screenshot = Path(screenshot)
        self.call("Target.closeTarget", {"targetId": target})
        return visit
