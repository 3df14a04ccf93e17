"""The console in a real browser (Debian's chromium, driven by Playwright) against the real
stack, learned on a small preset the module collects once: the image updates at the
Kinect's rate with perception's boxes labelled by the language's numbers and words, a
typed question gets the language's answer, a push moves the object and its box on the
image, HTML in a sentence is shown as text, a stopped language service is said so and a
restarted one answers again, and a console with a token refuses what comes without it.
Screenshots are kept in ``test-artifacts/console/`` (the repository's root)."""

from __future__ import annotations

import json
import math
import os
import shutil
import threading
import urllib.error
import urllib.request

import msgpack
import pytest

from services.common.client import call
from tests.conftest import Services
from tests.integration.experiment import collect
from tests.procs import REPO, free_port

playwright = pytest.importorskip("playwright.sync_api", reason="the test extra installs it")

SIM, LANG = "icub/sim/rpc", "icub/language/rpc"
ARTIFACTS = REPO / "test-artifacts" / "console"

# The module's stack (9 services, a preset collected, trained and learned) takes a few
# minutes to build, in the first test's setup: more than the suite's 120 s per test.
pytestmark = pytest.mark.timeout(900)


class Setup:
    def __init__(self, bus, services: Services, url: str, browser, data):
        self.bus, self.services, self.url, self.browser, self.data = (
            bus, services, url, browser, data
        )  # fmt: skip

    def page(self, url: str | None = None):
        page = self.browser.new_page(viewport={"width": 1200, "height": 900})
        errors: list[str] = []
        page.on("pageerror", lambda exc: errors.append(str(exc)))
        page.errors = errors
        page.goto(url or self.url)
        return page


@pytest.fixture(scope="module")
def setup(module_router, module_bus, tmp_path_factory):
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    assert chromium, "chromium (Debian's package) is needed: scripts/setup.sh installs it"
    data = tmp_path_factory.mktemp("console")
    services = Services(module_router, module_bus)
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    engine = playwright.sync_playwright().start()
    browser = None
    try:
        services.start_stack(data, kinect_hz=15)
        env = dict(os.environ, PYTHONPATH=str(REPO), AFFORD_DATA_DIR=str(data), **module_router.env)
        collect(env, "--run", "c", "--objects", "4", "--placements", "2")
        call(module_bus, "icub/affordance/rpc", {"op": "train"}, timeout=600)
        call(module_bus, "icub/concept/rpc", {"op": "learn", "trials": 1, "epochs": 3}, timeout=900)
        info = call(module_bus, "icub/console/rpc", {"op": "info"})  # the stack's, on port 0
        port = int(info["listen"].rsplit(":", 1)[1])
        assert info["url"] == f"http://127.0.0.1:{port}/" and not info["token_required"]
        browser = engine.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        yield Setup(module_bus, services, info["url"], browser, data)
    finally:
        if browser is not None:
            browser.close()
        engine.stop()
        failures = services.stop_all()
        assert not failures, "\n".join(failures)


def table(bus, *objects):
    call(bus, SIM, {"op": "reset", "seed": 3})
    ids = [
        call(bus, SIM, {"op": "spawn", "name": n, "x": x, "y": y})["object"]["id"]
        for n, x, y in objects
    ]
    call(bus, SIM, {"op": "settle", "max_time": 2.0})
    return ids


def box_of(page, number: int) -> dict | None:
    return page.evaluate(f"window.afford.boxes.find(b => b.number === {number}) || null")


def say(page, text: str, timeout: float = 120.0) -> dict:
    """Type ``text`` into the box, press Enter, wait for the answer on the page."""
    answers = page.evaluate("window.afford.answers")
    page.fill("#text", text)
    page.press("#text", "Enter")
    page.wait_for_function(f"window.afford.answers > {answers}", timeout=timeout * 1e3)
    return page.evaluate("window.afford.lastAnswer")


