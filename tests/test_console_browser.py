"""The operator console end to end, in a real headless browser: Playwright for Python driving
Debian's chromium (``executable_path``; no browser is downloaded).

One mission (seed 0, started autonomous, 20 s veto window, x8) is flown by the console's server
while the page is used as a person would: see the aircraft and the first messages, switch to
mixed, veto a proposal inside its window, let the next one pass, send an aircraft to a clicked
point and watch it turn. ``HUT_WRITE_FIGURES=1`` also writes the screenshot of the README
(docs/figures/console.png; scripts/console_screenshot.sh).

A second mission (seed 0, mixed, the team's answers projected on the physics, x4), while the
first rests, is flown by a person who takes the initiative: an assignment clicked on the map and
a swap from the lists, each answered by the team with its numbers; the MAV flown by hand from
the keyboard into a turn and given back to its autopilot; then from a gamepad (the Gamepad API,
stubbed in the page: a headless browser has no gamepad).
"""

from __future__ import annotations

import math
import os
import shutil
import socket
import threading
import time
from pathlib import Path

import pytest

from hut_mj.console.server import server
from hut_mj.console.session import ConsoleSession
from hut_mj.mission.executor import MissionConfig
from hut_mj.mission.whatif import ProjectionConfig

TOKEN = "browser-test-token"
ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


def _chromium() -> str:
    for name in (os.environ.get("HUT_CHROMIUM"), "chromium", "chromium-browser"):
        if name and shutil.which(name):
            return shutil.which(name)
    if os.environ.get("CI"):
        pytest.fail("no chromium: .ci/run installs Debian's chromium with apt")
    pytest.skip("no chromium binary (Debian: apt-get install -y chromium; or set HUT_CHROMIUM)")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def console(tmp_path_factory):
    out = tmp_path_factory.mktemp("console")
    session = ConsoleSession(0, MissionConfig(mode="autonomous", veto_window=20.0), speed=8, out=out, view_3d=True)
    for base in _serve(session):
        yield session, base


def _serve(session: ConsoleSession):
    """Serve ``session`` on a free loopback port (with the token) until the generator resumes."""
    port = _free_port()
    web = server(session, "127.0.0.1", port, TOKEN)
    thread = threading.Thread(target=web.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 30
    while not web.started:
        assert time.monotonic() < deadline, "the console's server did not start"
        time.sleep(0.05)
    yield f"http://127.0.0.1:{port}"
    web.should_exit = True
    thread.join(timeout=30)


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=_chromium(), args=["--no-sandbox"])
        yield browser
        browser.close()


def _open(browser, base: str, init: str = ""):
    """A page of the console at ``base``, and the errors it raises; ``init`` runs before its scripts."""
    page = browser.new_page(viewport={"width": 1600, "height": 1100})
    errors = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    # what the page's Content-Security-Policy blocked: nothing the page needs
    page.add_init_script("window.__csp = []; document.addEventListener('securitypolicyviolation', "
                         "e => window.__csp.push(`${e.violatedDirective} ${e.blockedURI}`));" + init)
    page.goto(f"{base}/?token={TOKEN}")
    return page, errors


@pytest.fixture(scope="module")
def page(console, browser):
    page, errors = _open(browser, console[1])
    yield page
    assert not errors, errors
    assert page.evaluate("window.__csp") == []
    page.close()


def _state(page):
    return page.evaluate("window.hut.state()")


def _until(page, expression: str, timeout: float):
    """Wait (bounded, ``timeout`` ms) until ``expression`` is truthy in the page; its value.
    Playwright's ``wait_for_function`` evaluates with ``eval``, which the page's CSP refuses."""
    deadline = time.monotonic() + timeout / 1000
    while not (value := page.evaluate(expression)):
        assert time.monotonic() < deadline, (f"timed out after {timeout / 1000:g} s waiting for {expression} "
                                             f"(the page says: {page.locator('#toast').inner_text()!r})")
        page.wait_for_timeout(50)
    return value


