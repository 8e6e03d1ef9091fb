"""The page of ``eventswarm view`` (``eventswarm/view/page.py``): its content, its size, and the page in a real browser.

The browser tests drive Debian's headless Chromium with Selenium, through
``/usr/bin/chromedriver`` (never a downloaded driver). Without them they are
skipped, with the reason, except under CI (``CI=true``), whose ``.ci/run``
installs the browser: there a missing browser fails the tests.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT, scenario

from eventswarm.api import simulate, write_run
from eventswarm.config import legend
from eventswarm.model.states import BEACON, F1, F2
from eventswarm.view.command import report_lines
from eventswarm.view.frames import SIZE_BUDGET, TRACES, ViewReport
from eventswarm.view.page import build_figure, run_notes, write_view

CHROMIUM = Path("/usr/bin/chromium")


CHROMEDRIVER = Path("/usr/bin/chromedriver")


#: Traces that draw robots, one marker each (the ω^{F₂} beacons are a copy).
ROBOT_TRACES = {
    TRACES.index("beacons_w1"): BEACON,
    TRACES.index("foragers_f1"): F1,
    TRACES.index("foragers_f2"): F2,
}


@pytest.fixture(scope="module")
def page(dense_obstacle_run):
    out = dense_obstacle_run / "view.html"
    write_view(dense_obstacle_run, out)
    return out


def _robots_per_frame(fig) -> list[dict[int, int]]:
    out = []
    for frame in fig.frames:
        data = dict(zip(frame.traces, frame.data, strict=True))
        out.append({state: int(np.isfinite(data[i].x).sum()) for i, state in ROBOT_TRACES.items()})
    return out


@pytest.mark.parametrize(
    "case",
    [
        ("paper-obstacle", "policy=random-walk"),
        ("paper-obstacle", "policy=static"),
        ("real-robots",),
        ("particle-moving-beacons", "extensions.retire_after=10.0"),
        (
            "paper-open",
            'faults=[{kind = "kill-beacons", at = 12.0, polygon = [[0.0, 0.0], [1.5, 0.0], [1.5, 2.5], [0.0, 2.5]]}]',
        ),
        (
            "paper-open",
            'faults=[{kind = "blackout", at = 10.0, until = 20.0, polygon = [[1.0, 0.0], [2.0, 0.0], [2.0, 2.5], [1.0, 2.5]]}]',
        ),
        ("paper-open", 'faults=[{kind = "failures", at = 10.0, rate = 0.05}]'),
        (
            "paper-open",
            'faults=[{kind = "move-target", at = 12.0, center = [2.5, 0.5], radius = 0.25}]',
        ),
    ],
    ids=[
        "random-walk",
        "static",
        "real-robots",
        "moving-retiring",
        "kill-region",
        "blackout",
        "failures",
        "move-target",
    ],
)
def test_every_policy_body_extension_and_fault_gets_a_page(case, tmp_path):
    name, *sets = case
    sc = scenario(name, "swarm.n=30", "run.duration=24.0", "run.snapshot_every=2.0", *sets)
    run = simulate(sc, 0)
    fig, frames = build_figure(run)
    snaps = run.snapshots
    assert frames == len(snaps["t"]) == len(fig.frames)
    for k, drawn in enumerate(_robots_per_frame(fig)):
        for state, count in drawn.items():
            assert count == int(np.count_nonzero(snaps["state"][k] == state)), (k, state)
    labels = " ".join([str(a.text) for a in fig.layout.annotations] + [fig.layout.title.text])
    assert run_notes(run) in labels and sc.motion.body in labels
    for fault in sc.faults:
        assert (fault.kind if fault.kind != "move-target" else "𝒯 moves") in labels


def test_page_stays_within_the_budget_and_thins_above_max_frames(dense_obstacle_run, tmp_path):
    report = write_view(dense_obstacle_run, tmp_path / "v.html", max_frames=10)
    assert report.frames == 10 and report.snapshots == 81 and report.thinned
    line, warnings = report_lines(report)
    assert "10 frames of the run's 81 snapshots" in line
    assert any("--max-frames" in w for w in warnings)
    assert report.size < SIZE_BUDGET and not report.over_budget
    big = ViewReport(Path("x.html"), 401, 401, SIZE_BUDGET + 1, 1.0, 10.0)
    _, warnings = report_lines(big)
    assert any("budget" in w for w in warnings)
    assert any("run.snapshot_every=1" in w for w in warnings)


@pytest.mark.slow
def test_paper_obstacle_with_a_snapshot_every_second_is_below_the_budget(tmp_path):
    sc = scenario("paper-obstacle", "run.snapshot_every=1.0")
    out = tmp_path / "run"
    write_run(simulate(sc, 0), out, picture=False)
    report = write_view(out, tmp_path / "v.html")
    assert report.frames == 401 and not report.thinned
    assert report.size < SIZE_BUDGET, report.size


def _browser_missing() -> str | None:
    if not CHROMIUM.exists() or not CHROMEDRIVER.exists():
        return (
            f"no browser: the browser tests need Debian's chromium and chromium-driver "
            f"({CHROMIUM}, {CHROMEDRIVER}): apt-get install -y chromium chromium-driver"
        )
    try:
        import selenium  # noqa: F401
    except ImportError:
        return 'no selenium: pip install ".[test]"'
    return None


@pytest.fixture(scope="module")
def browser():
    missing = _browser_missing()
    if missing:
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI installs the browser (.ci/run), yet {missing}")
        pytest.skip(missing)
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    profile = tempfile.mkdtemp(prefix="eventswarm-chromium-")
    for flag in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--window-size=1450,1000",
        f"--user-data-dir={profile}",
    ):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    # An explicit driver path: Selenium Manager never looks for (or downloads) one.
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def _open(driver, page: Path, timeout: float = 60.0) -> float:
    """Load the page and wait until the figure and its frames are drawn; return the seconds."""
    start = time.perf_counter()
    driver.get(page.resolve().as_uri())
    while time.perf_counter() - start < timeout:
        if driver.execute_script(
            "var g = document.getElementById('view');"
            "return !!(g && g._fullLayout && g._transitionData"
            " && g._transitionData._frames.length > 0"
            " && document.querySelectorAll('.slider-rail-rect').length == 1);"
        ):
            return time.perf_counter() - start
        time.sleep(0.05)
    raise AssertionError(f"{page} was not drawn within {timeout} s")


#: Per trace drawn on the arena: its index and its points' data coordinates.
_DRAWN = """
var g = document.getElementById('view'), xa = g._fullLayout.xaxis, ya = g._fullLayout.yaxis;
var out = {};
document.querySelectorAll('.subplot.xy .scatterlayer .trace').forEach(function (t) {
  var i = t.__data__[0].trace.index, pts = [];
  t.querySelectorAll('path.point').forEach(function (p) {
    var m = /translate\\(([-0-9.e]+),\\s*([-0-9.e]+)\\)/.exec(p.getAttribute('transform'));
    if (m) pts.push([xa.p2d(parseFloat(m[1])), ya.p2d(parseFloat(m[2]))]);
  });
  out[i] = pts;
});
return out;
"""


def _drawn_robots(driver) -> dict[int, np.ndarray]:
    """State → positions of the robots drawn now, read from the page's SVG."""
    drawn = driver.execute_script(_DRAWN)
    return {
        state: np.asarray(drawn.get(str(i), []), dtype=float).reshape(-1, 2)
        for i, state in ROBOT_TRACES.items()
    }


