"""The benchmark's report page in a real browser: headless Chromium (Debian's package) driven by Playwright.

Run by ``make test-browser`` (CI: its own step, beside the other suites); skipped, with the reason, where no
Chromium or Playwright is installed, except under CI, where a missing browser fails. The screenshot goes to
``build/test-results/report.png``.
"""

import json
import os
import shutil
import sys
from pathlib import Path

import pytest

from marine_formation.cli import main as cli

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/: the planted run of test_user_errors

CI = os.environ.get("CI") == "true"
CHROMIUM = os.environ.get("CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")
# The probe's flags: this machine's network is closed, so Chromium's background connections are switched off
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync"]
SCREENSHOT = Path(__file__).resolve().parents[2] / "build" / "test-results" / "report.png"


def _need(condition: bool, reason: str) -> None:
    if not condition:
        (pytest.fail if CI else pytest.skip)(reason)


@pytest.fixture(scope="module")
def browser():
    _need(CHROMIUM is not None, "no Chromium on PATH (Debian: apt-get install chromium; make test-browser installs "
                                "it under CI)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _need(False, "Playwright is not installed (pip install 'marine-formation[browser]')")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "run"
    assert cli(["benchmark", "--scenarios", "nominal,rtk", "--controllers", "eso_dsc_robust,eso_dsc,pd", "--seeds",
                "3", "--seconds", "120", "--series", "--report", "--out", str(out), "--quiet"]) == 0
    return out / "report.html"


@pytest.fixture
def page(browser, report):
    page = browser.new_page(viewport={"width": 1400, "height": 900})
    problems = []
    page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page.on("requestfailed", lambda r: problems.append(f"request failed: {r.url}"))
    page.goto(report.as_uri())
    page.wait_for_load_state("load")
    yield page
    page.close()
    assert not problems, problems


def test_the_page_loads_every_figure_without_a_console_error(page):
    images = page.evaluate("Array.from(document.images).map(i => [i.complete, i.naturalWidth, i.naturalHeight])")
    assert len(images) == 7
    assert all(done and w > 300 and h > 200 for done, w, h in images), images
    SCREENSHOT.parent.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SCREENSHOT))
    assert SCREENSHOT.stat().st_size > 10_000


def _column(page, table: str, index: int) -> list[float]:
    return page.evaluate(f"Array.from(document.querySelectorAll('{table} tbody tr')).map("
                         f"r => parseFloat(r.cells[{index}].dataset.sort))")


def test_the_summary_table_sorts_by_a_clicked_column(page):
    header = page.locator("#summary th", has_text="late RMS")
    index = page.evaluate("Array.from(document.querySelectorAll('#summary th')).findIndex("
                          "h => h.textContent.startsWith('late RMS'))")
    before = _column(page, "#summary", index)
    header.click()
    assert header.get_attribute("aria-sort") == "ascending"
    up = _column(page, "#summary", index)
    assert up == sorted(before)
    header.click()
    assert header.get_attribute("aria-sort") == "descending"
    assert _column(page, "#summary", index) == sorted(before, reverse=True)
    # names sort as text
    name = page.locator("#summary th", has_text="controller")
    name.click()
    names = page.evaluate("Array.from(document.querySelectorAll('#summary tbody tr')).map(r => r.cells[1].textContent)")
    assert names == sorted(names, key=str.lower)


def test_a_summary_row_opens_its_records(page):
    link = page.locator("#summary tbody tr").first.locator("a").nth(1)
    target = link.get_attribute("href")[1:]
    assert page.evaluate(f"document.getElementById('{target}').open") is False
    link.click()  # the page opens the target on 'hashchange', which fires after the click returns
    page.wait_for_function(f"document.getElementById('{target}').open === true", timeout=5_000)
    rows = page.locator(f"#{target} tbody tr").count()
    assert rows == 3  # one per seed


def test_a_planted_results_json_runs_no_script_and_shows_its_names_literally(browser, report, tmp_path):
    from test_user_errors import PAYLOAD, plant

    doc = json.loads((report.parent / "results.json").read_text())
    (tmp_path / "results.json").write_text(json.dumps(plant(doc)))
    assert cli(["report", str(tmp_path)]) == 0
    page = browser.new_page()
    requests = []
    page.on("request", lambda r: requests.append(r.url) if not r.url.startswith(("file:", "data:")) else None)
    page.goto((tmp_path / "report.html").as_uri())
    page.wait_for_load_state("load")
    assert page.evaluate("window.pwned") is None
    assert page.evaluate("document.scripts.length") == 1  # the page's own sorting script
    assert page.evaluate("document.images.length") == len(list(tmp_path.glob("*.png")))  # the figures only
    assert PAYLOAD in page.locator("h1").inner_text()
    assert not requests, requests
    page.close()