def _messages(page):
    return page.evaluate("window.hut.messages()")


def _decision(page, proposal_id):
    for m in _messages(page):
        if m["kind"] == "decision" and m["data"]["decision"]["proposal"]["id"] == proposal_id:
            return m
    return None


def test_the_page_shows_the_aircraft_and_the_first_messages(page):
    page.wait_for_selector("#aircraft tbody tr[data-course]", timeout=60_000)
    assert page.locator("#aircraft tbody tr").count() == 5
    _until(page, "window.hut.messages().length > 0", timeout=60_000)
    assert "planned" in page.locator("#messages .msg").first.inner_text()
    assert page.locator("#modes button.active").inner_text() == "autonomous"
    _until(page, "document.getElementById('view3d').querySelector('iframe') !== null", timeout=30_000)
    # the 3D view loads inside the page's CSP (frame-src: the loopback) and draws
    page.frame_locator("#view3d iframe").locator("canvas").first.wait_for(timeout=30_000)
    assert page.evaluate("window.__csp") == []


def test_pause_stops_the_mission_clock_and_resume_restarts_it(page):
    page.click("#pause")
    _until(page, "window.hut.state().paused === true", timeout=10_000)
    held = _state(page)["time"]
    page.wait_for_timeout(1500)  # 12 decisions at x8, were it running
    assert _state(page)["time"] <= held + 1.0 and page.locator("#pause").inner_text() == "resume"
    page.select_option("#speed", "4")
    _until(page, "window.hut.state().speed === 4", timeout=10_000)
    page.click("#pause")
    _until(page, f"window.hut.state().time > {held} + 3", timeout=20_000)
    page.select_option("#speed", "8")
    _until(page, "window.hut.state().speed === 8", timeout=10_000)


def test_switch_to_mixed_then_veto_one_proposal_and_let_the_next_pass(page):
    page.click("#modes button[data-mode=mixed]")
    _until(page, "window.hut.state().mode === 'mixed'", timeout=30_000)
    # The pointer rests on the message list, which holds it still, and a proposal with most of its
    # window ahead (20 s of mission time: 2.5 s here) is vetoed. The server says at once whether the
    # veto reaches the decision before the proposal runs: on a loaded machine the click can come too
    # late, which must be refused on the page (or the button already disabled; then the next fresh
    # proposal is taken), never sent and lost.
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    page.hover("#messages")
    vetoed, tried = None, -1
    for _ in range(3):
        fresh = ("window.hut.state().pending.find(p => p.deadline !== null && "
                 f"p.id > {tried} && p.deadline - window.hut.state().time > 12)")
        candidate = _until(page, f"(() => {{ const p = {fresh}; return p ? p.id : null; }})()", timeout=90_000)
        tried = candidate
        button = page.locator(f".msg.proposal[data-proposal='{candidate}'] button.veto")
        try:
            button.click(timeout=10_000)
        except PlaywrightTimeout:  # the page closed the window first: it shows the button disabled
            assert button.is_disabled(), "the veto button could not be clicked, yet its window is open"
            continue
        _until(page, f"document.getElementById('toast').textContent.includes('proposal {candidate}')",
               timeout=10_000)
        toast = page.locator("#toast")
        if toast.get_attribute("class") == "ok":
            assert f"veto proposal {candidate}: sent" in toast.inner_text()
            vetoed = candidate
            break
        assert f"too late: proposal {candidate}" in toast.inner_text(), toast.inner_text()
        page.locator("#messages .msg.refused", has_text=f"too late: proposal {candidate}").wait_for(timeout=10_000)
    assert vetoed is not None, "three vetoes in a row came too late"
    _until(page, f"window.hut.messages().some(m => m.kind === 'decision' && "
           f"m.data.decision.proposal.id === {vetoed})", timeout=30_000)
    decision = _decision(page, vetoed)
    assert decision["data"]["decision"]["outcome"] == "vetoed", decision
    assert "vetoed by the console" in decision["text"]
    proposal = next(m["data"]["proposal"] for m in _messages(page)
                    if m["kind"] == "proposal" and m["data"]["proposal"]["id"] == vetoed)
    assert decision["time"] < proposal["deadline"]  # inside its window
    # the next proposal: nobody answers, it runs when its window ends
    _until(page, f"window.hut.state().pending.some(p => p.id > {vetoed})", timeout=90_000)
    following = min(p["id"] for p in _state(page)["pending"] if p["id"] > vetoed)
    _until(page, f"window.hut.messages().some(m => m.kind === 'decision' && "
           f"m.data.decision.proposal.id === {following})", timeout=60_000)
    ran = _decision(page, following)
    assert ran["data"]["decision"]["outcome"] == "run" and "no veto within the 20 s window" in ran["text"]
    assert page.locator(f".msg.proposal[data-proposal='{following}'] button.veto").is_disabled()
    # the vetoed one did not run: no decision ran it
    assert all(not (m["kind"] == "decision" and m["data"]["decision"]["proposal"]["id"] == vetoed
                    and m["data"]["decision"]["outcome"] == "run") for m in _messages(page))
    page.mouse.move(5, 5)  # the pointer leaves the list: it follows the newest message again
    _until(page, "(() => { const b = document.getElementById('messages'); "
           "return b.scrollHeight - b.scrollTop - b.clientHeight < 40; })()", timeout=10_000)


