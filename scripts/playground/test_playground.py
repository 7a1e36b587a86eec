"""The playground in a real browser (headless Chromium): what the page shows must be what the
API answers for the same input, fetched here by the test with the single operations (the page
itself uses the batch `convert`); the lecture examples must give the corpus's values
(vectors/lecture.json). Screenshots go to VERSOR_PLAYGROUND_SHOTS when it is set."""

import base64
import json
import math
import os
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys
from selenium.webdriver.support.ui import Select, WebDriverWait

ROOT = Path(__file__).resolve().parents[2]
LECTURE = {t["id"]: t for t in json.loads((ROOT / "vectors/lecture.json").read_text())["tests"]}
# The cards show six decimals; the full value is in each field's data-value.
DISPLAY_TOL = 1e-6


def api(base_url, op, body):
    """POST /v1/{op}: (status, JSON body)."""
    req = urllib.request.Request(
        f"{base_url}/v1/{op}",
        data=json.dumps(body).encode(),
        headers={"Content-Type": "application/json"},
    )
    try:
        with urllib.request.urlopen(req, timeout=10) as resp:
            return resp.status, json.loads(resp.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read())


def ok(base_url, op, body):
    status, answer = api(base_url, op, body)
    assert status == 200, f"{op} {body}: {status} {answer}"
    return answer


def settle(driver):
    WebDriverWait(driver, 10).until(
        lambda d: d.execute_script("return document.body.dataset.sync") in ("done", "error")
    )
    return driver.execute_script("return document.body.dataset.sync")


def type_into(driver, element_id, text):
    """Select the field's text and type over it: the field is never empty in between, and the
    page waits for a pause in typing, so only whole numbers are sent."""
    el = driver.find_element(By.ID, element_id)
    el.send_keys(Keys.CONTROL, "a")
    el.send_keys(str(text))


def type_card(driver, rep, values):
    for i, v in enumerate(values):
        type_into(driver, f"{rep}-{i}", v)
    return settle(driver)


def card(driver, rep):
    """[(shown text, full value or None)] of a card's fields."""
    return driver.execute_script(
        "return [...document.querySelectorAll(`#card-${arguments[0]} input[type=text]`)]"
        ".map((i) => [i.value, i.dataset.value ?? null]);",
        rep,
    )


def assert_card(driver, rep, expected):
    """Every field of the card holds the API's exact value and shows it to six decimals."""
    fields = card(driver, rep)
    assert len(fields) == len(expected), (rep, fields, expected)
    for i, ((shown, full), want) in enumerate(zip(fields, expected)):
        assert full is not None, f"{rep}[{i}] has no API value behind it"
        assert float(full) == want, f"{rep}[{i}]: page {full}, API {want}"
        assert abs(float(shown) - want) <= DISPLAY_TOL, f"{rep}[{i}] shows {shown}, API {want}"


def flat(matrix):
    return [x for row in matrix for x in row]


def assert_all_from_quaternion(driver, base_url, q, seq, degrees=True):
    """Every card but the quaternion one shows the single operations' answers for q."""
    assert_card(driver, "matrix", flat(ok(base_url, "to_matrix", {"q": q})["matrix"]))
    aa = ok(base_url, "to_axis_angle", {"q": q, "degrees": degrees})
    assert_card(driver, "axis_angle", [*aa["axis"], aa["angle"]])
    rv = ok(base_url, "to_rotation_vector", {"q": q, "degrees": degrees})
    assert_card(driver, "rotation_vector", rv["rotation_vector"])
    eu = ok(base_url, "to_euler", {"q": q, "seq": seq, "degrees": degrees})
    assert_card(driver, "euler", eu["angles"])
    assert_card(driver, "mrp", ok(base_url, "to_mrp", {"q": q})["mrp"])
    return eu


def visible(driver, element_id):
    return driver.find_element(By.ID, element_id).is_displayed()


