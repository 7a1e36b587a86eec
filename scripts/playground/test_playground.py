"""The playground in a real browser (headless Chromium): what the page shows must be what the
API answers for the same input, fetched here by the test with the single operations the page
calls too (a card's from_*, then every card's to_*), and an error in a card must be the single
operation's problem (code, field, detail) word for word; the lecture examples must give the
corpus's values (vectors/lecture.json); every number field shows a 17-digit value whole at
every width, and the desktop's columns end together. Screenshots go to VERSOR_PLAYGROUND_SHOTS
when it is set."""

import base64
import json
from urllib.parse import urlsplit
import math
import os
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
# The longest text a number field must show whole: a sign, "0." and 17 significant digits (the
# most an f64 needs to round-trip), which also covers any angle in degrees to 17 digits
# (-359.99999999999994 is shorter).
LONG_NUMBER = "-0.49999999999999994"
# The operations the page calls after an edit of each card: its from_* (none for the
# quaternion, whose typed numbers are sent to every to_* and to normalize for slerp's
# "use current"), then every to_*.
TO_OPS = {"to_matrix", "to_axis_angle", "to_rotation_vector", "to_euler", "to_mrp"}
CARD_OPS = {
    "quaternion": TO_OPS | {"normalize"},
    "matrix": TO_OPS | {"from_matrix"},
    "axis_angle": TO_OPS | {"from_axis_angle"},
    "rotation_vector": TO_OPS | {"from_rotation_vector"},
    "euler": TO_OPS | {"from_euler"},
    "mrp": TO_OPS | {"from_mrp"},
}