def test_the_image_updates_with_labelled_boxes(setup):
    ids = table(setup.bus, ("box-cube", -0.30, 0.10), ("ball-tennis", -0.30, -0.12))
    page = setup.page()
    page.wait_for_function("window.afford.frames >= 20", timeout=30e3)
    seq = page.evaluate("window.afford.lastFrame.seq")
    page.wait_for_function(f"window.afford.lastFrame.seq > {seq}", timeout=10e3)
    assert page.evaluate("window.afford.lastFrame.kind") == "rgb"
    # each object's box labelled with the language's number and words
    page.wait_for_function(
        f"[{ids[0]}, {ids[1]}].every(n => window.afford.boxes.some(b => b.number === n))",
        timeout=30e3,
    )
    named = call(setup.bus, LANG, {"op": "table"})["objects"]
    for obj in named:
        box = box_of(page, obj["id"])
        assert box["noun"] == obj["noun"] and len(box["corners"]) == 8
        assert 0 <= box["u"] <= 640 and 0 <= box["v"] <= 480
        row = page.locator(f'#objects tr[data-number="{obj["id"]}"]')
        assert obj["noun"] in row.inner_text()
    # the box on the left of the robot (larger y) is drawn right of the other: the camera
    # faces the robot across the table
    assert box_of(page, ids[0])["u"] < box_of(page, ids[1])["u"]
    page.check("#depth")
    page.wait_for_function("window.afford.lastFrame.kind === 'depth'", timeout=30e3)
    page.screenshot(path=str(ARTIFACTS / "depth.png"))
    page.uncheck("#depth")
    # the toggle's round trip (the page's view, the console's subscriptions, the next frame
    # sent) took over 10 s once beside three other suites on the 2 cores: 30 s, as the
    # first frames have
    page.wait_for_function("window.afford.lastFrame.kind === 'rgb'", timeout=30e3)
    assert all(s["up"] for s in page.evaluate("window.afford.status.services"))
    assert page.locator("#banner").is_hidden()
    page.screenshot(path=str(ARTIFACTS / "table.png"))
    assert not page.errors
    page.close()


def test_a_typed_question_gets_the_language_answer(setup):
    table(setup.bus, ("box-cube", -0.30, 0.0))
    page = setup.page()
    page.wait_for_function("window.afford.boxes.some(b => b.number === 1)", timeout=30e3)
    # an answer that does not depend on the look: the same text both ways
    direct = call(setup.bus, LANG, {"op": "ask", "text": "what is the flurb?"}, timeout=60)
    reply = say(page, "what is the flurb?")
    assert reply["status"] == direct["status"] == "unknown_words"
    assert reply["answer"] == direct["answer"] and "'flurb'" in reply["answer"]
    # one that does: its words are fused over the object's views, and a look taken in
    # between (the poses moved by 0.1 mm) adds one, so the form is compared, not the numbers
    reply = say(page, "what is object 1?")
    assert reply["status"] == "ok" and reply["answer"].startswith("Object 1 is"), reply
    log = page.locator("#conversation").inner_text()
    assert direct["answer"] in log and reply["answer"] in log
    assert reply["took_ms"] > 0 and reply["console_ms"] >= reply["took_ms"]
    page.close()


def test_the_conversations_state_shows_and_a_miss_gets_suggestions_to_click(setup):
    """Issue 43, item 4: what "it" and "again" refer to, under the conversation; after a
    sentence not understood, sentences that would be, one click from the box."""
    table(setup.bus, ("box-cube", -0.30, 0.0))
    page = setup.page()
    page.wait_for_function("window.afford.boxes.some(b => b.number === 1)", timeout=30e3)
    reply = say(page, "what is object 1?")
    assert reply["conversation"]["it"] == 1, reply
    shown = page.locator("#context").inner_text()
    assert "it: object 1" in shown and "again: what is (object 1)" in shown, shown
    miss = say(page, "flurb object 1")  # no known word within reach of "flurb"
    assert miss["status"] == "unknown_words" and miss["suggestions"], miss
    buttons = page.locator("#conversation .suggestion")
    assert buttons.count() == len(miss["suggestions"])
    buttons.first.click()
    assert page.input_value("#text") == miss["suggestions"][0]
    tried = say(page, page.input_value("#text"))  # the suggestion, said: understood
    assert tried["status"] in ("ok", "ambiguous", "refused"), tried
    page.screenshot(path=str(ARTIFACTS / "suggestions.png"))
    page.close()


