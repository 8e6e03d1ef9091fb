"""The two screenshots of docs/view.md, taken of the committed page in headless Chromium.

Usage::

    python analysis/view_screenshots.py [--docs]

Opens ``docs/view/paper-obstacle.html`` (made as docs/view.md says) in Debian's
headless Chromium through ``/usr/bin/chromedriver`` (Selenium, the ``test``
extra), and writes

- ``docs/img/view-paper-obstacle.png``: the page as it opens, at the last snapshot;
- ``docs/img/view-paper-obstacle-hover.png``: at t = 120 s, hovering the beacon nearest
  the centre of 𝒮.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time

import numpy as np
from docblock import ROOT, add_output_options, output_root  # noqa: E402

import eventswarm as es

PAGE = ROOT / "docs" / "view" / "paper-obstacle.html"
HOVER_T = 120.0


def _driver():  # type: ignore[no-untyped-def]
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = "/usr/bin/chromium"
    profile = tempfile.mkdtemp(prefix="eventswarm-chromium-")
    for flag in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--hide-scrollbars",
        "--window-size=1450,1000",
        f"--user-data-dir={profile}",
    ):
        options.add_argument(flag)
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options), profile


def _wait_drawn(driver, timeout: float = 120.0) -> None:  # type: ignore[no-untyped-def]
    start = time.perf_counter()
    while time.perf_counter() - start < timeout:
        if driver.execute_script(
            "var g = document.getElementById('view');"
            "return !!(g && g._fullLayout && g._transitionData"
            " && g._transitionData._frames.length > 0);"
        ):
            time.sleep(1.0)
            return
        time.sleep(0.1)
    raise SystemExit(f"{PAGE} was not drawn within {timeout:g} s")


def _hover_nest_beacon(driver) -> None:  # type: ignore[no-untyped-def]
    """Show the frame at HOVER_T and hover the beacon nearest the centre of 𝒮."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    driver.execute_script(
        "var g = document.getElementById('view');"
        "return Plotly.animate(g, [arguments[0]], {frame: {duration: 0, redraw: false},"
        " mode: 'immediate', transition: {duration: 0}});",
        str(round(HOVER_T)),
    )
    time.sleep(1.0)
    from eventswarm.config.legend import BEACON

    xy = driver.execute_script(
        "var name = arguments[0], g = document.getElementById('view'), t = g._fullData.filter("
        "function (d) { return d.name === name && d.visible === true; })[0];"
        "return [Array.from(t.x), Array.from(t.y)];",
        BEACON.html,
    )
    pts = np.column_stack([np.asarray(xy[0], float), np.asarray(xy[1], float)])
    nest = np.asarray(es.load_scenario("paper-obstacle")[0].nest.center, float)
    target = pts[np.nanargmin(np.hypot(*(pts - nest).T))]
    plot = driver.find_element(By.CSS_SELECTOR, ".draglayer .xy .nsewdrag")
    px, py, box = driver.execute_script(
        "var g = document.getElementById('view'), xa = g._fullLayout.xaxis,"
        " ya = g._fullLayout.yaxis, r = g.getBoundingClientRect();"
        "return [r.left + xa._offset + xa.d2p(arguments[0]),"
        " r.top + ya._offset + ya.d2p(arguments[1]),"
        " arguments[2].getBoundingClientRect().toJSON()];",
        float(target[0]),
        float(target[1]),
        plot,
    )
    dx = px - (box["left"] + box["width"] / 2)
    dy = py - (box["top"] + box["height"] / 2)
    ActionChains(driver).move_to_element_with_offset(plot, round(dx), round(dy)).perform()
    time.sleep(1.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_output_options(ap, "view-screenshots")
    args = ap.parse_args()
    img = output_root(args) / "docs" / "img"
    driver, profile = _driver()
    try:
        driver.get(PAGE.resolve().as_uri())
        _wait_drawn(driver)
        driver.save_screenshot(str(img / "view-paper-obstacle.png"))
        _hover_nest_beacon(driver)
        driver.save_screenshot(str(img / "view-paper-obstacle-hover.png"))
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)
    print(f"wrote {img}/view-paper-obstacle.png and view-paper-obstacle-hover.png")


if __name__ == "__main__":
    main()
