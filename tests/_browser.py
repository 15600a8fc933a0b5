"""A headless Chromium driven over the DevTools protocol on a pipe (``--remote-debugging-pipe``:
commands on the browser's fd 3, replies and events on its fd 4, each a JSON text ended by NUL),
so the documentation tests need no package beyond the Debian ``chromium`` binary."""

from __future__ import annotations

import base64
import fcntl
import json
import os
import select
import shutil
import signal
import subprocess
import tempfile
from pathlib import Path

# Against a hang only: no reply of the browser for this long (wall clock) means it is stuck.
# A page of the site loads and typesets in well under a second; this is far above any load.
HANG_GUARD_S = 180


class BrowserError(RuntimeError):
    """The browser stopped answering, exited, or answered a command with an error."""


def find_chromium() -> str | None:
    """The path of a Chromium executable on PATH, else None."""
    for name in ("chromium", "chromium-browser", "google-chrome", "chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def _above(fd: int, lowest: int) -> int:
    """``fd`` moved to a descriptor number of at least ``lowest``."""
    moved = fcntl.fcntl(fd, fcntl.F_DUPFD_CLOEXEC, lowest)
    os.close(fd)
    return moved


class Browser:
    """One headless Chromium with one page of ``width`` x ``height`` CSS pixels, scrollbars
    shown as on a desktop, offline (no host name resolves: a page that fetches from the
    network shows it as a failed load).

    ``load(url)`` navigates and waits for the load event and for MathJax's typesetting;
    ``evaluate(js)`` returns the value of an expression (a promise is awaited); ``events``
    collects the console errors, uncaught exceptions and failed loads since the last load.
    """

    def __init__(self, executable: str, *, width: int = 1280, height: int = 900):
        self._profile = tempfile.mkdtemp(prefix="symadapt-chromium-")
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()
        # fd 3 and 4 of the browser are the two pipe ends: moved above 9 here first, so that
        # neither redirection overwrites the other end (bash: sh may take one digit only)
        to_browser_r, from_browser_w = (_above(fd, 10) for fd in (to_browser_r, from_browser_w))
        cmd = (f'exec "$0" --headless=new --no-sandbox --disable-gpu --no-first-run --no-default-browser-check '
               f'--disable-extensions --disable-background-networking --disable-dev-shm-usage --mute-audio '
               f'--host-resolver-rules="MAP * ~NOTFOUND" --remote-debugging-pipe --user-data-dir="$1" '
               f'--window-size={width},{height} '
               f'3<&{to_browser_r} 4>&{from_browser_w} about:blank')
        self._proc = subprocess.Popen(["bash", "-c", cmd, executable, self._profile], pass_fds=(to_browser_r,
                                      from_browser_w), stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL, start_new_session=True)
        os.close(to_browser_r)
        os.close(from_browser_w)
        self._buffer, self._next_id, self.events = b"", 0, []
        self._loaded = False
        try:
            target = self._send("Target.createTarget", {"url": "about:blank"})["targetId"]
            self._session = self._send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
            for domain in ("Page", "Runtime", "Log"):
                self.send(f"{domain}.enable")
            self.send("Emulation.setDeviceMetricsOverride", {"width": width, "height": height,
                                                              "deviceScaleFactor": 1, "mobile": False})
        except BaseException:
            self.close()
            raise

    # -- the protocol ----------------------------------------------------------------------
    def _read_message(self) -> dict:
        while b"\0" not in self._buffer:
            ready, _, _ = select.select([self._from_browser], [], [], HANG_GUARD_S)
            if not ready:
                raise BrowserError(f"no message from the browser within the hang guard of {HANG_GUARD_S} s")
            chunk = os.read(self._from_browser, 1 << 20)
            if not chunk:
                raise BrowserError(f"the browser closed its pipe (exit status {self._proc.poll()})")
            self._buffer += chunk
        raw, _, self._buffer = self._buffer.partition(b"\0")
        return json.loads(raw)

    def _handle_event(self, msg: dict) -> None:
        method, params = msg.get("method"), msg.get("params", {})
        if method == "Page.loadEventFired":
            self._loaded = True
        elif method == "Runtime.exceptionThrown":
            detail = params.get("exceptionDetails", {})
            self.events.append("exception: " + detail.get("exception", {}).get("description", detail.get("text", "")))
        elif method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
            self.events.append("console.error: " + " ".join(str(a.get("value", a.get("description", "")))
                                                            for a in params.get("args", [])))
        elif method == "Log.entryAdded" and params.get("entry", {}).get("level") == "error":
            entry = params["entry"]
            self.events.append(f"log: {entry.get('text', '')} {entry.get('url', '')}".strip())

    def _send(self, method: str, params: dict | None = None, session: str | None = None) -> dict:
        self._next_id += 1
        msg = {"id": self._next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self._to_browser, json.dumps(msg).encode() + b"\0")
        while True:
            reply = self._read_message()
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise BrowserError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self._handle_event(reply)

    def send(self, method: str, params: dict | None = None) -> dict:
        """One command to the page; its result."""
        return self._send(method, params, self._session)

    # -- pages -----------------------------------------------------------------------------
    def load(self, url: str) -> None:
        """Navigate to ``url``; return after its load event and MathJax's first typesetting."""
        self.events, self._loaded = [], False
        reply = self.send("Page.navigate", {"url": url})
        if reply.get("errorText"):
            raise BrowserError(f"{url}: {reply['errorText']}")
        while not self._loaded:
            self._handle_event(self._read_message())
        # MathJax 3 typesets after its startup; images are decoded (a lazy one is loaded)
        self.evaluate("(async () => {"
                      " if (window.MathJax && MathJax.startup && MathJax.startup.promise)"
                      "   await MathJax.startup.promise;"
                      " await Promise.all([...document.images].map(i => { i.loading = 'eager';"
                      "   return i.decode().catch(() => null); }));"
                      " return true; })()")

    def evaluate(self, expression: str):
        """The value of a JavaScript expression in the page (a promise is awaited)."""
        reply = self.send("Runtime.evaluate", {"expression": expression, "awaitPromise": True,
                                               "returnByValue": True})
        if "exceptionDetails" in reply:
            raise BrowserError(f"evaluate: {reply['exceptionDetails'].get('exception', {}).get('description')}")
        return reply["result"].get("value")

    def screenshot(self, path: Path) -> None:
        """The viewport as a PNG file."""
        data = self.send("Page.captureScreenshot", {"format": "png"})["data"]
        Path(path).write_bytes(base64.b64decode(data))

    def close(self) -> None:
        """End the browser (its process group: the one this object started) and remove its profile."""
        try:
            if self._proc.poll() is None:
                os.killpg(self._proc.pid, signal.SIGTERM)
                try:
                    self._proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    os.killpg(self._proc.pid, signal.SIGKILL)
                    self._proc.wait()
        except ProcessLookupError:
            pass
        finally:
            for fd in (self._to_browser, self._from_browser):
                try:
                    os.close(fd)
                except OSError:
                    pass
            shutil.rmtree(self._profile, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