def test_a_push_moves_the_object_and_its_box_on_the_image(setup):
    (oid,) = table(setup.bus, ("box-cube", -0.30, 0.0))
    page = setup.page()
    page.wait_for_function(f"window.afford.boxes.some(b => b.number === {oid})", timeout=30e3)
    before = box_of(page, oid)
    start = call(setup.bus, SIM, {"op": "objects"})["objects"][0]["pose"]["pos"]
    # by number: on the module's small preset the cube's noun can change from one look to
    # the next (a fresh clone's run read "ball" on the page, then the ask's look said "cup")
    reply = say(page, f"push object {oid} left")
    assert reply["status"] == "ok" and f"push-left on object {oid}" in reply["answer"], reply
    end = call(setup.bus, SIM, {"op": "objects"})["objects"][0]["pose"]["pos"]
    dy = end[1] - start[1]
    assert dy < -0.03  # the robot's left is -y (iCub's root frame)
    # the box follows: the same number, moved on the image the way the object moved
    # (the camera faces the robot: its left is the image's right)
    found = f"window.afford.boxes.find(b => b.number === {oid})"
    moved = f"(b => b && b.u > {before['u'] + 30})({found})"
    try:
        page.wait_for_function(moved, timeout=30e3)
    except playwright.TimeoutError:  # say what the page shows instead (one such miss in 50)
        boxes = page.evaluate("window.afford.boxes")
        pytest.fail(f"object {oid} moved {dy * 100:.1f} cm but its box did not follow on the "
                    f"page in 30 s: before {before}, the page's boxes now {boxes}")  # fmt: skip
    after = box_of(page, oid)
    assert after["noun"]  # still named
    page.screenshot(path=str(ARTIFACTS / "push.png"))
    page.close()


def test_a_named_object_no_longer_seen_stays_where_it_was_last_seen(setup):
    """Perception keeps the track of an object it no longer sees (hidden, or taken away:
    the camera cannot tell which) with its last box; the page draws it there, dashed, and
    its row says so, rather than dropping it."""
    cube, ball = table(setup.bus, ("box-cube", -0.30, 0.10), ("ball-tennis", -0.30, -0.12))
    page = setup.page()
    shown = "window.afford.boxes.some(b => b.number === n && !b.hidden)"
    named = f"[{cube}, {ball}].every(n => {shown})"
    page.wait_for_function(named, timeout=30e3)
    seen = box_of(page, ball)
    call(setup.bus, SIM, {"op": "remove", "object": ball})
    hidden = f"(b => b && b.hidden)(window.afford.boxes.find(b => b.number === {ball}))"
    page.wait_for_function(hidden, timeout=30e3)
    last = box_of(page, ball)
    assert abs(last["u"] - seen["u"]) < 10 and abs(last["v"] - seen["v"]) < 10
    assert "not seen now" in page.locator(f'#objects tr[data-number="{ball}"]').inner_text()
    assert not box_of(page, cube)["hidden"]
    page.screenshot(path=str(ARTIFACTS / "hidden.png"))
    page.close()


def test_html_in_a_sentence_or_a_name_is_shown_as_text(setup):
    table(setup.bus, ("box-cube", -0.30, 0.0))
    page = setup.page()
    page.wait_for_function("window.afford.frames > 0", timeout=30e3)
    attack = '<img src=x onerror="window.pwned=1">what is <b>object</b> 1?'
    reply = say(page, attack)
    assert reply["status"] == "unknown_words"
    named = "push the <script>window.pwned=2</script> left"
    say(page, named)
    log = page.locator("#conversation")
    assert attack in log.inner_text() and "<script>" in log.inner_text()
    assert log.locator("img, b, script").count() == 0
    assert page.evaluate("window.pwned") is None
    page.fill("#text", "push " * 120)  # 600 characters: the box keeps the first 500
    assert len(page.input_value("#text")) == 500  # (the service refuses more: below)
    page.close()


def test_a_plan_and_a_collection_show_their_progress(setup):
    table(setup.bus, ("box-cube", -0.30, 0.0))
    page = setup.page()
    page.wait_for_function("window.afford.status !== null", timeout=30e3)
    # the planner's execute publishes each step it runs and then the end (at once when the
    # preset's models find no plan for the move); the page lists what the stream said. The
    # end and the answer travel apart (a publication, a query's reply), so the test waits
    # for the end on its own subscriber, then for the page to show that many lines
    heard, ended = [], threading.Event()

    def on_progress(sample):
        heard.append(msgpack.unpackb(sample.payload.to_bytes()))
        if heard[-1]["done"]:
            ended.set()

    sub = setup.bus.declare_subscriber("icub/planner/progress", on_progress)
    try:
        say(page, "move object 1 left")
        assert ended.wait(60), heard
    finally:
        sub.undeclare()
    request = heard[-1]["request"]
    lines = [m for m in heard if m["request"] == request]
    page.wait_for_function(
        f"document.querySelectorAll('#plan li').length === {len(lines)}", timeout=30e3
    )
    shown = page.locator("#plan li").all_inner_texts()
    for step, line in zip(lines, shown, strict=True):
        if step["done"]:
            assert ("goal" in line) and (step["reason"] in line if step["step"] == 0 else True)
        else:
            assert step["behavior"] in line and step["observed"] in line, line
    status = json.loads(urllib.request.urlopen(setup.url + "api/status", timeout=10).read())
    assert [m["step"] for m in status["plan"]] == [m["step"] for m in lines]
    # a collection: afford collect publishes done/total per stored interaction
    env = dict(os.environ, PYTHONPATH=str(REPO), AFFORD_DATA_DIR=str(setup.data))
    env.update(setup.services.router.env)
    collect(env, "--run", "c-progress", "--objects", "1", "--placements", "1")
    page.wait_for_function(
        "document.getElementById('collect').textContent.includes('(finished)')", timeout=30e3
    )
    text = page.locator("#collect").inner_text()
    assert text.startswith("c-progress: 6/6"), text  # 1 object x 1 placement x 6 behaviors
    counts = [int(entry.rsplit(" ", 1)[1]) for entry in text.split("; ", 1)[1].split(", ")]
    assert sum(counts) == 6, text  # the label counts of the six
    page.close()


