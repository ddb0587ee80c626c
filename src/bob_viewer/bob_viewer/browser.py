"""The page in a real browser: headless Chromium (Debian's `chromium` and
`chromium-driver`) driven with selenium, for the viewer's check and its test.

`Browser` opens the page at an exact viewport size, reads the status line (the sim
time drawn, where the camera looks), clicks buttons and checkboxes and types into
fields by their labels, as a user would, and takes screenshots. `project` is the page's
camera (three.js' perspective camera: vertical field of view, Z up): where a world point
lands in a screenshot.
"""
from __future__ import annotations

import io
import re
import shutil
import threading
import time
from typing import Callable, Optional

import numpy as np

CHROMIUM = ("chromium", "chromium-browser")
INSTALL_HINT = "install it with `BOB_BROWSER=1 tools/setup.sh` (Debian's chromium and chromium-driver)"


class BrowserMissing(RuntimeError):
    pass


def find_chromium() -> tuple[str, str]:
    """(browser, driver) executables; BrowserMissing says how to get them."""
    browser = next((p for p in map(shutil.which, CHROMIUM) if p), None)
    driver = shutil.which("chromedriver")
    if browser is None or driver is None:
        missing = [n for n, p in (("chromium", browser), ("chromedriver", driver)) if p is None]
        raise BrowserMissing(f"no {' and no '.join(missing)} on PATH: {INSTALL_HINT}")
    return browser, driver


class Browser:
    def __init__(self, width: int = 960, height: int = 640):
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service

        binary, driver = find_chromium()
        options = webdriver.ChromeOptions()
        options.binary_location = binary
        for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--enable-unsafe-swiftshader",
                    "--ignore-gpu-blocklist", "--disable-background-timer-throttling",
                    "--disable-renderer-backgrounding", f"--window-size={width},{height}"):
            options.add_argument(arg)
        self.driver = webdriver.Chrome(service=Service(driver), options=options)
        self.width, self.height = width, height
        # The viewport itself, exactly (the window size includes the browser's frame).
        self.driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", {
            "width": width, "height": height, "deviceScaleFactor": 1, "mobile": False})

    def open(self, url: str) -> None:
        self.driver.get(url)

    # -- reading -------------------------------------------------------------------
    def status(self) -> dict:
        """The status line: {'t': sim time drawn or None, 'shift': (x, y) the world is moved
        by to keep Bob in view, or None, 'text'}."""
        got = self.driver.execute_script(
            "const e = document.getElementById('bob-status');"
            "return e ? [e.dataset.t || null, e.dataset.shift || null, e.textContent] : null;")
        if not got:
            return {"t": None, "shift": None, "text": ""}
        t, shift, text = got
        return {"t": float(t) if t else None, "shift": tuple(float(v) for v in shift.split()) if shift else None,
                "text": text}

    def events(self) -> str:
        return self.driver.execute_script(
            "const e = document.getElementById('bob-events'); return e ? e.innerText : '';") or ""

    def wait(self, condition: Callable[[], object], timeout: float, what: str) -> object:
        end = time.monotonic() + timeout
        while True:
            value = condition()
            if value:
                return value
            if time.monotonic() > end:
                raise TimeoutError(f"the page did not show {what} within {timeout:g} s "
                                   f"(status: {self.status()['text']!r}; events: {self.events()[:400]!r})")
            time.sleep(0.1)

    def watch_updates(self, seconds: float) -> tuple[list[tuple[float, float]], float]:
        """The page's updates as it paints them: on every animation frame for `seconds`,
        the status line's sim time if it changed, with the wall time (epoch s). Returns
        (updates, animation frames a second)."""
        script = """
            const done = arguments[arguments.length - 1], ms = arguments[0];
            const out = []; let last = null, frames = 0; const start = performance.now();
            function tick() {
                frames++;
                const e = document.getElementById('bob-status');
                const t = e ? e.dataset.t : null;
                if (t && t !== last) { out.push([Date.now() / 1000, parseFloat(t)]); last = t; }
                if (performance.now() - start < ms) requestAnimationFrame(tick);
                else done([out, frames * 1000 / (performance.now() - start)]);
            }
            requestAnimationFrame(tick);"""
        self.driver.set_script_timeout(seconds + 30)
        updates, fps = self.driver.execute_async_script(script, seconds * 1000)
        return [tuple(u) for u in updates], float(fps)

    # -- doing ---------------------------------------------------------------------
    def click_button(self, text: str) -> None:
        from selenium.webdriver.common.by import By
        self.driver.find_element(By.XPATH, f"//button[normalize-space()='{text}']").click()

    def _labelled(self, label: str):
        """The input a label names: the first one after it (viser puts it beside its label)."""
        from selenium.webdriver.common.by import By
        return self.driver.find_element(By.XPATH, f"//label[normalize-space()='{label}']/following::input[1]")

    def type_into(self, label: str, text: str) -> None:
        from selenium.webdriver.common.keys import Keys
        field = self._labelled(label)
        field.send_keys(Keys.CONTROL, "a")
        field.send_keys(Keys.DELETE)
        field.send_keys(text)

    def set_checkbox(self, label: str, on: bool) -> None:
        box = self._labelled(label)
        if box.is_selected() != on:
            self.driver.execute_script("arguments[0].click();", box)

    def dismiss_notifications(self) -> None:
        """Close the page's notices (Chromium here renders WebGL in software, and says so)."""
        self.driver.execute_script(
            "document.querySelectorAll('.mantine-Notification-closeButton').forEach(b => b.click());")

    def screenshot(self) -> np.ndarray:
        """The viewport as an RGB array (height, width, 3)."""
        import imageio.v3 as iio
        return np.asarray(iio.imread(io.BytesIO(self.driver.get_screenshot_as_png())))[..., :3]

    def close(self) -> None:
        self.driver.quit()