def test_an_aircraft_sent_to_a_clicked_point_turns_towards_it(page):
    page.locator("#aircraft tr[data-name=UAVz1]").click()
    assert page.locator("#selected").inner_text() == "UAVz1"
    state = _state(page)
    uav = next(a for a in state["aircraft"] if a["name"] == "UAVz1")
    course = math.radians(uav["course"])
    bounds = page.evaluate("window.hut.scenario().bounds")
    tasks = page.evaluate("window.hut.scenario().task_locations") + [
        [u["x"], u["y"]] for u in state["units"] if u["kind"] == "target"]
    goal = None
    for side in (math.pi / 2, -math.pi / 2):  # a point square to its course, on the map, clear of the
        x, y = uav["x"] + 3000 * math.cos(course + side), uav["y"] + 3000 * math.sin(course + side)
        clear = all(math.dist((x, y), task) > 1000.0 for task in tasks)  # task locations and targets (a
        # click on one assigns it)
        if bounds["x0"] < x < bounds["x1"] and bounds["y0"] < y < bounds["y1"] and clear:
            goal = (x, y)
            break
    assert goal is not None
    px, py = page.evaluate(f"window.hut.clientPoint({goal[0]}, {goal[1]})")
    page.mouse.click(px, py)
    _until(page, "window.hut.messages().some(m => m.kind === 'command' && m.data.command.kind === 'goto' "
           "&& m.data.outcome === 'accepted')", timeout=30_000)

    def turned() -> float:
        now = next(a for a in _state(page)["aircraft"] if a["name"] == "UAVz1")["course"]
        return abs((now - uav["course"] + 180.0) % 360.0 - 180.0)

    deadline = time.monotonic() + 30
    while turned() < 45.0:
        assert time.monotonic() < deadline, f"UAVz1 turned only {turned():.0f} deg towards the clicked point"
        page.wait_for_timeout(200)
    now = next(a for a in _state(page)["aircraft"] if a["name"] == "UAVz1")
    bearing = math.atan2(goal[1] - now["y"], goal[0] - now["x"])
    off = abs((math.degrees(bearing) - now["course"] + 180.0) % 360.0 - 180.0)
    assert off < abs((math.degrees(bearing) - uav["course"] + 180.0) % 360.0 - 180.0)  # now more towards it


