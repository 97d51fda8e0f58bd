"""The README's picture of the explorer: served, driven and photographed in headless
chromium (Debian's, through its chromedriver) as a user would use it: vehicle I pinned as
the reference, then a wider track on softer springs.

Usage: python scripts/explorer-screenshot.py [docs/img/explorer.png]
"""

import pathlib
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).parents[1] / "tests"))
import browser  # noqa: E402  (the tests' page driver)


def main(out: str) -> None:
    with browser.served("I") as url, browser.chromium("/usr/bin/chromium", "/usr/bin/chromedriver") as driver:
        driver.get(url)
        browser.wait_for(driver, 'td.tp-out[data-name="mmp"]')
        browser.wait_for(driver, ".tp-pin", "button").click()
        time.sleep(1.0)
        browser.type_into(driver, "track_width", "0.75")
        time.sleep(1.5)
        box = browser.type_into(driver, "wheel_stiffness", "300, 300, 300, 300, 300, 300, 300")
        time.sleep(1.5)
        driver.execute_script("arguments[0].blur(); window.scrollTo(0, 0)", box)
        time.sleep(0.5)
        driver.save_screenshot(out)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "docs/img/explorer.png")