def project(points: np.ndarray, position, look_at, fov_deg: float, width: int, height: int) -> np.ndarray:
    """Pixel (column, row) of each world point in a view from `position` towards `look_at`,
    Z up, `fov_deg` vertical; NaN for points behind the camera."""
    position, look_at = np.asarray(position, float), np.asarray(look_at, float)
    forward = (look_at - position) / np.linalg.norm(look_at - position)
    right = np.cross(forward, (0.0, 0.0, 1.0))
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    rel = np.asarray(points, float) - position
    depth = rel @ forward
    focal = (height / 2) / np.tan(np.radians(fov_deg) / 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        col = width / 2 + focal * (rel @ right) / depth
        row = height / 2 - focal * (rel @ up) / depth
    out = np.stack([col, row], axis=-1)
    out[depth <= 0] = np.nan
    return out


def drawn_mask(with_it: np.ndarray, without_it: np.ndarray, threshold: int = 40) -> np.ndarray:
    """Pixels that differ between two screenshots of one frozen frame: what was drawn."""
    return np.abs(with_it.astype(int) - without_it.astype(int)).sum(axis=-1) > threshold


def sample(mask: np.ndarray, pixels: np.ndarray, radius: int = 2) -> np.ndarray:
    """Whether the mask is set anywhere within `radius` pixels of each pixel (False off-image)."""
    h, w = mask.shape
    out = np.zeros(len(pixels), bool)
    for i, (c, r) in enumerate(pixels):
        if not (np.isfinite(c) and np.isfinite(r)):
            continue
        c, r = int(round(c)), int(round(r))
        if 0 <= c < w and 0 <= r < h:
            out[i] = mask[max(r - radius, 0):r + radius + 1, max(c - radius, 0):c + radius + 1].any()
    return out


def wait_for_http(url: str, timeout: float, alive: Optional[Callable[[], bool]] = None) -> float:
    """Wait until `url` answers; the seconds it took. `alive()` False: give up at once."""
    import urllib.request
    start = time.monotonic()
    while True:
        try:
            urllib.request.urlopen(url, timeout=2).read(64)
            return time.monotonic() - start
        except OSError:
            if time.monotonic() - start > timeout or (alive is not None and not alive()):
                raise TimeoutError(f"nothing answers at {url} after {time.monotonic() - start:.1f} s") from None
            time.sleep(0.1)


_STATUS_T = re.compile(rb'data-t=\\?"([0-9.]+)')


class PageReader:
    """A page that takes the viewer's stream and draws nothing: a websocket client of
    viser's protocol, connected for as long as it runs (on a thread of its own). What the
    benchmark connects so the viewer does all of its work for a watcher, without a
    browser's rendering on the same cores. `updates` are (arrival, epoch s; sim time) of
    each status line that came: the frames as the page gets them, before any drawing."""

    def __init__(self, url: str, timeout: float = 120.0):
        import viser
        self.url = url.replace("http://", "ws://")
        self.subprotocol = f"viser-v{viser.__version__}"
        self.timeout = timeout
        self.messages = self.bytes = 0
        self.updates: list[tuple[float, float]] = []
        self.connected_at: Optional[float] = None        # time.perf_counter()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        import msgspec
        from websockets.exceptions import ConnectionClosed
        from websockets.sync.client import connect
        try:
            wait_for_http(self.url.replace("ws://", "http://"), self.timeout, lambda: not self._stop.is_set())
        except TimeoutError:
            return
        with connect(self.url, subprotocols=[self.subprotocol], max_size=None, open_timeout=30) as ws:
            # viser counts a page as there once it has said where its camera is, as a browser does.
            ws.send(msgspec.msgpack.encode({
                "type": "ViewerCameraMessage", "wxyz": (1.0, 0.0, 0.0, 0.0), "position": (3.0, 3.0, 3.0),
                "fov": 0.87, "near": 0.01, "far": 1000.0, "image_height": 640, "image_width": 960,
                "look_at": (0.0, 0.0, 0.0), "up_direction": (0.0, 0.0, 1.0)}))
            self.connected_at = time.perf_counter()
            while not self._stop.is_set():
                try:
                    data = ws.recv(timeout=0.2)
                except TimeoutError:
                    continue
                except ConnectionClosed:
                    return
                self.messages += 1
                self.bytes += len(data)
                t = _status_time(data)
                if t is not None:
                    self.updates.append((time.time(), t))

    def __enter__(self) -> "PageReader":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(timeout=5)


def _status_time(data: bytes) -> Optional[float]:
    """The sim time in a window's status line, if it has one. viser's wire format (its
    infra._infra: sizes, then zstd-compressed msgpack of the window's messages, then the
    raw arrays): the msgpack part decompressed and searched for the status' data-t."""
    import zstandard
    if len(data) < 16:
        return None
    size, packed = int.from_bytes(data[:8], "little"), int.from_bytes(data[8:16], "little")
    try:
        inner = zstandard.ZstdDecompressor().decompress(data[16:16 + packed], max_output_size=size)
    except zstandard.ZstdError:
        return None
    found = _STATUS_T.findall(inner)
    return float(found[-1]) if found else None