def test_bad_commands_are_refused_on_the_page_and_the_mission_goes_on(page):
    before = _state(page)["time"]
    page.evaluate("window.hut.sendRaw('{bad')")
    page.evaluate("window.hut.send({type: 'command', kind: 'goto', aircraft: 'UAVz1', x: 1e9, y: 0})")
    page.evaluate("window.hut.send({type: 'command', kind: 'veto', proposal: 100000})")
    for reason in ("malformed JSON", "off the map", "proposal 100000 is not open"):
        page.locator("#messages .msg.refused", has_text=reason).wait_for(timeout=10_000)
    _until(page, "window.hut.state().time > %f + 3" % before, timeout=30_000)
    assert not _state(page)["error"]


def test_the_screenshot_and_the_token(console, page, tmp_path):
    import httpx
    from websockets.exceptions import InvalidStatus
    from websockets.sync.client import connect

    base = console[1]
    page.wait_for_timeout(1500)
    target = ROOT / "docs" / "figures" / "console.png" if os.environ.get("HUT_WRITE_FIGURES") else tmp_path / "c.png"
    page.screenshot(path=str(target))
    assert target.stat().st_size > 50_000
    assert httpx.get(f"{base}/").status_code == 403
    assert httpx.get(f"{base}/api/state").status_code == 403
    assert httpx.get(f"{base}/?token={TOKEN}").status_code == 200
    with pytest.raises(InvalidStatus) as refused:
        connect(base.replace("http", "ws") + "/ws")
    assert refused.value.response.status_code == 403
    with connect(base.replace("http", "ws") + f"/ws?token={TOKEN}") as ws:
        assert '"type": "init"' in ws.recv(timeout=10)


def test_another_page_cannot_frame_the_console(console, page):
    """Clickjacking: the console's frame-ancestors 'none' (and X-Frame-Options) keep it out of
    any other page's frames; chromium says so on that page's console."""
    other = page.context.browser.new_page()
    try:
        said = []
        other.on("console", lambda message: said.append(message.text))
        other.set_content(f'<iframe src="{console[1]}/?token={TOKEN}"></iframe>')
        deadline = time.monotonic() + 20
        while not any("frame-ancestors" in text for text in said):
            assert time.monotonic() < deadline, f"the console was framed by another page: {said}"
            other.wait_for_timeout(50)
        assert other.frames[1].evaluate("document.title") != "hut-mj console"
    finally:
        other.close()


def test_a_page_whose_pilot_script_comes_late_renders_the_mission(console, browser):
    """On a loaded machine the mission's first state can come in before pilot.js has run: the page
    renders it (then ``window.pilot`` is still the element #pilot, not a script's object), and
    the pilot's panel shows once its script arrives."""
    page = browser.new_page(viewport={"width": 1600, "height": 1100})
    errors, held = [], []
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.route("**/static/pilot.js", held.append)  # held back until the page has rendered a state
    try:
        page.goto(f"{console[1]}/?token={TOKEN}", wait_until="commit")
        _until(page, "window.hut && window.hut.state() !== null && document.querySelector('#clock').textContent", 30_000)
        assert held and page.evaluate("window.hut.pilot") is None
        held[0].continue_()
        _until(page, "window.hut.pilot && document.querySelector('#pilot-state').textContent", 30_000)
        assert "under its autopilot" in page.text_content("#pilot-state")
        assert not errors, errors
    finally:
        page.close()


# ---------------------------------------------------------------------------- the person's initiative

#: A gamepad the page's script can read (a headless browser has none): ``window.__pad`` is what
#: ``navigator.getGamepads()`` gives, ``null`` for none.
GAMEPAD = ("window.__pad = null; Object.defineProperty(navigator, 'getGamepads', "
           "{value: () => [window.__pad], configurable: true});")


@pytest.fixture(scope="module")
def team_console(console, tmp_path_factory):
    """Mixed mode with the team's answers on the physics (small projections, so they come fast);
    the first mission rests meanwhile (the machine is small)."""
    assert console[0].submit('{"type": "control", "action": "pause"}').ok
    config = MissionConfig(mode="mixed", veto_window=20.0, evaluate=("command",),
                           projection=ProjectionConfig(horizon=10.0, rollouts=2))
    session = ConsoleSession(0, config, speed=4, out=tmp_path_factory.mktemp("team"))
    for base in _serve(session):
        yield session, base


