"""The reproduction report in a real headless Chromium (Debian's ``chromium``).

The page is driven over the DevTools protocol (a stdlib-only websocket client below): the test
checks that the report renders (headings, every figure, Table 2), that every image loads, that
there are no console errors, exceptions or failed loads, and that nothing is fetched from the
network; a full-page screenshot is kept in ``test-artifacts/report.png``. A control page with a
broken image and a console error shows that the checks do catch those.
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import socket
import subprocess
import time
import urllib.request
from pathlib import Path

import pytest

CHROMIUM = next((p for p in (shutil.which("chromium"), shutil.which("chromium-browser"),
                             "/usr/bin/chromium") if p and os.path.exists(p)), None)
ARTIFACTS = Path(os.environ.get("LABRIFORM_TEST_ARTIFACTS",
                                Path(__file__).resolve().parents[2] / "test-artifacts"))

pytestmark = [pytest.mark.browser,
              pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed "
                                                          "(.ci/run installs it)")]


# ---------------------------------------------------------------------------- a tiny CDP client

class _WebSocket:
    """Minimal RFC 6455 client: text frames out (masked), frames in, ping/pong, no extensions."""

    def __init__(self, url: str, timeout: float = 30.0):
        assert url.startswith("ws://")
        hostport, _, path = url[5:].partition("/")
        host, _, port = hostport.partition(":")
        self.sock = socket.create_connection((host, int(port)), timeout=timeout)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((f"GET /{path} HTTP/1.1\r\nHost: {hostport}\r\nUpgrade: websocket\r\n"
                           f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                           f"Sec-WebSocket-Version: 13\r\n\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise ConnectionError("websocket handshake: connection closed")
            head += chunk
        status = head.split(b"\r\n", 1)[0]
        if b" 101 " not in status:
            raise ConnectionError(f"websocket handshake failed: {status!r}")
        self.buf = head.split(b"\r\n\r\n", 1)[1]

    def _read(self, n: int) -> bytes:
        while len(self.buf) < n:
            chunk = self.sock.recv(1 << 20)
            if not chunk:
                raise ConnectionError("websocket closed")
            self.buf += chunk
        out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def _send_frame(self, opcode: int, payload: bytes) -> None:
        n = len(payload)
        head = bytes([0x80 | opcode])
        if n < 126:
            head += bytes([0x80 | n])
        elif n < 1 << 16:
            head += bytes([0x80 | 126]) + n.to_bytes(2, "big")
        else:
            head += bytes([0x80 | 127]) + n.to_bytes(8, "big")
        mask = os.urandom(4)
        self.sock.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload)))

    def send(self, text: str) -> None:
        self._send_frame(0x1, text.encode())

    def recv(self) -> str:
        parts = []
        while True:
            b0, b1 = self._read(2)
            opcode, n = b0 & 0x0F, b1 & 0x7F
            if n == 126:
                n = int.from_bytes(self._read(2), "big")
            elif n == 127:
                n = int.from_bytes(self._read(8), "big")
            mask = self._read(4) if b1 & 0x80 else None
            data = self._read(n)
            if mask:
                data = bytes(b ^ mask[i % 4] for i, b in enumerate(data))
            if opcode == 0x9:
                self._send_frame(0xA, data)
                continue
            if opcode == 0x8:
                raise ConnectionError("websocket closed by the browser")
            if opcode in (0x0, 0x1, 0x2):
                parts.append(data)
                if b0 & 0x80:
                    return b"".join(parts).decode()

    def close(self) -> None:
        try:
            self._send_frame(0x8, b"")
        finally:
            self.sock.close()


class Browser:
    """Headless Chromium with one page, its console and network events recorded."""

    def __init__(self, tmp: Path):
        self.proc = subprocess.Popen(
            [CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             "--no-first-run", "--no-default-browser-check", "--disable-extensions",
             "--hide-scrollbars", "--mute-audio", f"--user-data-dir={tmp / 'profile'}",
             "--remote-debugging-port=0", "--window-size=1280,1600", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        port = None
        t0 = time.time()
        while time.time() - t0 < 60:
            line = self.proc.stderr.readline()
            if not line and self.proc.poll() is not None:
                break
            if "DevTools listening on ws://" in line:
                port = int(line.split("ws://", 1)[1].split("/", 1)[0].rsplit(":", 1)[1])
                break
        if port is None:
            self.proc.kill()
            raise RuntimeError("chromium did not start its DevTools endpoint")
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=30) as r:
            pages = [t for t in json.load(r) if t.get("type") == "page"]
        self.ws = _WebSocket(pages[0]["webSocketDebuggerUrl"])
        self.next_id = 0
        self.events: list[dict] = []
        for domain in ("Page", "Runtime", "Log", "Network"):
            self.call(f"{domain}.enable")

    def call(self, method: str, timeout: float = 60.0, **params) -> dict:
        self.next_id += 1
        mid = self.next_id
        self.ws.send(json.dumps({"id": mid, "method": method, "params": params}))
        t0 = time.time()
        while time.time() - t0 < timeout:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == mid:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self.events.append(msg)
        raise TimeoutError(method)

    def wait_for(self, event: str, timeout: float = 60.0) -> dict:
        for e in self.events:
            if e.get("method") == event:
                return e
        t0 = time.time()
        while time.time() - t0 < timeout:
            msg = json.loads(self.ws.recv())
            self.events.append(msg)
            if msg.get("method") == event:
                return msg
        raise TimeoutError(event)

    def open(self, url: str) -> None:
        self.events.clear()
        self.call("Page.navigate", url=url)
        self.wait_for("Page.loadEventFired")
        time.sleep(0.3)  # let late console messages arrive
        self.call("Runtime.evaluate", expression="1")

    def evaluate(self, expression: str):
        r = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        if "exceptionDetails" in r:
            raise RuntimeError(r["exceptionDetails"])
        return r["result"].get("value")

    def problems(self) -> list[str]:
        """Console errors, uncaught exceptions, log errors and failed loads seen so far."""
        out = []
        for e in self.events:
            m, p = e.get("method"), e.get("params", {})
            if m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                out.append("console." + p["type"] + ": " + " ".join(
                    str(a.get("value", a.get("description", ""))) for a in p.get("args", [])))
            elif m == "Runtime.exceptionThrown":
                out.append("exception: " + str(p.get("exceptionDetails", {}).get("text")))
            elif m == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
                out.append("log: " + p["entry"].get("text", ""))
            elif m == "Network.loadingFailed":
                out.append("load failed: " + p.get("errorText", ""))
        return out

    def requested_urls(self) -> list[str]:
        return [e["params"]["request"]["url"] for e in self.events
                if e.get("method") == "Network.requestWillBeSent"]

    def screenshot(self, path: Path) -> bytes:
        m = self.call("Page.getLayoutMetrics")
        size = m.get("cssContentSize") or m["contentSize"]
        shot = self.call("Page.captureScreenshot", format="png", captureBeyondViewport=True,
                         clip={"x": 0, "y": 0, "width": size["width"],
                               "height": min(size["height"], 16000), "scale": 1})
        data = base64.b64decode(shot["data"])
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
        return data

    def close(self) -> None:
        try:
            self.call("Browser.close", timeout=10)
        except Exception:
            pass
        try:
            self.ws.close()
        except Exception:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    b = Browser(tmp_path_factory.mktemp("chromium"))
    yield b
    b.close()


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    """A real quick reproduction (fast engine, coarse grids) written to a folder."""
    from labriform.report import write_report
    from labriform.studies import QUICK, run_all, write_outputs
    out = tmp_path_factory.mktemp("reproduce")
    run = run_all(QUICK)
    written = write_outputs(run, out)
    write_report(run, out / "index.html", files=written.files, pngs=written.pngs,
                 command="labriform reproduce --quick (test)")
    return out, run


_IMAGES_JS = ("JSON.stringify(Array.from(document.images).map("
              "i => [i.id, i.complete, i.naturalWidth, i.naturalHeight]))")


def test_report_renders_with_every_image_and_no_console_errors(browser, report_dir):
    out, run = report_dir
    html_path = out / "index.html"
    # the copy moved elsewhere still renders: the page is self-contained
    alone = out.parent / f"{out.name}-alone.html"
    shutil.copy(html_path, alone)
    browser.open(alone.as_uri())
    assert browser.evaluate("document.title").startswith("labriform")
    assert browser.evaluate("document.querySelector('h1').textContent").startswith(
        "Reproducing Behbahani")
    images = json.loads(browser.evaluate(_IMAGES_JS))
    # figs 8-16, Table 2, options, design, the fin study's three and its animation (a GIF)
    n_anim = int("animation_gif" in run.results["fin_flex"].extra)
    assert n_anim == 1
    assert len(images) == len(run.results) + n_anim
    bad = [i for i in images if not (i[1] and i[2] > 100 and i[3] > 100)]
    assert not bad, f"images that did not load: {bad}"
    assert (browser.evaluate("document.querySelectorAll('figure').length")
            == len(run.results) + n_anim)
    rows = browser.evaluate("document.querySelectorAll('#table2-values tbody tr').length")
    assert rows == len(run.resolution.table_freqs)
    verdicts = browser.evaluate("Array.from(document.querySelectorAll('td.ok, td.no'))"
                                ".map(td => td.textContent)")
    assert len([v for v in verdicts if v in ("reproduced", "not reproduced")]) >= \
        len([f for f in run.findings if f.reproduced is not None])
    # laid out: the page is wide and long, not collapsed
    assert browser.evaluate("document.body.scrollHeight") > 3000
    assert browser.problems() == []
    non_local = [u for u in browser.requested_urls()
                 if not u.startswith(("file:", "data:", "about:"))]
    assert non_local == []
    png = browser.screenshot(ARTIFACTS / "report.png")
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 50_000


def test_the_checks_catch_a_broken_image_and_a_console_error(browser, tmp_path):
    page = tmp_path / "broken.html"
    page.write_text("<!DOCTYPE html><html><head><title>x</title></head><body>"
                    "<img id='a' src='missing.png'><script>console.error('boom')</script>"
                    "</body></html>")
    browser.open(page.as_uri())
    images = json.loads(browser.evaluate(_IMAGES_JS))
    assert images and images[0][2] == 0
    probs = browser.problems()
    assert any("boom" in p for p in probs)
    assert any("load failed" in p or "missing.png" in p or "ERR_FILE_NOT_FOUND" in p
               for p in probs)
