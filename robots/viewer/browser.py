"""Headless Chromium driven over the DevTools protocol: open a page, wait, take screenshots.

For the viewer's browser tests and the README's screenshot. It uses the system's ``chromium``
(Debian's package; WebGL through SwiftShader) and the ``websockets`` client that viser brings;
nothing is downloaded.
"""

from __future__ import annotations

import base64
import contextlib
import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
import urllib.request

import numpy as np

from ..exceptions import ViewerError

BROWSERS = ("chromium", "chromium-browser", "google-chrome")
"""Executable names tried in order."""
FLAGS = (
    "--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--no-first-run", "--no-default-browser-check", "--disable-gpu-sandbox",
    "--disable-background-networking", "--disable-extensions", "--mute-audio",
)  # fmt: skip


class BrowserUnavailable(ViewerError):
    """No Chromium on this machine, or it did not start."""


def find_browser() -> str | None:
    """The path of a Chromium executable, or None."""
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    return None


class HeadlessBrowser:
    """One headless Chromium with one page, stopped (its whole process group) by :meth:`close`.

    Args:
        width, height: the page's viewport [px].
        start_timeout: how long Chromium may take to open its DevTools port [s].

    Raises:
        BrowserUnavailable: no Chromium, or it did not start.
    """

    def __init__(self, width: int = 1280, height: int = 800, start_timeout: float = 30.0) -> None:
        from websockets.sync.client import connect

        exe = find_browser()
        if exe is None:
            raise BrowserUnavailable(
                f"no Chromium found (tried {', '.join(BROWSERS)}); Debian: apt-get install chromium"
            )
        self.width, self.height = int(width), int(height)
        self._dir = tempfile.mkdtemp(prefix="mrrt-chromium-")
        self._n = 0
        self._events: list[str] = []
        from torchmanifold.numerics import PINNED

        # the browser is not part of the computation: it gets its CPU's own code paths (with
        # glibc's AVX2 and FMA masked, its software WebGL draws almost nothing)
        env = {k: v for k, v in os.environ.items() if k not in PINNED.variables()}
        self._proc = subprocess.Popen(
            [exe, *FLAGS, f"--window-size={width},{height}", "--remote-debugging-port=0",
             f"--user-data-dir={self._dir}", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
            env=env,
        )  # fmt: skip
        try:
            port = self._devtools_port(start_timeout)
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10) as r:
                pages = [t for t in json.load(r) if t.get("type") == "page"]
            if not pages:
                raise BrowserUnavailable("Chromium started without a page")
            self._ws = connect(pages[0]["webSocketDebuggerUrl"], max_size=2**27,
                               open_timeout=10)  # fmt: skip
            self.call("Page.enable")
            self.call("Emulation.setDeviceMetricsOverride", width=self.width,
                      height=self.height, deviceScaleFactor=1, mobile=False)  # fmt: skip
        except BaseException:
            self.close()
            raise

    def _devtools_port(self, timeout: float) -> int:
        f = os.path.join(self._dir, "DevToolsActivePort")
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self._proc.poll() is not None:
                code = self._proc.returncode
                raise BrowserUnavailable(f"Chromium exited at start (status {code})")
            with contextlib.suppress(OSError, ValueError, IndexError):
                return int(open(f).read().split()[0])
            time.sleep(0.05)
        raise BrowserUnavailable(f"Chromium did not open its DevTools port in {timeout:g} s")

    def call(self, method: str, timeout: float = 30.0, **params) -> dict:
        """One DevTools command; returns its result (events that arrive meanwhile are kept
        for :meth:`wait_event`).

        Raises:
            ViewerError: the browser answered with an error.
        """
        self._n += 1
        n = self._n
        self._ws.send(json.dumps({"id": n, "method": method, "params": params}))
        deadline = time.monotonic() + timeout
        while True:
            msg = json.loads(self._ws.recv(timeout=max(deadline - time.monotonic(), 0.01)))
            if msg.get("id") == n:
                if "error" in msg:
                    raise ViewerError(f"{method}: {msg['error'].get('message')}")
                return msg.get("result", {})
            if "method" in msg:
                self._events.append(msg["method"])

    def wait_event(self, method: str, timeout: float = 30.0) -> None:
        """Wait for a DevTools event (e.g. "Page.loadEventFired").

        Raises:
            ViewerError: it did not come within ``timeout`` [s].
        """
        deadline = time.monotonic() + timeout
        while method not in self._events:
            left = deadline - time.monotonic()
            if left <= 0:
                raise ViewerError(f"no {method} within {timeout:g} s")
            try:
                msg = json.loads(self._ws.recv(timeout=left))
            except TimeoutError:
                continue
            if "method" in msg:
                self._events.append(msg["method"])
        self._events.remove(method)

    def open(self, url: str, timeout: float = 30.0) -> None:
        """Navigate to ``url`` and wait until it has loaded."""
        self._events.clear()
        self.call("Page.navigate", url=url)
        self.wait_event("Page.loadEventFired", timeout)

    def evaluate(self, expression: str):
        """The value of a JavaScript expression in the page."""
        r = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        return r.get("result", {}).get("value")

    def dismiss_notifications(self) -> int:
        """Close viser's "software WebGL rendering detected" notice; returns how many closed."""
        return int(self.evaluate(
            "(() => { let n = 0; for (const b of document.querySelectorAll('button')) {"
            " let e = b; for (let i = 0; i < 4 && e; i++) e = e.parentElement;"
            " if (e && /rendering detected/.test(e.textContent) && !b.textContent.trim())"
            " { b.click(); n++; } } return n; })()"
        ) or 0)  # fmt: skip

    def screenshot(self) -> np.ndarray:
        """The page as an (H, W, 3) uint8 image."""
        import imageio.v3 as iio

        png = base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"])
        return np.asarray(iio.imread(png))[..., :3]

    def settled_screenshot(self, polls: int = 40, interval: float = 0.25) -> np.ndarray:
        """A screenshot once two in a row agree (the page has drawn what it was sent); after
        ``polls`` tries, the last one."""
        last = self.screenshot()
        for _ in range(polls):
            time.sleep(interval)
            shot = self.screenshot()
            if np.array_equal(shot, last):
                return shot
            last = shot
        return last

    def close(self) -> None:
        """Close the connection, stop Chromium's process group and remove its profile."""
        with contextlib.suppress(Exception):
            self._ws.close()
        if self._proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self._proc.pid, signal.SIGTERM)
            try:
                self._proc.wait(10)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(self._proc.pid, signal.SIGKILL)
                self._proc.wait(10)
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self._proc.pid, signal.SIGKILL)  # helpers that outlived the main process
        shutil.rmtree(self._dir, ignore_errors=True)

    def __enter__(self) -> HeadlessBrowser:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
