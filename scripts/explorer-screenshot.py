"""The README's picture of the explorer: served, driven and photographed in headless
chromium (Debian's, through its chromedriver) as a user would use it: vehicle I, the
design pinned as a reference, then a wider track and the CG moved forward.

Usage: python scripts/explorer-screenshot.py [docs/img/explorer.png]
"""

import socket
import subprocess
import sys
import time
import urllib.request

from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.keys import Keys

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


def main(out: str) -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    server = subprocess.Popen(
        [sys.executable, "-m", "trackpressure", "explore", "I", "--port", str(port), "--no-browser"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    opts = Options()
    opts.binary_location = "/usr/bin/chromium"
    for arg in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--window-size=1600,1100",
    ):
        opts.add_argument(arg)
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
    try:
        url = f"http://127.0.0.1:{port}/"
        for _ in range(100):
            try:
                urllib.request.urlopen(url, timeout=2).close()
                break
            except OSError:
                time.sleep(0.3)
        driver.get(url)
        time.sleep(4)

        def type_into(field: str, text: str) -> None:
            box = driver.execute_script(FIND, f".tp-field-{field}", "input")
            driver.execute_script("arguments[0].value = ''", box)
            box.send_keys(text, Keys.ENTER)
            time.sleep(1.5)

        driver.execute_script(FIND, ".tp-pin", "button").click()
        time.sleep(1.0)
        type_into("track_width", "0.75")
        type_into("wheel_stiffness", "300, 300, 300, 300, 300, 300, 300")
        driver.execute_script(FIND, ".tp-pin", "button").send_keys(Keys.TAB)  # the focus off the boxes
        driver.execute_script("window.scrollTo(0, 0)")
        time.sleep(0.5)
        driver.save_screenshot(out)
    finally:
        driver.quit()
        server.terminate()


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "docs/img/explorer.png")