def test_served_files_and_links(page, base_url):
    assert page.title == "versor playground"
    for href in ["/docs", "/openapi.yaml", "/conventions.md"]:
        link = page.find_element(By.CSS_SELECTOR, f'a[href="{href}"]')
        assert link.is_displayed()
        with urllib.request.urlopen(base_url + href, timeout=10) as resp:
            assert resp.status == 200, href
    assert settle(page) == "done"


def test_view_orbits_on_drag(page):
    settle(page)
    canvas = page.find_element(By.ID, "view")
    before = page.execute_script("return arguments[0].toDataURL()", canvas)
    ActionChains(page).drag_and_drop_by_offset(canvas, 80, 30).perform()
    after = page.execute_script("return arguments[0].toDataURL()", canvas)
    assert before != after, "dragging did not turn the view"


def test_quaternion_shows_every_representation(page, base_url):
    settle(page)
    typed = [0.3, -0.5, 0.7, 0.2]
    assert type_card(page, "quaternion", typed) == "done"
    q = dict(zip("wxyz", typed))
    assert_all_from_quaternion(page, base_url, q, "ZYX")
    # The other layout: the typed numbers move with their names, the rotation stays.
    Select(page.find_element(By.ID, "layout")).select_by_value("xyzw")
    settle(page)
    assert [float(v) for v, _ in card(page, "quaternion")] == [q["x"], q["y"], q["z"], q["w"]]
    assert_all_from_quaternion(page, base_url, q, "ZYX")
    # Radians: the angle-bearing cards are answered again without degrees.
    Select(page.find_element(By.ID, "units")).select_by_value("radians")
    settle(page)
    assert_all_from_quaternion(page, base_url, q, "ZYX", degrees=False)


def test_other_cards_as_input(page, base_url):
    settle(page)
    Select(page.find_element(By.ID, "seq")).select_by_value("XYZ")
    settle(page)
    assert type_card(page, "euler", [10, 20, 30]) == "done"
    want = ok(base_url, "from_euler", {"seq": "XYZ", "angles": [10, 20, 30], "degrees": True})
    assert_card(page, "quaternion", [want["quaternion"][c] for c in "wxyz"])
    assert type_card(page, "rotation_vector", [0, 0, 45]) == "done"
    want = ok(base_url, "from_rotation_vector", {"rotation_vector": [0, 0, 45], "degrees": True})
    assert_card(page, "quaternion", [want["quaternion"][c] for c in "wxyz"])
    assert type_card(page, "mrp", [0.1, 0.2, -0.3]) == "done"
    want = ok(base_url, "from_mrp", {"mrp": [0.1, 0.2, -0.3]})
    assert_card(page, "quaternion", [want["quaternion"][c] for c in "wxyz"])


def test_euler_sequence_and_gimbal_lock(page, base_url):
    settle(page)
    typed = [0.9, 0.1, -0.3, 0.25]
    type_card(page, "quaternion", typed)
    q = dict(zip("wxyz", typed))
    for seq in ["zxz", "YXY", "xzy"]:
        Select(page.find_element(By.ID, "seq")).select_by_value(seq)
        settle(page)
        assert [s.text for s in page.find_elements(By.CSS_SELECTOR, "#card-euler .label")] == [
            f"{a} (°)" for a in seq
        ]
        eu = ok(base_url, "to_euler", {"q": q, "seq": seq, "degrees": True})
        assert_card(page, "euler", eu["angles"])
        assert eu["gimbal_lock"] is False
        assert not visible(page, "gimbal-badge") and not visible(page, "gimbal-flag")
    # A quarter turn about y is in gimbal lock for ZYX: the API says so and the page shows it.
    locked = ok(base_url, "from_axis_angle", {"axis": [0, 1, 0], "angle": 90, "degrees": True})
    Select(page.find_element(By.ID, "seq")).select_by_value("ZYX")
    settle(page)
    type_card(page, "quaternion", [repr(locked["quaternion"][c]) for c in "wxyz"])
    eu = ok(base_url, "to_euler", {"q": locked["quaternion"], "seq": "ZYX", "degrees": True})
    assert eu["gimbal_lock"] is True
    assert_card(page, "euler", eu["angles"])
    assert visible(page, "gimbal-badge") and visible(page, "gimbal-flag")