def _slider_to(driver, k: int) -> None:
    """Click the slider's rail where step ``k`` is, as a user would."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    rail = driver.find_element(By.CSS_SELECTOR, ".slider-rail-rect")
    tick_x = driver.execute_script(
        "var r = document.querySelectorAll('.slider-tick-rect')[arguments[0]].getBoundingClientRect();"
        "return r.left + r.width / 2;",
        k,
    )
    box = driver.execute_script("return arguments[0].getBoundingClientRect().toJSON();", rail)
    dx = tick_x - (box["left"] + box["width"] / 2)
    before = _shown(driver)[2]
    ActionChains(driver).move_to_element_with_offset(rail, int(round(dx)), 0).click().perform()
    # Plotly animates asynchronously: wait until the text above the arena
    # changes (a slow machine), then a moment for the rest of the frame.
    start = time.perf_counter()
    while _shown(driver)[2] == before and time.perf_counter() - start < 10.0:
        time.sleep(0.05)
    time.sleep(0.3)


def _shown(driver) -> tuple[int, str, str]:
    """The slider's active step, the time it shows, and the text above the arena."""
    return driver.execute_script(
        "var g = document.getElementById('view'), clock = '', want = arguments[0];"
        "document.querySelectorAll('.subplot.xy .scatterlayer .trace').forEach(function (t) {"
        "  if (t.__data__[0].trace.index == want) clock = t.textContent; });"
        "return [g._fullLayout.sliders[0].active,"
        " document.querySelector('.slider-group .slider-label').textContent, clock];",
        TRACES.index("clock"),
    )