@pytest.fixture(scope="module")
def team_page(team_console, browser):
    page, errors = _open(browser, team_console[1], GAMEPAD)
    page.wait_for_selector("#aircraft tbody tr[data-course]", timeout=60_000)
    yield page
    assert not errors, errors
    assert page.evaluate("window.__csp") == []
    page.close()


def _mav(page):
    return next(a for a in _state(page)["aircraft"] if a["name"] == "MAV")


def _answer_of(page, kind: str):
    """Wait for the team's answer to the person's ``kind`` command; the answer box then."""
    _until(page, f"window.hut.answer() && window.hut.answer().about.kind === '{kind}'", timeout=90_000)
    box = page.locator("#answer")
    box.wait_for(state="visible", timeout=10_000)
    return page.evaluate("window.hut.answer()"), box


def _check_figures(answer, box):
    assert answer["verdict"] in ("accept", "warn", "counter"), answer
    assert "P(MAV lost)" in answer["reason"] and "return" in answer["reason"]
    assert f": {answer['verdict']}" in box.locator(".verdict").inner_text()
    rows = box.locator("table.figures tr[data-candidate]")
    assert sorted(rows.nth(k).get_attribute("data-candidate") for k in range(rows.count())) == ["command", "without"]
    cells = rows.first.locator("td")
    assert cells.count() == 6 and "\u00b1" in cells.nth(3).inner_text()  # exposure: mean +- sd


def _settle(page, answer, box) -> str:
    """What became of the command: accepted at once, or held by the team's advice (insisted on
    here, from the answer box)."""
    if answer["verdict"] != "accept":
        box.locator("button.veto", has_text="insist").click(timeout=10_000)
    _until(page, "window.hut.answer().outcome", timeout=60_000)
    return page.evaluate("window.hut.answer().outcome")


def test_an_assignment_clicked_on_the_map_is_answered_by_the_team_with_its_numbers(team_page):
    page = team_page
    page.locator("#aircraft tr[data-name=UAVz1]").click()
    x, y = page.evaluate("window.hut.scenario().task_locations[2]")  # TL3
    px, py = page.evaluate(f"window.hut.clientPoint({x}, {y})")
    page.mouse.click(px, py)
    _until(page, "document.getElementById('toast').textContent.includes('assign UAVz1 TL3: sent')", timeout=10_000)
    answer, box = _answer_of(page, "assign")
    assert answer["about"]["aircraft"] == "UAVz1" and answer["about"]["place"] == "TL3"
    assert answer["about"]["source"] == "console"
    _check_figures(answer, box)
    outcome = _settle(page, answer, box)
    assert "accepted" in outcome or "insisted" in outcome, outcome
    # the same answer is in the message list, with its figures
    page.locator("#messages .msg.evaluation table.figures").first.wait_for(timeout=10_000)


def test_a_swap_of_two_formations_from_the_lists_is_answered_too(team_page):
    page = team_page
    page.click("#formations button[data-formation=Formation1]")
    assert page.locator("#selected").inner_text() == "Formation1"
    assert page.locator("#aircraft tr.selected").count() == 2  # both its aircraft
    page.select_option("#swap-with", "Formation2")
    page.click("#swap")
    answer, box = _answer_of(page, "swap")
    assert (answer["about"]["aircraft"], answer["about"]["other"]) == ("Formation1", "Formation2")
    _check_figures(answer, box)
    _settle(page, answer, box)


