"""The explorer page in a real browser (headless Chromium through Selenium): the readout
under the pointer equals the store's values, a click draws the cell's orbit over P
periods with its multipliers, the FRC page rebuilds a point's time history from its
harmonics, and no page makes a network request or logs a console error.

Skipped where Chromium, its driver or Selenium is missing; with
``HBGEAR_REQUIRE_BROWSER=1`` (CI) they fail instead.
"""
import base64
import os
import struct

import numpy as np
import pytest

from hbgear.frc import FRCResult
from hbgear.maps import load_map
from hbgear.report import browser, write_report

from report_inputs import close, inputs, page_data

REQUIRE = os.environ.get("HBGEAR_REQUIRE_BROWSER") == "1"


@pytest.fixture(scope="module")
def downloads(tmp_path_factory):
    return tmp_path_factory.mktemp("downloads")


@pytest.fixture(scope="module")
def driver(downloads):
    problem = browser.missing()
    if problem:
        if REQUIRE:
            pytest.fail(f"HBGEAR_REQUIRE_BROWSER=1 but {problem}")
        pytest.skip(problem)
    d = browser.chromium(downloads=downloads)
    yield d
    d.quit()


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    files = inputs(tmp_path_factory)
    root = tmp_path_factory.mktemp("report_pages")
    out = {k: root / f"{k}.html" for k in files}
    for k in files:
        write_report(files[k], out[k])
    return files, out


def _open(driver, path):
    browser.requests(driver), browser.console_errors(driver)      # forget earlier pages
    driver.get(path.as_uri())
    assert driver.execute_script("return window.hbgearReport && window.hbgearReport.ready") is True
    return driver.execute_script("return window.hbgearReport.data")


def _offline_and_clean(driver, path):
    urls = browser.requests(driver)
    assert urls and all(u == path.as_uri() for u in urls), urls
    assert browser.console_errors(driver) == []


def _mouse(driver, canvas_id, at, click=False):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    cv = driver.find_element(By.ID, canvas_id)
    chain = ActionChains(driver).move_to_element_with_offset(
        cv, int(round(at["x"] - at["width"] / 2)), int(round(at["y"] - at["height"] / 2)))
    (chain.click() if click else chain).perform()


def _readout(driver):
    from selenium.webdriver.common.by import By

    return {td.get_attribute("data-key"): td.text
            for td in driver.find_elements(By.CSS_SELECTOR, "#readout td[data-key]")}


def _num(text):
    return np.nan if text.startswith("\u2014") else float(text)


def test_map_hover_shows_the_store_values(driver, pages):
    files, out = pages
    sm = load_map(files["map"])
    d = _open(driver, out["map"])
    for i, j in ((0, 0), (2, 3), (sm.y.size - 1, sm.x.size - 1), (1, 4)):
        at = driver.execute_script("return window.hbgearReport.cellCenter('nmdc', arguments[0], "
                                   "arguments[1])", i, j)
        _mouse(driver, "map-nmdc", at)
        hover = driver.execute_script("return window.hbgearReport.state.hover")
        assert (hover["i"], hover["j"]) == (i, j)
        r = _readout(driver)
        assert float(r["x"]) == pytest.approx(sm.x[j]) and float(r["y"]) == pytest.approx(sm.y[i])
        assert r["label"] == sm.label[i, j] and int(r["period"]) == sm.period[i, j]
        precomputed = any((o["i"], o["j"]) == (i, j) for o in d["orbits"])
        assert r["precomputed"].startswith("yes" if precomputed else "no")
        assert r["impact"] == (str(sm.impact[i, j]) if sm.impact[i, j] >= 0 else "\u2014")
        for key in ("nmdc", "bmdc", "dlc", "lam_min", "lam_max"):
            assert close([_num(r[key])], [getattr(sm, key)[i, j]]), key
    _offline_and_clean(driver, out["map"])