def _oracle(run_dir: Path) -> dict[str, np.ndarray]:
    with np.load(run_dir / "snapshots.npz") as npz:
        return {k: npz[k] for k in npz.files}


def _match(drawn: np.ndarray, expected: np.ndarray, tol: float = 0.01) -> bool:
    """Whether the drawn points are the expected ones, in any order (to within ``tol`` m)."""
    if drawn.shape != expected.shape:
        return False
    if not len(drawn):
        return True
    d = np.hypot(*(drawn[:, None, :] - expected[None, :, :]).transpose(2, 0, 1))
    return bool(np.all(d.min(axis=1) < tol) and np.all(d.min(axis=0) < tol))


def test_page_loads_without_console_errors(browser, page, dense_obstacle_run):
    seconds = _open(browser, page)
    logs = browser.get_log("browser")
    assert [e for e in logs if e["level"] in ("SEVERE", "WARNING")] == [], logs
    frames = browser.execute_script(
        "return document.getElementById('view')._transitionData._frames.length;"
    )
    assert frames == len(_oracle(dense_obstacle_run)["t"])
    print(f"{page.name}: {page.stat().st_size / 1e6:.1f} MB, drawn in {seconds:.1f} s")


@pytest.mark.parametrize("k", [37, 12])
def test_the_slider_shows_the_frame_of_the_chosen_time(browser, page, dense_obstacle_run, k):
    snaps = _oracle(dense_obstacle_run)
    _open(browser, page)
    _slider_to(browser, k)
    active, label, clock = _shown(browser)
    t = float(snaps["t"][k])
    beacons = int(np.count_nonzero(snaps["state"][k] == BEACON))
    assert active == k
    assert label == f"t = {t:g} s"
    assert clock.startswith(f"t = {t:.1f} s: {beacons} beacon"), clock
    drawn = _drawn_robots(browser)
    for state, xy in drawn.items():
        expected = snaps["pos"][k][snaps["state"][k] == state]
        assert _match(xy, expected), (state, len(xy), len(expected))
    assert browser.get_log("browser") == []


@pytest.mark.parametrize("k", [0, 25, 80])
def test_the_robots_drawn_are_the_snapshots(browser, page, dense_obstacle_run, k):
    snaps = _oracle(dense_obstacle_run)
    _open(browser, page)
    if k != len(snaps["t"]) - 1:  # the page opens at the last snapshot
        _slider_to(browser, k)
    assert _shown(browser)[0] == k
    drawn = _drawn_robots(browser)
    state = snaps["state"][k]
    assert sum(len(xy) for xy in drawn.values()) == int(np.count_nonzero(state >= 0))
    for s, xy in drawn.items():
        assert len(xy) == int(np.count_nonzero(state == s)), s


