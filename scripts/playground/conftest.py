"""Fixtures of the playground's browser suite: the server's URL (VERSOR_PLAYGROUND_URL, a
`versor serve` that run.sh started), one headless Chromium for the whole session, and after
every test the checks that hold for all of them: no console error, no request to another
origin."""

import json
import os
import tempfile
from urllib.parse import urlsplit

import pytest
from selenium import webdriver
from selenium.webdriver.chrome.service import Service

DESKTOP = (1400, 1000)


@pytest.fixture(scope="session")
def base_url():
    url = os.environ.get("VERSOR_PLAYGROUND_URL")
    if not url:
        pytest.fail("VERSOR_PLAYGROUND_URL is not set (run scripts/playground/run.sh)")
    return url.rstrip("/")


@pytest.fixture(scope="session")
def browser():
    options = webdriver.ChromeOptions()
    options.binary_location = os.environ.get("CHROMIUM", "/usr/bin/chromium")
    # As root on a machine with no network but loopback: no sandbox, and none of Chromium's
    # own background connections (they would only be refused).
    for flag in [
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--disable-dev-shm-usage",
        f"--user-data-dir={tempfile.mkdtemp(prefix='versor-playground-')}",
        f"--window-size={DESKTOP[0]},{DESKTOP[1]}",
    ]:
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    service = Service(os.environ.get("CHROMEDRIVER", "/usr/bin/chromedriver"))
    driver = webdriver.Chrome(service=service, options=options)
    driver.set_script_timeout(20)
    yield driver
    driver.quit()


@pytest.fixture
def page(browser, base_url, request):
    """The playground freshly loaded at desktop size; afterwards, the console and the network
    log of the test are checked. A test that provokes API errors on purpose lists the codes'
    HTTP statuses in `allowed_statuses` (Chromium logs every 4xx answer as a console error)."""
    browser.set_window_size(*DESKTOP)
    # What came before (Chromium's own start page, the previous test) is not this test's.
    browser.get_log("performance")
    browser.get_log("browser")
    browser.get(base_url + "/")
    browser.allowed_statuses = set()
    yield browser
    origin = "{0.scheme}://{0.netloc}".format(urlsplit(base_url))
    elsewhere = []
    for entry in browser.get_log("performance"):
        message = json.loads(entry["message"])["message"]
        if message.get("method") == "Network.requestWillBeSent":
            url = message["params"]["request"]["url"]
            if not (url.startswith(origin + "/") or url.startswith("data:")):
                elsewhere.append(url)
    assert not elsewhere, f"requests to another origin: {elsewhere}"
    errors = []
    for entry in browser.get_log("browser"):
        if entry["level"] != "SEVERE":
            continue
        text = entry["message"]
        if "/v1/" in text and any(f"status of {s}" in text for s in browser.allowed_statuses):
            continue
        errors.append(text)
    assert not errors, f"console errors: {errors}"
