"""Drives /docs (Swagger UI, served by versor) in headless Chromium through chromedriver
(Debian's chromium + chromium-driver, Selenium from PyPI), as a user would
(scripts/consumer/docs-browser.sh):

- the page is titled "versor API", shows every operation of the document, and no "Errors"
  panel (no unresolved reference, no parse error);
- no request leaves 127.0.0.1 (every request the browser sends is read from its DevTools
  performance log);
- for every operation, the first request example offered is the input of a valid corpus
  vector of that operation;
- "Try it out" then "Execute" on multiply and from_matrix answers 200 with the corpus's
  expected value (vectors/gen/rules.py);
- a screenshot of the executed multiply is saved to target/consumer/docs.png.
"""

import glob
import json
import os
import sys
import tempfile
import urllib.parse

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import WebDriverWait

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "vectors", "gen"))
import rules  # noqa: E402

FLAGS = ("--headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
         "--disable-background-networking --disable-component-update --disable-sync").split()


def corpus():
    valid = {}
    for path in glob.glob(os.path.join(ROOT, "vectors", "*.json")):
        doc = json.load(open(path))
        for t in doc["tests"]:
            if t["result"] == "valid":
                valid.setdefault(t.get("op", doc.get("op")), []).append(t)
    return valid


def browser():
    o = webdriver.ChromeOptions()
    o.binary_location = "/usr/bin/chromium"
    for f in FLAGS:
        o.add_argument(f)
    o.add_argument("--user-data-dir=" + tempfile.mkdtemp(prefix="versor-chromium-"))
    o.add_argument("--window-size=1280,1400")
    o.set_capability("goog:loggingPrefs", {"performance": "ALL"})
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=o)


def main():
    base = os.environ["VERSOR_HTTP_URL"]
    out = os.path.join(ROOT, "target", "consumer")
    os.makedirs(out, exist_ok=True)
    doc = json.load(open(os.path.join(out, "openapi.json"))) if os.path.exists(
        os.path.join(out, "openapi.json")) else None
    valid = corpus()
    problems = []
    d = browser()
    print(f"{d.capabilities['browserName']} {d.capabilities['browserVersion']}, chromedriver "
          f"{d.capabilities['chrome']['chromedriverVersion'].split()[0]}")
    try:
        wait = WebDriverWait(d, 30)
        d.get(f"{base}/docs/")
        wait.until(lambda d: len(d.find_elements(By.CSS_SELECTOR, ".opblock")) > 0)
        blocks = d.find_elements(By.CSS_SELECTOR, ".opblock")
        ops = [b.get_attribute("id").split("-", 2)[2] for b in blocks]
        print(f"title {d.title!r}, {len(blocks)} operations shown")
        if d.title != "versor API":
            problems.append(f"page title {d.title!r}")
        want = sorted(valid) if doc is None else sorted(p["post"]["operationId"]
                                                        for p in doc["paths"].values())
        if sorted(ops) != want:
            problems.append(f"operations shown {sorted(ops)} != {want}")
        if d.find_elements(By.CSS_SELECTOR, ".errors-wrapper"):
            problems.append("an Errors panel: " + d.find_element(By.CSS_SELECTOR, ".errors-wrapper").text)
        else:
            print("no Errors panel")

        first_valid = 0
        for block in blocks:
            op = block.get_attribute("id").split("-", 2)[2]
            d.execute_script("arguments[0].scrollIntoView()", block)
            block.find_element(By.CSS_SELECTOR, ".opblock-summary-control").click()
            pre = WebDriverWait(block, 10).until(
                lambda b: b.find_element(By.CSS_SELECTOR, "pre.body-param__example"))
            shown = json.loads(pre.text)
            if any(shown == t["input"] for t in valid.get(op, [])):
                first_valid += 1
            else:
                problems.append(f"{op}: the first example is not a valid vector: {pre.text}")
            block.find_element(By.CSS_SELECTOR, ".opblock-summary-control").click()
        print(f"first example valid for {first_valid}/{len(blocks)} operations")

        for op in ("from_matrix", "multiply"):
            block = next(b for b in d.find_elements(By.CSS_SELECTOR, ".opblock")
                         if b.get_attribute("id").endswith("-" + op))
            d.execute_script("arguments[0].scrollIntoView()", block)
            block.find_element(By.CSS_SELECTOR, ".opblock-summary-control").click()
            WebDriverWait(block, 10).until(
                lambda b: b.find_element(By.CSS_SELECTOR, ".try-out__btn")).click()
            sent = json.loads(WebDriverWait(block, 10).until(
                lambda b: b.find_element(By.CSS_SELECTOR, "textarea.body-param__text"))
                .get_attribute("value"))
            block.find_element(By.CSS_SELECTOR, "button.execute").click()
            status = WebDriverWait(block, 20).until(
                lambda b: b.find_element(By.CSS_SELECTOR,
                                         ".live-responses-table tr.response .response-col_status"))
            body = block.find_element(By.CSS_SELECTOR,
                                      ".live-responses-table .response-col_description pre")
            got = json.loads(body.text)
            vector = next((t for t in valid[op] if t["input"] == sent), None)
            why = "the request is not a corpus vector" if vector is None else rules.check(vector, got)
            if status.text.strip() != "200" or why:
                problems.append(f"Try it out {op}: HTTP {status.text.strip()}, {why}: {body.text}")
            else:
                print(f"Try it out → Execute {op} ({vector['id']}): 200, {json.dumps(got)} "
                      f"matches the corpus")
            if op == "multiply":
                # The request sent (its curl form) and the server's answer, on one screen.
                target = block.find_element(By.CSS_SELECTOR, ".responses-inner h4, .request-url")
                d.execute_script("arguments[0].scrollIntoView({block: 'start'})", target)
                path = os.path.join(out, "docs.png")
                d.save_screenshot(path)
                print(f"screenshot {os.path.relpath(path, ROOT)}")

        hosts = set()
        for entry in d.get_log("performance"):
            msg = json.loads(entry["message"])["message"]
            if msg.get("method") == "Network.requestWillBeSent":
                url = msg["params"]["request"]["url"]
                # Only what goes on the network counts: the browser's own chrome:// pages
                # (its start page) and data:/blob: URLs do not leave the machine.
                if urllib.parse.urlsplit(url).scheme not in ("http", "https", "ws", "wss"):
                    continue
                hosts.add(urllib.parse.urlsplit(url).hostname)
        print(f"hosts the page sent requests to: {sorted(hosts)}")
        if hosts != {"127.0.0.1"}:
            problems.append(f"requests left 127.0.0.1: {sorted(hosts)}")
    finally:
        d.quit()
    for p in problems:
        print(f"FAIL {p}")
    print(f"{0 if problems else 1} passed, {1 if problems else 0} failed")
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