def api(base_url, op, body):
    """POST /v1/{op}: (status, JSON body). The body is encoded as the page's JSON.stringify
    does (no spaces, keys in the order given), so a detail that quotes a column of the body
    reads the same for the page's request and the test's."""
    req = urllib.request.Request(
        f"{base_url}/v1/{op}",
        data=json.dumps(body, separators=(",", ":")).encode(),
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
    for href in ["/docs", "/openapi.yaml", "/docs/conventions.html"]:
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


def assert_all_from_card(driver, base_url, rep, op, body, seq):
    """The quaternion card shows the card's from_* answer, every other card (but the source)
    the to_* answer for that quaternion."""
    q = ok(base_url, op, body)["quaternion"]
    assert_card(driver, "quaternion", [q[c] for c in "wxyz"])
    expected = {
        "matrix": lambda: flat(ok(base_url, "to_matrix", {"q": q})["matrix"]),
        "axis_angle": lambda: (lambda a: [*a["axis"], a["angle"]])(
            ok(base_url, "to_axis_angle", {"q": q, "degrees": True})
        ),
        "rotation_vector": lambda: ok(base_url, "to_rotation_vector", {"q": q, "degrees": True})[
            "rotation_vector"
        ],
        "euler": lambda: ok(base_url, "to_euler", {"q": q, "seq": seq, "degrees": True})["angles"],
        "mrp": lambda: ok(base_url, "to_mrp", {"q": q})["mrp"],
    }
    for other, want in expected.items():
        if other != rep:
            assert_card(driver, other, want())


def test_other_cards_as_input(page, base_url):
    # Typed field by field, a matrix is not yet a rotation when the page may send it.
    page.allowed_statuses = {422}
    settle(page)
    Select(page.find_element(By.ID, "seq")).select_by_value("XYZ")
    settle(page)
    assert type_card(page, "euler", [10, 20, 30]) == "done"
    body = {"seq": "XYZ", "angles": [10, 20, 30], "degrees": True}
    assert_all_from_card(page, base_url, "euler", "from_euler", body, "XYZ")
    assert type_card(page, "rotation_vector", [0, 0, 45]) == "done"
    body = {"rotation_vector": [0, 0, 45], "degrees": True}
    assert_all_from_card(page, base_url, "rotation_vector", "from_rotation_vector", body, "XYZ")
    assert type_card(page, "mrp", [0.1, 0.2, -0.3]) == "done"
    assert_all_from_card(page, base_url, "mrp", "from_mrp", {"mrp": [0.1, 0.2, -0.3]}, "XYZ")
    assert type_card(page, "axis_angle", [1, 2, 2, 2.0943951023931957]) == "done"
    body = {"axis": [1, 2, 2], "angle": 2.0943951023931957, "degrees": True}
    assert_all_from_card(page, base_url, "axis_angle", "from_axis_angle", body, "XYZ")
    m = [0, -1, 0, 1, 0, 0, 0, 0, 1]
    assert type_card(page, "matrix", m) == "done"
    body = {"matrix": [m[0:3], m[3:6], m[6:9]], "orthonormalize": False}
    assert_all_from_card(page, base_url, "matrix", "from_matrix", body, "XYZ")


def page_requests(driver, origin):
    """The paths of the requests the page sent since the last call (this reads, and so empties,
    Chromium's network log: the origin check of conftest is repeated here for them)."""
    paths = []
    for entry in driver.get_log("performance"):
        message = json.loads(entry["message"])["message"]
        if message.get("method") == "Network.requestWillBeSent":
            url = message["params"]["request"]["url"]
            if url.startswith("data:"):
                continue
            assert url.startswith(origin + "/"), f"a request to another origin: {url}"
            paths.append(urlsplit(url).path)
    return paths


def test_cards_call_the_single_operations(page, base_url):
    """An edit of a card sends its from_* and the to_* of the others, never a one-item batch."""
    page.allowed_statuses = {422}  # a half-typed matrix, as in test_other_cards_as_input
    origin = "{0.scheme}://{0.netloc}".format(urlsplit(base_url))
    settle(page)
    WebDriverWait(page, 10).until(
        lambda d: d.find_element(By.ID, "slerp-view").get_attribute("data-samples") == "25"
    )
    page_requests(page, origin)  # the page's loading and slerp's first path: not an edit
    edits = {
        "quaternion": [0.3, -0.5, 0.7, 0.2],
        "matrix": [0, -1, 0, 1, 0, 0, 0, 0, 1],
        "axis_angle": [0, 0, 1, 30],
        "rotation_vector": [10, 0, 0],
        "euler": [10, 20, 30],
        "mrp": [0.1, 0.2, -0.3],
    }
    for rep, values in edits.items():
        assert type_card(page, rep, values) == "done"
        ops = [p.removeprefix("/v1/") for p in page_requests(page, origin)]
        # A set: a pause between two fields may let the page send a half-typed card first.
        assert set(ops) == CARD_OPS[rep], (rep, ops)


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


def card_error(driver, rep):
    """What the card's error box shows: None when hidden, else (code, field, detail, the
    indices of the fields marked invalid)."""
    return driver.execute_script(
        "const box = document.getElementById(`error-${arguments[0]}`);"
        "if (box.hidden) return null;"
        "const inputs = [...document.querySelectorAll(`#card-${arguments[0]} input[type=text]`)];"
        "return [box.querySelector('.code').textContent, box.querySelector('.where').textContent,"
        " box.querySelector('.detail').textContent,"
        " inputs.flatMap((i, n) => i.getAttribute('aria-invalid') === 'true' ? [n] : [])];",
        rep,
    )


def assert_card_error(driver, base_url, rep, op, body, invalid):
    """The card shows the single operation's problem for the request the page sent: its code,
    its field and its detail word for word (no batch item anywhere), the fields it names marked
    invalid; no other card shows an error."""
    status, problem = api(base_url, op, body)
    assert status in (400, 422), (op, body, status, problem)
    assert "item" not in problem, problem
    shown = card_error(driver, rep)
    assert shown is not None, f"{rep} shows no error for {op} {body}: {problem}"
    code, field, detail, marked = shown
    assert (code, field, detail) == (problem["code"], problem["field"], problem["detail"]), (
        shown,
        problem,
    )
    assert "item" not in detail, detail
    assert marked == invalid, (rep, field, marked, invalid)
    for other in CARD_OPS:
        if other != rep:
            assert card_error(driver, other) is None, f"{other} shows an error too"
    return problem


def test_errors_show_the_api_problem_in_the_card(page, base_url):
    page.allowed_statuses = {400, 422}
    settle(page)
    assert all(card_error(page, rep) is None for rep in CARD_OPS)
    # A typed quaternion goes to every to_*; the card shows to_matrix's problem.
    assert type_card(page, "quaternion", [0, 0, 0, 0]) == "error"
    zero = {"q": {"w": 0, "x": 0, "y": 0, "z": 0}}
    problem = assert_card_error(page, base_url, "quaternion", "to_matrix", zero, [0, 1, 2, 3])
    assert (problem["code"], problem["field"]) == ("invalid_quaternion", "q")
    assert type_card(page, "quaternion", [1, "abc", 0, 0]) == "error"
    body = {"q": {"w": 1, "x": "abc", "y": 0, "z": 0}}
    problem = assert_card_error(page, base_url, "quaternion", "to_matrix", body, [1])
    assert (problem["code"], problem["field"]) == ("malformed_request", "q.x")
    # The other layout moves the text as typed (x comes first in xyzw); it is still refused,
    # and the field marked is where x now is.
    Select(page.find_element(By.ID, "layout")).select_by_value("xyzw")
    assert settle(page) == "error"
    assert [shown for shown, _ in card(page, "quaternion")] == ["abc", "0", "0", "1"]
    assert_card_error(page, base_url, "quaternion", "to_matrix", body, [0])
    Select(page.find_element(By.ID, "layout")).select_by_value("wxyz")
    settle(page)
    # A matrix that is not a rotation, then the same with orthonormalize.
    bad = [1, 0.1, 0, 0, 1, 0, 0, 0, 1]
    assert type_card(page, "matrix", bad) == "error"
    rows = [bad[0:3], bad[3:6], bad[6:9]]
    body = {"matrix": rows, "orthonormalize": False}
    problem = assert_card_error(page, base_url, "matrix", "from_matrix", body, list(range(9)))
    assert (problem["code"], problem["field"]) == ("not_a_rotation", "matrix")
    page.find_element(By.ID, "orthonormalize").click()
    assert settle(page) == "done"
    assert card_error(page, "matrix") is None
    want = ok(base_url, "from_matrix", {"matrix": rows, "orthonormalize": True})["quaternion"]
    assert_card(page, "quaternion", [want[c] for c in "wxyz"])
    # One field of a vector: the problem names it, and only it is marked.
    assert type_card(page, "axis_angle", [1, 0, 0, "x"]) == "error"
    body = {"axis": [1, 0, 0], "angle": "x", "degrees": True}
    problem = assert_card_error(page, base_url, "axis_angle", "from_axis_angle", body, [3])
    assert (problem["code"], problem["field"]) == ("malformed_request", "angle")
    assert type_card(page, "axis_angle", [0, 0, 0, 30]) == "error"
    body = {"axis": [0, 0, 0], "angle": 30, "degrees": True}
    problem = assert_card_error(page, base_url, "axis_angle", "from_axis_angle", body, [0, 1, 2])
    assert (problem["code"], problem["field"]) == ("invalid_axis", "axis")
    assert type_card(page, "euler", [10, "abc", 30]) == "error"
    body = {"seq": "ZYX", "angles": [10, "abc", 30], "degrees": True}
    problem = assert_card_error(page, base_url, "euler", "from_euler", body, [1])
    assert (problem["code"], problem["field"]) == ("malformed_request", "angles[1]")
    # Slerp's errors are shown in its own panel, as the API gave them.
    type_into(page, "slerp-q0-0", "0")
    for i in range(1, 4):
        type_into(page, f"slerp-q0-{i}", "0")
    WebDriverWait(page, 10).until(lambda d: visible(d, "error-slerp"))
    q1 = {"w": 0.5, "x": 0.5, "y": 0.5, "z": 0.5}
    t = float(page.find_element(By.ID, "slerp-t").get_attribute("value"))
    status, problem = api(
        base_url, "slerp", {"q0": {"w": 0, "x": 0, "y": 0, "z": 0}, "q1": q1, "t": t}
    )
    shown = page.execute_script(
        "const box = document.getElementById('error-slerp');"
        "return ['.code', '.where', '.detail'].map((s) => box.querySelector(s).textContent);"
    )
    assert shown == [problem["code"], problem["field"], problem["detail"]], (shown, problem)
    assert problem["field"] == "q0"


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
    # Wait for the animation to move the slider (an event, not a time), then pause it.
    WebDriverWait(page, 10).until(
        lambda d: abs(float(d.find_element(By.ID, "slerp-t").get_attribute("value")) - t) >= 0.05
    )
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


# Window sizes for the layout checks: the suite's desktop, a 1280x800 laptop, the narrowest
# two-column layout's neighbourhood, a phone (390 px, the screenshot's).
SIZES = [(1400, 1000), (1280, 800), (1024, 768), (390, 844)]


@pytest.mark.parametrize("width, height", SIZES)
def test_number_fields_show_long_numbers_whole(page, width, height):
    """Every number field on the page (the cards', slerp's) shows LONG_NUMBER without cutting it
    off: its text is no wider than its box."""
    page.set_window_size(width, height)
    settle(page)
    cut = page.execute_script(
        "const cut = [];"
        "for (const i of document.querySelectorAll('input[type=text]')) {"
        "  const v = i.value; i.value = arguments[0];"
        "  if (i.scrollWidth > i.clientWidth) cut.push([i.id, i.scrollWidth, i.clientWidth]);"
        "  i.value = v;"
        "}"
        "return [document.querySelectorAll('input[type=text]').length, cut];",
        LONG_NUMBER,
    )
    count, too_narrow = cut
    assert count == 26 + 8, f"{count} number fields"
    assert not too_narrow, f"fields that cut {LONG_NUMBER} off at {width}px: {too_narrow}"
    # And as typed: the axis-angle angle keeps what was typed, all of it in view.
    type_into(page, "axis_angle-3", "2.0943951023931957")
    field = page.find_element(By.ID, "axis_angle-3")
    assert field.get_attribute("value") == "2.0943951023931957"
    assert page.execute_script("return arguments[0].scrollWidth <= arguments[0].clientWidth", field)
    settle(page)


# How far apart the two columns of a row may end: 16 px, the grid's gap (1rem), i.e. a column
# ends no further short of its neighbour than the space between two panels.
COLUMN_END_TOL = 16


@pytest.mark.parametrize("width, height", SIZES[:2])
def test_desktop_columns_end_together(page, width, height):
    """On a desktop the cards' column and the view's column end together (the view takes the
    height the cards leave, the lecture examples under it), and so do slerp's panel and its
    canvas; the view keeps a sensible shape while doing so."""
    page.set_window_size(width, height)
    settle(page)
    page.find_element(By.ID, "example-qa-qb").click()
    settle(page)
    box = page.execute_script(
        "return Object.fromEntries(arguments[0].map((s) => {"
        "  const r = document.querySelector(s).getBoundingClientRect();"
        "  return [s, {left: r.left, top: r.top, bottom: r.bottom, width: r.width, height: r.height}];"
        "}));",
        ["#cards", "#examples", ".slerp-panel", ".slerp-canvas", "#view"],
    )
    cards, examples = box["#cards"], box["#examples"]
    assert examples["left"] > cards["left"] + cards["width"], "not two columns"
    assert abs(cards["bottom"] - examples["bottom"]) <= COLUMN_END_TOL, box
    panel, canvas = box[".slerp-panel"], box[".slerp-canvas"]
    assert abs(panel["top"] - canvas["top"]) <= 1, box
    assert abs(panel["bottom"] - canvas["bottom"]) <= COLUMN_END_TOL, box
    view = box["#view"]
    assert 0.75 <= view["height"] / view["width"] <= 2.0, f"the view is {view}"


def test_screenshots_desktop_and_phone(page, base_url):
    settle(page)
    page.find_element(By.ID, "example-qa-qb").click()
    settle(page)
    page.find_element(By.ID, "example-slerp-qa-qb").click()
    slerp_shown(page)
    screenshot(page, "playground-desktop.png", 1250)
    page.set_window_size(390, 844)
    WebDriverWait(page, 10).until(lambda d: d.execute_script("return window.innerWidth") <= 390)
    width = page.execute_script("return [document.documentElement.scrollWidth, window.innerWidth]")
    assert width[0] <= width[1], f"the page scrolls sideways on a phone: {width}"
    page.execute_script("window.dispatchEvent(new Event('resize'))")
    screenshot(page, "playground-phone.png", 1800)