def test_errors_show_the_api_code(page, base_url):
    page.allowed_statuses = {400, 422}
    settle(page)
    assert not visible(page, "error")
    assert type_card(page, "quaternion", [0, 0, 0, 0]) == "error"
    status, problem = api(base_url, "to_matrix", {"q": {"w": 0, "x": 0, "y": 0, "z": 0}})
    assert status == 422
    assert visible(page, "error")
    assert page.find_element(By.ID, "error-code").text == problem["code"] == "invalid_quaternion"
    assert type_card(page, "quaternion", [1, "abc", 0, 0]) == "error"
    status, problem = api(base_url, "to_matrix", {"q": {"w": 1, "x": "abc", "y": 0, "z": 0}})
    assert status == 400
    assert page.find_element(By.ID, "error-code").text == problem["code"] == "malformed_request"
    # The other layout moves the text as typed (x comes first in xyzw); it is still refused.
    Select(page.find_element(By.ID, "layout")).select_by_value("xyzw")
    assert settle(page) == "error"
    assert [shown for shown, _ in card(page, "quaternion")] == ["abc", "0", "0", "1"]
    assert page.find_element(By.ID, "error-code").text == "malformed_request"
    Select(page.find_element(By.ID, "layout")).select_by_value("wxyz")
    settle(page)
    # A matrix that is not a rotation, then the same with orthonormalize.
    bad = [1, 0.1, 0, 0, 1, 0, 0, 0, 1]
    assert type_card(page, "matrix", bad) == "error"
    rows = [bad[0:3], bad[3:6], bad[6:9]]
    status, problem = api(base_url, "from_matrix", {"matrix": rows})
    assert page.find_element(By.ID, "error-code").text == problem["code"] == "not_a_rotation"
    page.find_element(By.ID, "orthonormalize").click()
    assert settle(page) == "done"
    assert not visible(page, "error")
    want = ok(base_url, "from_matrix", {"matrix": rows, "orthonormalize": True})["quaternion"]
    assert_card(page, "quaternion", [want[c] for c in "wxyz"])


def close(got, want, rule, tol):
    scale = 1.0
    if rule == "rel":
        scale = max(abs(x) for x in want) or 1.0
    return all(abs(g - w) <= tol * scale for g, w in zip(got, want))


def quaternion_shown(driver):
    return [float(full if full is not None else shown) for shown, full in card(driver, "quaternion")]


@pytest.mark.parametrize(
    "button, vector, where",
    [
        ("rx90", "lecture/x-90-degrees", "expected"),
        ("ry-120", "lecture/y-minus-120-degrees", "expected"),
        ("qa", "lecture/norm-qa", "input"),
        ("qb", "lecture/norm-qb", "input"),
        ("qa-qb", "lecture/multiply-qa-qb", "expected"),
        ("qb-qa", "lecture/multiply-qb-qa", "expected"),
        ("relative", "lecture/relative", "expected"),
    ],
)
def test_lecture_examples(page, base_url, button, vector, where):
    settle(page)
    page.find_element(By.ID, f"example-{button}").click()
    assert settle(page) == "done"
    case = LECTURE[vector]
    q = case["input"]["q"] if where == "input" else case["expected"]["quaternion"]
    want = [q[c] for c in "wxyz"]
    got = quaternion_shown(page)
    tol = 0.0 if where == "input" else case["tol"]
    assert close(got, want, case["rule"], tol), f"{button}: page {got}, {vector} {want}"
    assert page.find_element(By.ID, "example-note").text