def post(url: str, body: object, headers: dict | None = None) -> tuple[int, dict]:
    data = json.dumps(body).encode()
    request = urllib.request.Request(
        url, data=data, headers={"Content-Type": "application/json", **(headers or {})}
    )
    try:
        with urllib.request.urlopen(request, timeout=60) as response:
            return response.status, json.loads(response.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())


def test_bad_asks_are_refused_by_name(setup):
    ask = setup.url + "api/ask"
    assert post(ask, {"text": "x" * 501})[1]["code"] == "too_long"
    assert post(ask, {"text": ""})[1]["code"] == "bad_request"
    assert post(ask, ["what is object 1?"])[1]["code"] == "bad_request"
    code, reply = post(ask, {"text": "what is object 1?"}, {"Origin": "http://evil.example"})
    assert code == 400 and reply["code"] == "cross_origin"
    status, ok = post(ask, {"text": "what is object 1?"})
    assert status == 200 and ok["status"] in ("ok", "refused")


def test_a_stopped_language_service_is_said_so_and_back_when_it_is(setup):
    table(setup.bus, ("box-cube", -0.30, 0.0))
    page = setup.page()
    page.wait_for_function("window.afford.status !== null", timeout=30e3)
    language = next(p for p in setup.services.procs if p.name == "services.language")
    assert language.terminate(10) == 0
    page.wait_for_function(
        "window.afford.status.services.find(s => s.name === 'language').up === false",
        timeout=30e3,
    )
    banner = page.locator("#banner")
    assert banner.is_visible() and "language service is not running" in banner.inner_text()
    reply = say(page, "what is object 1?")
    assert reply["status"] == "error" and "icub/language/rpc" in reply["answer"]
    page.screenshot(path=str(ARTIFACTS / "language-down.png"))
    setup.services.start("services.language", "language")
    page.wait_for_function(
        "window.afford.status.services.find(s => s.name === 'language').up === true",
        timeout=60e3,
    )
    assert banner.is_hidden()
    assert say(page, "what is object 1?")["status"] == "ok"
    page.close()


def test_a_console_with_a_token_refuses_what_comes_without_it(setup):
    port = free_port()
    token = "s3cret-token"
    proc = setup.services.start(
        "services.console", "console", instance="tokened",
        AFFORD_CONSOLE_LISTEN=f"127.0.0.1:{port}", AFFORD_CONSOLE_TOKEN=token,
    )  # fmt: skip
    base = f"http://127.0.0.1:{port}/"
    table(setup.bus, ("box-cube", -0.30, 0.0))
    start = call(setup.bus, SIM, {"op": "objects"})["objects"][0]["pose"]["pos"]
    code, reply = post(base + "api/ask", {"text": "push object 1 left"})
    assert code == 401 and reply["code"] == "token_required" and reply["status"] == "refused"
    end = call(setup.bus, SIM, {"op": "objects"})["objects"][0]["pose"]["pos"]
    assert math.dist(start, end) < 1e-6  # the refused push moved nothing
    with pytest.raises(urllib.error.HTTPError) as page_refused:
        urllib.request.urlopen(base, timeout=10)
    assert page_refused.value.code == 401
    code, reply = post(base + "api/ask", {"text": "what is object 1?"}, {"X-Console-Token": token})
    assert code == 200 and reply["status"] == "ok"
    page = setup.page(base + f"?token={token}")  # the URL it prints: the cookie from then on
    page.wait_for_function("window.afford.frames > 0", timeout=30e3)
    assert say(page, "what is object 1?")["status"] == "ok"
    page.close()
    assert proc.terminate(10) == 0
