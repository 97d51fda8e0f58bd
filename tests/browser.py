"""Driving the explorer's page in headless chromium (Debian's, through its chromedriver;
no browser download): serve the app, open a driver, find elements through the shadow roots
Panel and Bokeh render into, read what they show, type into an input box. Used by
tests/test_explore.py and scripts/explorer-screenshot.py."""

from __future__ import annotations

import contextlib
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Callable, Iterator
from typing import Any

#: the first element matching a selector anywhere (through every shadow root), and with a
#: second selector the first match of that inside the first (its shadow root or itself)
FIND = """
const [hostSelector, innerSelector] = arguments;
function deep(root, sel) {
  const hit = root.querySelector(sel);
  if (hit) return hit;
  for (const el of root.querySelectorAll('*')) {
    if (el.shadowRoot) { const h = deep(el.shadowRoot, sel); if (h) return h; }
  }
  return null;
}
const host = deep(document, hostSelector);
if (!host || !innerSelector) return host;
return deep(host.shadowRoot || host, innerSelector) || deep(host, innerSelector);
"""


@contextlib.contextmanager
def served(vehicle: str = "I", cwd: str | None = None, timeout: float = 60.0) -> Iterator[str]:
    """``trackpressure explore VEHICLE`` on a free loopback port; yields its URL once the
    page answers, stops it afterwards."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    proc = subprocess.Popen(
        [sys.executable, "-m", "trackpressure", "explore", vehicle, "--port", str(port), "--no-browser"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        cwd=cwd,
    )
    url = f"http://127.0.0.1:{port}/"
    deadline = time.time() + timeout
    try:
        while True:
            try:
                with urllib.request.urlopen(url, timeout=2) as r:
                    if r.status == 200:
                        break
            except OSError:
                if proc.poll() is not None or time.time() > deadline:
                    proc.kill()
                    out = proc.stdout.read() if proc.stdout else ""
                    raise RuntimeError(f"the explorer did not start: {out}") from None
                time.sleep(0.3)
        yield url
    finally:
        proc.terminate()
        proc.wait(timeout=10)
        if proc.stdout:
            proc.stdout.close()


@contextlib.contextmanager
def chromium(binary: str, driver_path: str, size: str = "1600,1100") -> Iterator[Any]:
    """A headless chromium driven by Selenium through the given chromedriver."""
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    opts = Options()
    opts.binary_location = binary
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", f"--window-size={size}"):
        opts.add_argument(arg)
    driver = webdriver.Chrome(service=Service(driver_path), options=opts)
    try:
        yield driver
    finally:
        driver.quit()


def text(driver: Any, el: Any) -> str:
    """What an element shows (its text content: inside a shadow root WebDriver's own
    rendered-text reading sees nothing)."""
    return str(driver.execute_script("return arguments[0].textContent", el)).strip()


def wait_for(
    driver: Any, host: str, inner: str | None = None, shows: Callable[[str], bool] | None = None, timeout: float = 30
) -> Any:
    """The element (``FIND``'s), once it is there and what it shows passes ``shows``."""
    deadline = time.time() + timeout
    seen = None
    while time.time() < deadline:
        el = driver.execute_script(FIND, host, inner)
        seen = None if el is None else text(driver, el)
        if el is not None and (shows is None or shows(seen)):
            return el
        time.sleep(0.2)
    msg = driver.execute_script(FIND, ".tp-message", "div")
    message = text(driver, msg) if msg is not None else ""
    raise AssertionError(f"{host} {inner or ''}: not shown in {timeout} s (it shows {seen!r}; message {message!r})")


def type_into(driver: Any, field: str, value: str) -> Any:
    """Type over the value of a design field's box and press Enter, as a user does."""
    from selenium.webdriver.common.keys import Keys

    box = wait_for(driver, f".tp-field-{field}", "input")
    driver.execute_script("arguments[0].value = ''", box)  # the old value selected, typed over
    box.send_keys(value, Keys.ENTER)
    return box