def test_lecture_qb_matrix_and_euler(page, base_url):
    settle(page)
    page.find_element(By.ID, "example-qb").click()
    settle(page)
    case = LECTURE["lecture/to-matrix-qb"]
    got = [float(full) for _, full in card(page, "matrix")]
    assert close(got, flat(case["expected"]["matrix"]), "abs", case["tol"]), got
    for seq in ["ZYX", "zyx", "ZYZ"]:
        Select(page.find_element(By.ID, "seq")).select_by_value(seq)
        settle(page)
        case = LECTURE[f"lecture/to-euler-qb-{seq}-degrees"]
        got = [float(full) for _, full in card(page, "euler")]
        # Angles compared modulo a turn: ±180° are the same angle.
        tol = case["tol"] * 180 / math.pi
        for g, w in zip(got, case["expected"]["angles"]):
            assert abs(math.remainder(g - w, 360.0)) <= tol, (seq, got, case["expected"])


def slerp_shown(driver):
    WebDriverWait(driver, 10).until(
        lambda d: d.execute_script(
            "const r = document.getElementById('slerp-result');"
            "return r.dataset.state === 'done' &&"
            " r.dataset.t === document.getElementById('slerp-t').value;"
        )
    )
    return driver.execute_script(
        "const r = document.getElementById('slerp-result');"
        "return [Number(r.dataset.t), [...r.querySelectorAll('.num')]"
        ".map((s) => [s.textContent, Number(s.dataset.value)])];"
    )


def test_slerp_slider_and_play(page, base_url):
    settle(page)
    page.find_element(By.ID, "example-slerp-qa-qb").click()
    q0 = {"w": 1, "x": 1, "y": 0, "z": 0}
    q1 = LECTURE["lecture/norm-qb"]["input"]["q"]
    slider = page.find_element(By.ID, "slerp-t")
    assert slider.get_attribute("value") == "0.5"
    for _ in range(23):  # step 0.01
        slider.send_keys(Keys.ARROW_RIGHT)
    t, shown = slerp_shown(page)
    assert t == pytest.approx(0.73)
    want = ok(base_url, "slerp", {"q0": q0, "q1": q1, "t": t})["quaternion"]
    for (text, value), c in zip(shown, "wxyz"):
        assert value == want[c], (c, value, want)
        assert abs(float(text) - want[c]) <= DISPLAY_TOL
    # The path: the 25 samples were answered and drawn.
    WebDriverWait(page, 10).until(
        lambda d: d.find_element(By.ID, "slerp-view").get_attribute("data-samples") == "25"
    )
    play = page.find_element(By.ID, "slerp-play")
    play.click()
    time.sleep(0.6)
    play.click()
    t2, shown = slerp_shown(page)
    assert t2 != t, "the animation did not move t"
    want = ok(base_url, "slerp", {"q0": q0, "q1": q1, "t": t2})["quaternion"]
    assert [v for _, v in shown] == [want[c] for c in "wxyz"]


def screenshot(driver, name, height):
    """The page's top `height` CSS pixels (beyond the window if need be), as PNG."""
    out = os.environ.get("VERSOR_PLAYGROUND_SHOTS")
    if not out:
        return
    width, full = driver.execute_script(
        "return [window.innerWidth, document.documentElement.scrollHeight]"
    )
    shot = driver.execute_cdp_cmd(
        "Page.captureScreenshot",
        {
            "format": "png",
            "captureBeyondViewport": True,
            "clip": {"x": 0, "y": 0, "width": width, "height": min(full, height), "scale": 1},
        },
    )
    Path(out).mkdir(parents=True, exist_ok=True)
    (Path(out) / name).write_bytes(base64.b64decode(shot["data"]))


def test_screenshots_desktop_and_phone(page, base_url):
    settle(page)
    page.find_element(By.ID, "example-qa-qb").click()
    settle(page)
    page.find_element(By.ID, "example-slerp-qa-qb").click()
    slerp_shown(page)
    screenshot(page, "playground-desktop.png", 1250)
    page.set_window_size(390, 844)
    time.sleep(0.2)
    width = page.execute_script("return [document.documentElement.scrollWidth, window.innerWidth]")
    assert width[0] <= width[1], f"the page scrolls sideways on a phone: {width}"
    page.execute_script("window.dispatchEvent(new Event('resize'))")
    screenshot(page, "playground-phone.png", 1700)