def test_map_click_draws_the_orbit(driver, pages):
    files, out = pages
    sm = load_map(files["map"])
    d = _open(driver, out["map"])
    longest = max(d["orbits"], key=lambda o: o["period"])     # the 1/10 cells: P = 10
    assert longest["period"] > 1
    for o in (longest, d["orbits"][0]):
        i, j = o["i"], o["j"]
        at = driver.execute_script("return window.hbgearReport.cellCenter('label', arguments[0], "
                                   "arguments[1])", i, j)
        _mouse(driver, "map-label", at, click=True)
        state = driver.execute_script("return window.hbgearReport.state.selected")
        assert (state["i"], state["j"], state["nearest"]) == (i, j, False)
        drawn = driver.execute_script("return window.hbgearReport.drawn")
        P = int(sm.period[i, j])
        assert drawn["orbit"]["periods"] == P and drawn["phase"]["poincare"] == P
        assert drawn["orbit"]["samples"] == P * o["samples"] + 1
        assert drawn["multipliers"]["count"] == sm.state.shape[-1]
        assert drawn["multipliers"]["maxAbs"] == pytest.approx(o["max_mu"], rel=1e-5)
        assert drawn["orbit"]["lamMin"] == pytest.approx(sm.lam_min[i, j], abs=2e-3)
        # the shaded contact intervals: their time fractions are the metrics' (drive side
        # 1 - NMDC - BMDC, back side BMDC, from the located crossings), to the sampling
        h = 1.5 / o["samples"]
        assert drawn["orbit"]["backFraction"] == pytest.approx(sm.bmdc[i, j], abs=h)
        assert drawn["orbit"]["driveFraction"] == pytest.approx(
            1 - sm.nmdc[i, j] - sm.bmdc[i, j], abs=h)
        assert (drawn["orbit"]["contactIntervals"] > 0) == (sm.lam_max[i, j] > 1.0)
        title = driver.find_element("id", "orbit-title").text
        assert f"P = {P}" in title and sm.label[i, j] in title
        assert driver.find_element("id", "orbit-note").text == ""
        assert "max |\u03bc| = " in driver.find_element("id", "multipliers-title").text
        # the slices through the cell: its row and its column, as CSV
        rows = driver.execute_script("return window.hbgearReport.sliceCSV('x')").splitlines()
        assert len(rows) == sm.x.size + 1
        cols = rows[0].split(",")
        for jj, line in enumerate(rows[1:]):
            v = dict(zip(cols, line.split(",")))
            assert float(v["omega"]) == sm.x[jj] and v["label"] == sm.label[i, jj]
            assert close([float(v["dlc"]) if v["dlc"] else np.nan], [sm.dlc[i, jj]])
        cols = driver.execute_script("return window.hbgearReport.sliceCSV('y')").splitlines()
        assert len(cols) == sm.y.size + 1
    _offline_and_clean(driver, out["map"])


def test_map_click_elsewhere_shows_the_nearest_orbit(driver, pages):
    files, out = pages
    sm = load_map(files["map"])
    d = _open(driver, out["map"])
    have = {(o["i"], o["j"]) for o in d["orbits"]}
    qp = [(int(i), int(j)) for i, j in zip(*np.nonzero(sm.period == 0)) if (i, j) not in have][0]
    at = driver.execute_script("return window.hbgearReport.cellCenter('dlc', arguments[0], "
                               "arguments[1])", *qp)
    _mouse(driver, "map-dlc", at, click=True)
    state = driver.execute_script("return window.hbgearReport.state.selected")
    assert state["nearest"] is True and (state["i"], state["j"]) == qp
    o = d["orbits"][state["orbit"]]
    dist = min((a - qp[0]) ** 2 / (sm.y.size - 1) ** 2 + (b - qp[1]) ** 2 / (sm.x.size - 1) ** 2
               for a, b in have)
    assert (o["i"] - qp[0]) ** 2 / (sm.y.size - 1) ** 2 + \
        (o["j"] - qp[1]) ** 2 / (sm.x.size - 1) ** 2 == pytest.approx(dist)
    note = driver.find_element("id", "orbit-note").text
    assert "not precomputed" in note and "nearest precomputed orbit" in note
    _offline_and_clean(driver, out["map"])


def test_map_arrow_keys_move_the_selection(driver, pages):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.keys import Keys

    files, out = pages
    sm = load_map(files["map"])
    _open(driver, out["map"])
    driver.execute_script("window.hbgearReport.select(1, 1)")
    for key, want in ((Keys.ARROW_RIGHT, (1, 2)), (Keys.ARROW_UP, (2, 2)),
                      (Keys.ARROW_DOWN, (1, 2)), (Keys.ARROW_LEFT, (1, 1))):
        ActionChains(driver).send_keys(key).perform()
        s = driver.execute_script("return window.hbgearReport.state.selected")
        assert (s["i"], s["j"]) == want
        assert _readout(driver)["label"] == sm.label[want]
    _offline_and_clean(driver, out["map"])


def test_panels_export_png(driver, pages):
    _, out = pages
    _open(driver, out["map"])
    for panel in ("map-label", "orbit", "phase", "multipliers", "slice-x"):
        url = driver.execute_script("return window.hbgearReport.panelPNG(arguments[0])", panel)
        assert url.startswith("data:image/png;base64,")
        png = base64.b64decode(url.split(",", 1)[1])
        w, h = struct.unpack(">II", png[16:24])
        size = driver.execute_script("var c = document.getElementById(arguments[0]); "
                                     "return [c.width, c.height]", panel)
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and [w, h] == size
    _offline_and_clean(driver, out["map"])


