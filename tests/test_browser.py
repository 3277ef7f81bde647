"""A run report opened in headless Chromium (Debian's chromium and chromium-driver, through
selenium): no console error, no broken image, a click on a front point shows that design's
panel with its pictures and metrics, the metric filter hides the designs outside its range.
A screenshot goes to runs/out/browser/. Skips where Chromium or its driver is absent, unless
GRAMMAR_EVO_REQUIRE_BROWSER=1 (as .ci/run sets), where that is an error."""

import os
import shutil
import tempfile
from pathlib import Path

import pytest

import grammar_evo as ge
from analysis.run_report import write_run_report

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")
REQUIRED = os.environ.get("GRAMMAR_EVO_REQUIRE_BROWSER") == "1"
SCREENSHOTS = Path(__file__).resolve().parents[1] / "runs" / "out" / "browser"
# no network: without these, Chromium's background services try to reach the internet
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=1280,2000",
)


def _browser_or_skip():
    missing = [
        name for name, path in (("chromium", CHROMIUM), ("chromedriver", DRIVER)) if path is None
    ]
    try:
        import selenium  # noqa: F401
    except ImportError:
        missing.append("selenium (pip install -e '.[test]')")
    if missing:
        reason = (
            f"no {', '.join(missing)}: apt-get install chromium chromium-driver, as .ci/run does"
        )
        if REQUIRED:
            pytest.fail(f"GRAMMAR_EVO_REQUIRE_BROWSER=1 but {reason}")
        pytest.skip(reason)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """A small gridshell search and its report (the front's designs rebuilt and pictured)."""
    _browser_or_skip()
    config = ge.parse_config(
        {
            "name": "browser",
            "seed": 1,
            "output": str(tmp_path_factory.mktemp("run")),
            "problem": {"name": "gridshell", "params": {"target_faces": 100}},
            "executor": {"kind": "serial"},
            "algorithm": {"pop_size": 4},
            "termination": {"unique_evaluations": 6},
        }
    )
    run_dir = ge.run_search(config).run_dir
    write_run_report(run_dir)
    return run_dir


@pytest.fixture(scope="module")
def browser():
    _browser_or_skip()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in FLAGS:
        options.add_argument(flag)
    profile = tempfile.mkdtemp(prefix="chromium-profile-")
    options.add_argument(f"--user-data-dir={profile}")
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(DRIVER), options=options)
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def errors(driver):
    return [e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"]


BROKEN = (
    "return Array.from(document.images).filter(i => !i.complete || i.naturalWidth === 0)"
    ".map(i => i.alt)"
)


@pytest.mark.slow
def test_the_report_opens_clean_and_a_click_shows_the_design(report, browser):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    run = ge.load_run(report)
    front = run.front.sort_values("design")
    browser.get((report / "report.html").as_uri())
    assert errors(browser) == []
    assert browser.execute_script(BROKEN) == []
    alts = browser.execute_script("return Array.from(document.images).map(i => i.alt)")
    assert {f"design_{d}" for d in front["design"]} <= set(alts)

    points = browser.find_elements(By.CSS_SELECTOR, "svg.explorer-scatter g.point")
    assert sorted(p.get_attribute("data-design") for p in points) == sorted(
        run.designs.loc[run.designs["valid"], "design"]
    )
    chosen = front.iloc[-1]
    target = browser.find_element(
        By.CSS_SELECTOR, f'svg.explorer-scatter g.point[data-design="{chosen["design"]}"] circle'
    )
    browser.execute_script("arguments[0].scrollIntoView({block: 'center'})", target)
    ActionChains(browser).move_to_element(target).click().perform()
    panel = browser.find_element(By.CSS_SELECTOR, ".explorer-panel")
    WebDriverWait(browser, 10).until(
        lambda _: panel.get_attribute("data-design") == chosen["design"]
    )
    text = panel.text
    assert f"design {chosen['design']} (Pareto)" in text and chosen["genome"] in text
    assert "LP [force·m]" in text and "D [m]" in text
    assert f"{chosen['D']:.4g}" in text
    picture = panel.find_element(By.TAG_NAME, "img")
    assert browser.execute_script("return arguments[0].naturalWidth", picture) > 0
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    browser.save_screenshot(str(SCREENSHOTS / "report_design_panel.png"))
    # the pointer leaves: the clicked design stays
    ActionChains(browser).move_by_offset(0, 300).perform()
    assert panel.get_attribute("data-design") == chosen["design"]
    assert errors(browser) == []


@pytest.mark.slow
def test_the_metric_filter_hides_designs_outside_its_range(report, browser):
    from selenium.webdriver.common.by import By

    run = ge.load_run(report)
    valid = run.designs[run.designs["valid"]]
    limit = float(valid["LP"].median())
    browser.get((report / "report.html").as_uri())
    box = browser.find_element(
        By.CSS_SELECTOR, '.explorer-filters input[data-metric="LP"][data-end="max"]'
    )
    box.send_keys(repr(limit))
    kept = sorted(valid.loc[valid["LP"] <= limit, "design"])
    shown = sorted(
        p.get_attribute("data-design")
        for p in browser.find_elements(By.CSS_SELECTOR, "svg.explorer-scatter g.point")
    )
    lines = browser.find_elements(By.CSS_SELECTOR, "svg.explorer-parallel polyline")
    assert shown == kept and len(lines) == len(kept) < len(valid)
    assert browser.find_element(By.CSS_SELECTOR, ".explorer-count").text.startswith(
        f"{len(kept)} of {len(valid)} valid designs shown"
    )
    assert errors(browser) == []