def test_a_site_of_the_pilots_feed_the_team_lacks_is_reported_from_the_page(team_page):
    page = team_page
    _until(page, "window.hut.state().unknown.length > 0", timeout=30_000)
    site = _state(page)["unknown"][0]
    row = page.locator(f"#unknown .site[data-unit='{site['name']}']")
    assert ("the team lacks it" if site["team"] is None else "the team has it at") in row.inner_text()
    row.locator("button.report").click()
    _until(page, f"document.getElementById('toast').textContent.includes('report {site['name']}')", timeout=10_000)
    _until(page, f"window.hut.messages().some(m => m.kind === 'event' && m.text.includes('reports {site['name']}'))",
           timeout=30_000)
    _until(page, f"!window.hut.state().unknown.some(u => u.name === '{site['name']}')", timeout=30_000)
    page.locator(f"#unknown .site[data-unit='{site['name']}']").wait_for(state="detached", timeout=10_000)


def test_the_mav_flown_by_hand_from_the_keyboard_turns_and_goes_back_to_its_autopilot(team_page):
    page = team_page
    page.locator("#pilot-state").click()  # the focus off the lists: the arrow keys are the pilot's
    before = _mav(page)
    for _ in range(6):  # 6 x 5 deg: a right bank of 30 deg; the rest is left to the autopilot
        page.keyboard.press("ArrowRight")
    page.keyboard.press("PageUp")
    assert page.evaluate("window.hut.pilot.state().set.roll") == 30
    # at most one fly command each 250 ms: the mission has every setpoint after the last one
    _until(page, "(window.hut.state().manual.MAV || {}).roll === 30 && window.hut.state().manual.MAV.altitude "
           "=== window.hut.pilot.state().set.altitude", timeout=30_000)
    manual = _state(page)["manual"]["MAV"]
    assert manual["speed"] is None and manual["altitude"] == page.evaluate("window.hut.pilot.state().set.altitude")
    assert abs(manual["altitude"] - (before["altitude"] + 50)) <= 20  # 50 m up from where it was (to 10 m)
    assert "flown by hand" in page.locator("#pilot-state").inner_text()
    start = _mav(page)

    def turned() -> float:  # clockwise, deg: a right bank turns the course down
        return (start["course"] - _mav(page)["course"]) % 360.0

    deadline = time.monotonic() + 60
    while not (_mav(page)["roll"] > 20.0 and 30.0 < turned() < 300.0):
        assert time.monotonic() < deadline, f"the MAV banked {_mav(page)['roll']:.0f} deg, turned {turned():.0f} deg"
        page.wait_for_timeout(200)
    assert _mav(page)["doing"] == "operator's fly"
    page.keyboard.press("Escape")
    _until(page, "Object.keys(window.hut.state().manual).length === 0", timeout=30_000)
    _until(page, "window.hut.messages().some(m => m.kind === 'finish' && "
           "m.text.includes('MAV drops the operator\\'s command'))", timeout=30_000)
    assert "under its autopilot" in page.locator("#pilot-state").inner_text()
    assert page.evaluate("window.hut.pilot.state().on") is False
    # the pilot's stream of fly commands is one line of the list, not one line a command
    assert page.locator("#messages .msg[data-fly]").count() >= 1


def test_a_gamepad_flies_the_mav_and_its_b_button_gives_it_back(team_page):
    page = team_page
    page.evaluate("window.__pad = {id: 'hut test pad', connected: true, axes: [-1, 0, 0, 0], "
                  "buttons: [{pressed: false}, {pressed: false}]}")
    _until(page, "document.getElementById('pilot-pad').textContent.includes('hut test pad')", timeout=10_000)
    _until(page, "(window.hut.state().manual.MAV || {}).roll === -45", timeout=30_000)  # full left
    assert _state(page)["manual"]["MAV"]["altitude"] is None  # sticks at rest: the autopilot holds
    _until(page, "window.hut.state().aircraft[0].roll < -20", timeout=30_000)
    page.evaluate("window.__pad = {...window.__pad, axes: [0, 0, 0, 0], buttons: [{pressed: false}, {pressed: true}]}")
    _until(page, "Object.keys(window.hut.state().manual).length === 0", timeout=30_000)
    page.evaluate("window.__pad = null")
    _until(page, "document.getElementById('pilot-pad').textContent.includes('no gamepad')", timeout=10_000)
