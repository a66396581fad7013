"""Screenshots of a benchmark report page for the docs, in headless Chromium (Debian's) through Playwright.

    python docs/screenshot_report.py docs/leaderboard.html docs/figures/leaderboard.png
    python docs/screenshot_report.py docs/leaderboard.html docs/figures/leaderboard_map.png --section map

The browser's flags are the browser test's (tests/browser/test_report_browser.py); ``--section`` shoots one
section of the page (``figures``, ``map``, ``summary``, ``aggregate``) instead of its first screen.
"""

import argparse
import os
import shutil
from pathlib import Path

FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync"]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("page", type=Path)
    p.add_argument("out", type=Path)
    p.add_argument("--section", default=None)
    p.add_argument("--width", type=int, default=1400)
    p.add_argument("--height", type=int, default=1000)
    args = p.parse_args()
    from playwright.sync_api import sync_playwright

    chromium = os.environ.get("CHROMIUM") or shutil.which("chromium")
    if chromium is None:
        raise SystemExit("no Chromium on PATH (Debian: apt-get install chromium)")
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=chromium, args=FLAGS)
        page = browser.new_page(viewport={"width": args.width, "height": args.height})
        page.goto(args.page.resolve().as_uri())
        page.wait_for_load_state("load")
        if args.section:
            page.locator(f"#{args.section}").screenshot(path=str(args.out))
        else:
            page.screenshot(path=str(args.out))
        browser.close()
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
