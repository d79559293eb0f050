#!/usr/bin/python3
"""binpick simulate's report.html as a person sees it: a one-part run, the page opened in
headless Chromium, its screenshot checked for the summary table, the timeline's state bands
and the pick's picture.

Usage: report_screenshot_test.py BINPICK CACHE_DIR WORK_DIR
"""
import os
import shutil
import subprocess
import sys

import png


def main():
    binpick, cache, work = sys.argv[1:4]
    out = os.path.join(work, "report_screenshot_run")
    shutil.rmtree(out, ignore_errors=True)
    run = subprocess.run([binpick, "simulate", "--parts", "1", "--seed", "8201", "--out", out, "--cache", cache],
                         capture_output=True, text=True, timeout=600)
    if run.returncode != 0:
        print(run.stdout, run.stderr)
        return 1
    report = os.path.join(out, "report.html")
    with open(report, encoding="utf-8") as f:
        page = f.read()
    # A static page: nothing it needs comes from the network.
    for needle in ("http://", "https://"):
        if needle in page.replace("http://www.w3.org/2000/svg", ""):
            print("report.html refers to the network:", needle)
            return 1
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        print("no chromium on PATH (scripts/install-deps.sh installs it)")
        return 1
    shot = os.path.join(out, "screenshot.png")
    subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                    "--window-size=1280,1400", "--screenshot=" + shot, "file://" + os.path.abspath(report)],
                   capture_output=True, timeout=120)
    if not os.path.exists(shot):
        print("chromium wrote no screenshot")
        return 1
    width, height, rows, info = png.Reader(filename=shot).asRGBA8()
    if (width, height) != (1280, 1400):
        print("screenshot is", width, "x", height)
        return 1
    counts = {"band": 0, "text": 0, "grey": 0, "white": 0}
    for row in rows:
        for x in range(0, width * 4, 4):
            r, g, b = row[x], row[x + 1], row[x + 2]
            if (r, g, b) == (0x74, 0xc4, 0x76):  # The non_collaborative band of the timeline.
                counts["band"] += 1
            elif r < 60 and g < 60 and b < 60:
                counts["text"] += 1
            elif abs(r - g) < 4 and abs(g - b) < 4 and 60 <= r <= 230:
                counts["grey"] += 1  # The depth picture's grey shades.
            elif r > 250 and g > 250 and b > 250:
                counts["white"] += 1
    print("pixels:", counts)
    ok = counts["band"] > 2000 and counts["text"] > 3000 and counts["grey"] > 20000 and counts["white"] > 100000
    print("report screenshot", "looks right" if ok else "is missing something")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