def _isolated(
    snaps: dict[str, np.ndarray], k: int, state: int, gap: float = 0.06, must: bool = True
) -> int:
    """A robot in ``state`` at snapshot ``k`` at least ``gap`` m from every other robot drawn.

    Of those, the one with the largest weights (a beacon with small weights
    would let a wrong weight pass for a right one). With ``must=False``, −1
    if there is none.
    """
    pos, states = snaps["pos"][k], snaps["state"][k]
    active = np.flatnonzero(states >= 0)
    best, top = -1, -1.0
    for i in np.flatnonzero(states == state):
        others = active[active != i]
        near = float(np.hypot(*(pos[others] - pos[i]).T).min()) if len(others) else math.inf
        w = snaps["weights"][k][i]
        if near >= gap and float(w.max() if state == BEACON else 0.0) > top:
            best, top = int(i), float(w.max()) if state == BEACON else 0.0
    if not must:
        return best
    assert best >= 0, f"no robot in state {state} at snapshot {k} stands alone"
    if state == BEACON:
        assert top > 0.01, f"the beacons at snapshot {k} have small weights: choose a later one"
    return best


def _hover(driver, xy: np.ndarray) -> str:
    """Move the mouse onto the robot drawn at ``xy`` and return the hover label's lines."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    plot = driver.find_element(By.CSS_SELECTOR, ".draglayer .xy .nsewdrag")
    px, py, box = driver.execute_script(
        "var g = document.getElementById('view'), xa = g._fullLayout.xaxis,"
        " ya = g._fullLayout.yaxis, r = g.getBoundingClientRect();"
        "return [r.left + xa._offset + xa.d2p(arguments[0]),"
        " r.top + ya._offset + ya.d2p(arguments[1]),"
        " arguments[2].getBoundingClientRect().toJSON()];",
        float(xy[0]),
        float(xy[1]),
        plot,
    )
    dx = px - (box["left"] + box["width"] / 2)
    dy = py - (box["top"] + box["height"] / 2)
    ActionChains(driver).move_to_element_with_offset(plot, int(round(dx)), int(round(dy))).perform()
    for _ in range(200):  # up to 10 s
        lines = driver.execute_script(
            "return Array.from(document.querySelectorAll('.hoverlayer .hovertext tspan.line'))"
            ".map(function (s) { return s.textContent; });"
        )
        if lines:
            return "\n".join(lines)
        time.sleep(0.05)
    raise AssertionError(f"no hover label at {xy}")


def _numbers(text: str) -> list[float]:
    return [float(x) for x in re.findall(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?", text)]


@pytest.mark.parametrize(("k", "state"), [(70, BEACON), (80, BEACON), (45, F1), (75, F2)])
def test_hovering_a_robot_shows_its_values(browser, page, dense_obstacle_run, k, state):
    snaps = _oracle(dense_obstacle_run)
    # The snapshot nearest k (later first) with a robot in that state standing alone.
    order = sorted(range(len(snaps["t"])), key=lambda j: (abs(j - k), j < k))
    k = next(j for j in order if _isolated(snaps, j, state, must=False) >= 0)
    i = _isolated(snaps, k, state)
    _open(browser, page)
    _slider_to(browser, k)
    assert _shown(browser)[0] == k
    text = _hover(browser, snaps["pos"][k][i])
    lines = text.split("\n")
    assert lines[0] == f"robot {i}", text
    assert lines[1].startswith(f"state {dict([(BEACON, 'B'), (F1, 'F₁'), (F2, 'F₂')])[state]}")
    w = _numbers(lines[2].replace("F₁", "").replace("F₂", ""))
    u1 = _numbers(lines[3].replace("F₁", ""))
    u2 = _numbers(lines[4].replace("F₂", ""))
    # The page shows 4 significant digits of ω and 3 of u.
    np.testing.assert_allclose(w, snaps["weights"][k][i], rtol=1e-3, atol=1e-12)
    np.testing.assert_allclose(u1, snaps["guides"][k][i, 0], rtol=5e-3, atol=1e-12)
    np.testing.assert_allclose(u2, snaps["guides"][k][i, 1], rtol=5e-3, atol=1e-12)
    np.testing.assert_allclose(_numbers(lines[-1]), snaps["pos"][k][i], atol=0.006)


def test_the_switch_colours_beacons_by_the_other_weight(browser, page, dense_obstacle_run):
    from selenium.webdriver.common.by import By

    snaps = _oracle(dense_obstacle_run)
    k = 50
    _open(browser, page)
    _slider_to(browser, k)
    buttons = [
        b
        for b in browser.find_elements(By.CSS_SELECTOR, ".updatemenu-button")
        if "beacons by" in b.text
    ]
    assert len(buttons) == 2
    buttons[1].click()
    time.sleep(0.5)
    title = browser.execute_script(
        "return Array.from(document.querySelectorAll('.colorbar .cbtitle text'))"
        ".map(function (e) { return e.textContent; });"
    )
    assert [t.replace("\u200b", "") for t in title] == ["ωF₂"]
    # The beacons drawn in colour are those of the snapshot, now by ω^{F₂} …
    drawn = browser.execute_script(
        "var want = arguments[0], out = {};"
        "document.querySelectorAll('.subplot.xy .scatterlayer .trace').forEach(function (t) {"
        "  var i = t.__data__[0].trace.index;"
        "  out[i] = Array.from(t.querySelectorAll('path.point')).map(function (p) {"
        "    return [p.style.fill, p.style.opacity]; }); });"
        "return [out[want[0]] || [], out[want[1]] || []];",
        [TRACES.index("beacons_w1"), TRACES.index("beacons_w2")],
    )
    by_w1, by_w2 = drawn
    beacons = int(np.count_nonzero(snaps["state"][k] == BEACON))
    assert len(by_w2) == len(by_w1) == beacons
    # The ω^{F₁} markers stay for the hover, transparent; the ω^{F₂} ones are seen.
    assert {o for _, o in by_w1} == {"0"} and "0" not in {o for _, o in by_w2}
    entries = browser.execute_script(
        "return Array.from(document.querySelectorAll('.legend .traces')).map(function (t) {"
        "  var p = t.querySelector('path.scatterpts');"
        "  return [t.textContent, p ? p.style.opacity : ''];});"
    )
    assert [o for name, o in entries if name == legend.BEACON.html] == ["1"], entries
    # … and hovering still shows the beacon's values.
    i = _isolated(snaps, k, BEACON)
    assert _hover(browser, snaps["pos"][k][i]).split("\n")[0] == f"robot {i}"


#: The y-axis labels of the time-series panels, top to bottom (as the page should show them).
Y_LABELS = ["round trips", "robots", "H / Hrandom", "packets"]


#: The page committed in docs/ (docs/view.md says how it is made).
DOCS_PAGE = ROOT / "docs" / "view" / "paper-obstacle.html"


def _y_titles(driver) -> list[str]:
    """The y-axis titles of the time-series panels (axes y2 … y5), as drawn."""
    return driver.execute_script(
        "return [2, 3, 4, 5].map(function (k) {"
        "  var e = document.querySelector('.g-y' + k + 'title text');"
        "  return e ? e.textContent.replace(/\u200b/g, '') : null; });"
    )


def _opens_at_the_last_snapshot(driver, snaps: dict[str, np.ndarray]) -> None:
    last = len(snaps["t"]) - 1
    t = float(snaps["t"][last])
    active, label, clock = _shown(driver)
    assert active == last and label == f"t = {t:g} s", (active, label)
    assert clock.startswith(f"t = {t:.1f} s: "), clock
    drawn = _drawn_robots(driver)
    for state, xy in drawn.items():
        assert _match(xy, snaps["pos"][last][snaps["state"][last] == state]), state


def test_the_page_opens_at_the_last_snapshot_with_labelled_panels(
    browser, page, dense_obstacle_run
):
    _open(browser, page)
    _opens_at_the_last_snapshot(browser, _oracle(dense_obstacle_run))
    assert _y_titles(browser) == Y_LABELS


def test_the_committed_page_opens_at_the_end_of_its_run(browser, tmp_path):
    """docs/view/paper-obstacle.html, regenerated as docs/view.md says, is the current page."""
    assert DOCS_PAGE.stat().st_size < SIZE_BUDGET
    _open(browser, DOCS_PAGE)
    logs = browser.get_log("browser")
    assert [e for e in logs if e["level"] in ("SEVERE", "WARNING")] == [], logs
    active, label, clock = _shown(browser)
    # paper-obstacle, seed 0, a snapshot every second: 401 snapshots, the last at T = 400 s.
    assert (active, label) == (400, "t = 400 s") and clock.startswith("t = 400.0 s: "), clock
    assert _y_titles(browser) == Y_LABELS


def _box(driver, css: str, text: str = "") -> list[dict[str, float]]:
    return driver.execute_script(
        "var want = arguments[1];"
        "return Array.from(document.querySelectorAll(arguments[0]))"
        ".filter(function (e) { return e.textContent.indexOf(want) >= 0; })"
        ".map(function (e) { return e.getBoundingClientRect().toJSON(); });",
        css,
        text,
    )


def _overlap(a: dict[str, float], b: dict[str, float]) -> bool:
    return not (
        a["right"] <= b["left"]
        or b["right"] <= a["left"]
        or a["bottom"] <= b["top"]
        or b["bottom"] <= a["top"]
    )


@pytest.mark.slow
def test_no_hover_label_covers_the_weight_switch(browser, dense_obstacle_run, tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    from eventswarm.rundir.files import load_run

    # Foragers along the arena's top and bottom edges and at its corners, where a hover
    # label reaches furthest beyond the arena, in every snapshot (whichever the page shows).
    run = load_run(dense_obstacle_run)
    sc = run.scenario
    snaps = run.snapshots
    xs = np.linspace(0.03, sc.arena.width - 0.03, 6)
    spots = [(x, y) for x in xs for y in (sc.arena.height - 0.02, 0.02)]
    chosen = np.arange(len(spots))
    snaps["pos"][:, chosen] = np.asarray(spots)
    snaps["state"][:, chosen] = F1
    out = tmp_path / "edges.html"
    write_view(run, out)
    _open(browser, out)
    switch = _box(browser, ".updatemenu-button", "beacons by")
    assert len(switch) == 2
    body = browser.find_element(By.TAG_NAME, "body")
    for xy in spots:
        ActionChains(browser).move_to_element_with_offset(body, -600, -400).perform()
        start = time.perf_counter()
        while _box(browser, ".hoverlayer .hovertext") and time.perf_counter() - start < 5.0:
            time.sleep(0.05)
        assert _hover(browser, np.asarray(xy)).startswith("robot "), xy
        (label,) = _box(browser, ".hoverlayer .hovertext")
        for button in switch:
            assert not _overlap(label, button), (xy, label, button)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A short paper-obstacle run directory with snapshots, written as ``eventswarm run`` does."""
    sc = scenario("paper-obstacle", "swarm.n=30", "run.duration=24.0", "run.snapshot_every=2.0")
    out = tmp_path_factory.mktemp("viewers") / "run"
    write_run(simulate(sc, 1), out, picture=False)
    return out


def test_the_view_hover_numbers_share_one_format(run_dir):
    from eventswarm.rundir.files import load_run
    from eventswarm.view.frames import COUNT, REAL, TIME
    from eventswarm.view.page import build_figure

    fig, _ = build_figure(load_run(run_dir))
    formats = [
        f
        for t in fig.data
        if t.hovertemplate
        for f in re.findall(r"%\{[^}:]+:([^}]*)\}", t.hovertemplate)
    ]
    assert formats and set(formats) <= {REAL, COUNT, TIME}, set(formats)
    # A robot's ω, u and position all in the one format of measured values.
    robot = next(t.hovertemplate for t in fig.data if t.name == legend.BEACON.html)
    assert re.findall(r"%\{(?:customdata\[[1-6]\]|x|y):([^}]*)\}", robot) == [REAL] * 8
