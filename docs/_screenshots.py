"""Screenshots of the design-chart explorer for the docs (docs/_static/report_*.png).

Renders the explorer pages of a map store and of an FRC file in headless Chromium
(``pip install -e ".[browser]"`` and ``apt-get install chromium chromium-driver``)
and saves three PNGs: the maps with the readout, a selected cell's orbit panels and
slices, and the FRC page.  Without ``--map``/``--frc`` it computes a 41 x 41 map of
the miter gear with its bifurcation curves (about a minute) and an FRC (about ten seconds) first::

    python docs/_screenshots.py [--map STORE] [--frc FRC.json] [--out docs/_static]
"""
import argparse
import io
import os
import sys
import tempfile

import numpy as np

from hbgear.cli import main
from hbgear.maps import load_map
from hbgear.report import browser, write_report

HERE = os.path.dirname(os.path.abspath(__file__))

WINDOW = (1480, 2400)        # tall enough for a whole map page
COLOURS = 256                # palette of the saved PNGs (they stay well under 300 KB)


def _save(png, box, path):
    from PIL import Image

    img = Image.open(io.BytesIO(png)).convert("RGB")
    if box is not None:
        img = img.crop(tuple(int(round(v)) for v in box))
    img.quantize(COLOURS, method=Image.Quantize.MEDIANCUT).save(path, optimize=True)
    print(f"{path}: {img.size[0]} x {img.size[1]}, {os.path.getsize(path) / 1e3:.0f} kB")


def _box(driver, *ids, pad=8):
    rects = [driver.execute_script("var r = document.getElementById(arguments[0])"
                                   ".getBoundingClientRect(); return [r.left, r.top, r.right, "
                                   "r.bottom]", i) for i in ids]
    a = np.array(rects)
    return (a[:, 0].min() - pad, a[:, 1].min() - pad, a[:, 2].max() + pad, a[:, 3].max() + pad)


def shoot_map(driver, page, sm, out):
    driver.get(page.as_uri() if hasattr(page, "as_uri") else "file://" + os.path.abspath(page))
    d = driver.execute_script("return window.hbgearReport.data")
    # a period-doubled orbit shows the P periods, the Poincare points and the slices best
    orbits = sorted(d["orbits"], key=lambda o: (o["period"] != 2, -o["period"]))
    o = orbits[0]
    driver.execute_script("window.hbgearReport.select(arguments[0], arguments[1]);"
                          "window.hbgearReport.hover(arguments[0], arguments[1])", o["i"], o["j"])
    png = driver.get_screenshot_as_png()
    _save(png, _box(driver, "map-label-panel", "map-dlc-panel", "selection-panel"),
          os.path.join(out, "report_map.png"))
    _save(png, _box(driver, "cell-panels", "slice-panels"),
          os.path.join(out, "report_orbit.png"))


def shoot_frc(driver, page, out):
    driver.get("file://" + os.path.abspath(page))
    d = driver.execute_script("return window.hbgearReport.data")
    unstable = [k for k, s in enumerate(d["stable"]) if not s]
    k = unstable[len(unstable) // 2] if unstable else len(d["omega"]) // 2
    driver.execute_script("window.hbgearReport.selectPoint(arguments[0]);"
                          "window.hbgearReport.hoverPoint(arguments[0])", k)
    _save(driver.get_screenshot_as_png(), _box(driver, "amplitude-panel", "multipliers-panel",
                                               "readout-panel"),
          os.path.join(out, "report_frc.png"))


def main_(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--map", help="a map store (default: compute a 41 x 41 one, with its curves)")
    p.add_argument("--frc", help="an FRC file (default: compute one)")
    p.add_argument("--out", default=os.path.join(HERE, "_static"))
    args = p.parse_args(argv)
    problem = browser.missing()
    if problem:
        sys.exit(f"cannot take screenshots: {problem}")
    tmp = tempfile.mkdtemp(prefix="hbgear_shots_")
    store = args.map or os.path.join(tmp, "store")
    if not args.map:
        main(["map", "--preset", "miter7", "--plane", "omega:alpha", "--grid",
              "1.2:1.7:41,0.05:0.55:41", "--workers", "2", "--curves", "--out", store,
              "--quiet"])
    frc = args.frc or os.path.join(tmp, "frc.json")
    if not args.frc:
        main(["frc", "--preset", "miter7", "--set", "alpha=0.1", "--omega", "1.2:1.7",
              "--harmonics", "7", "--out", frc])
    os.makedirs(args.out, exist_ok=True)
    pages = os.path.join(tmp, "map.html"), os.path.join(tmp, "frc.html")
    write_report(store, pages[0])
    write_report(frc, pages[1])
    driver = browser.chromium(WINDOW)
    try:
        shoot_map(driver, pages[0], load_map(store), args.out)
        shoot_frc(driver, pages[1], args.out)
    finally:
        driver.quit()


if __name__ == "__main__":
    main_()