def test_frc_page(driver, pages):
    files, out = pages
    f = FRCResult.load(files["frc"])
    _open(driver, out["frc"])
    m = f.omega.size
    for k in (0, m // 3, m // 2, m - 1):
        at = driver.execute_script("return window.hbgearReport.pointCenter('lam', arguments[0], "
                                   "'max')", k)
        _mouse(driver, "lam-extremes", at, click=True)
        sel = driver.execute_script("return window.hbgearReport.state.selected")
        kk = sel["k"]
        # the pointer picks the point under it (or one drawn at the same place)
        assert abs(f.omega[kk] - f.omega[k]) < 1e-3 * (f.omega[-1] - f.omega[0]) + 1e-12
        r = _readout(driver)
        assert float(r["omega"]) == pytest.approx(f.omega[kk], rel=1e-7)
        assert r["stable"] == ("yes" if f.stable[kk] else "no")
        drawn = driver.execute_script("return window.hbgearReport.drawn")
        # the page's time history from the harmonics: its extremes are the file's
        span = f.lam_max[kk] - f.lam_min[kk]
        assert drawn["orbit"]["lamMin"] == pytest.approx(f.lam_min[kk], abs=1e-3 * span + 1e-9)
        assert drawn["orbit"]["lamMax"] == pytest.approx(f.lam_max[kk], abs=1e-3 * span + 1e-9)
        assert drawn["orbit"]["periods"] == f.subharmonic
        assert drawn["multipliers"]["count"] == 2 * f.n
        mu = np.max(np.abs(f.multipliers[kk]))
        assert drawn["multipliers"]["maxAbs"] == pytest.approx(mu, rel=1e-5)
    drawn = driver.execute_script("return window.hbgearReport.drawn.curves")
    assert drawn == {"points": m, "dofs": f.n, "special": len(f.special_points)}
    driver.find_element("id", "show-dof-0").click()          # hide the DOF's amplitude
    assert driver.execute_script("return window.hbgearReport.drawn.curves.dofs") == f.n - 1
    csv = driver.execute_script("return window.hbgearReport.curveCSV()").splitlines()
    assert len(csv) == m + 1
    _offline_and_clean(driver, out["frc"])


def test_sweep_page(driver, pages):
    files, out = pages
    d = page_data(out["sweep"])
    _open(driver, out["sweep"])
    k = len(d["points"]) // 2
    driver.execute_script("window.hbgearReport.selectPoint(arguments[0])", k)
    r = _readout(driver)
    assert float(r["omega"]) == pytest.approx(d["points"][k]["omega"])
    assert r["label"] == d["points"][k]["label"]
    drawn = driver.execute_script("return window.hbgearReport.drawn.bifurcation")
    assert drawn["points"] == len(d["points"])
    assert drawn["poincare"] == sum(len(p["poincare"]) for p in d["points"])
    _offline_and_clean(driver, out["sweep"])


def test_map_draws_bifurcation_curves(driver, pages, tmp_path):
    """Curves in the store (continued bifurcation curves) are drawn over every map."""
    import json
    import shutil

    files, _ = pages
    store = tmp_path / "store"
    shutil.copytree(files["map"], store)
    m = json.loads((store / "manifest.json").read_text())
    m["curves"] = [{"kind": "pd", "omega": [1.3, 1.4, 1.5], "alpha": [0.1, 0.25, 0.4]},
                   {"kind": "fold", "omega": [1.6, 1.65], "alpha": [0.2, 0.4]}]
    (store / "manifest.json").write_text(json.dumps(m))
    page = tmp_path / "curves.html"
    write_report(store, page, orbits=2)
    _open(driver, page)
    drawn = driver.execute_script("return window.hbgearReport.drawn")
    for f in ("label", "nmdc", "bmdc", "dlc"):
        assert drawn[f"map-{f}"]["curves"] == 2
        assert "fold curve" in drawn[f"map-{f}"]["legend"]
    _offline_and_clean(driver, page)


def test_export_buttons_download_png_and_csv(driver, pages, downloads):
    """The PNG and CSV buttons save the panel and the slice (the files the user gets)."""
    import time

    from selenium.webdriver.common.by import By

    files, out = pages
    sm = load_map(files["map"])
    _open(driver, out["map"])
    driver.execute_script("window.hbgearReport.select(2, 3)")
    for panel, name in (("orbit", "orbit.png"), ("slice-x", "slice_omega.csv")):
        buttons = driver.find_elements(By.CSS_SELECTOR, f"#{panel}-panel .tools button")
        want = "CSV" if name.endswith(".csv") else "PNG"
        [b for b in buttons if b.text == want][0].click()
        path = downloads / name
        for _ in range(100):
            if path.exists() and path.stat().st_size:
                break
            time.sleep(0.05)
        assert path.exists(), sorted(p.name for p in downloads.iterdir())
    assert (downloads / "orbit.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = (downloads / "slice_omega.csv").read_text().splitlines()
    assert rows[0].startswith("omega,alpha,label") and len(rows) == sm.x.size + 1
    assert [r.split(",")[2] for r in rows[1:]] == sm.label[2].tolist()
    urls = browser.requests(driver)
    assert all(u.startswith(("file:", "data:")) for u in urls), urls
    assert browser.console_errors(driver) == []
