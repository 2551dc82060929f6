"""Browser tests in headless Chromium (Debian's, driven by Playwright; no browser download).

`make test` installs Debian's chromium when it is missing. Screenshots are saved for a
person to look at under ``$CRPLAN_TEST_ARTIFACTS``, else ``crplan-test-artifacts`` in the
system's temporary folder (nothing is written into the checkout).
"""

import os
import shutil
import socket
import tempfile
import threading
import time
from pathlib import Path

import pytest

from crplan.cli.main import main
from crplan.wear.store import WearStore

ARTIFACTS = Path(os.environ.get("CRPLAN_TEST_ARTIFACTS")
                 or Path(tempfile.gettempdir()) / "crplan-test-artifacts")
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--no-first-run", "--disable-sync",
        "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]


@pytest.fixture(scope="module")
def browser():
    if not Path(CHROMIUM).exists():
        pytest.fail("Debian's chromium is not installed: `make test` installs it "
                    "(apt-get install chromium)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


def _page(browser):
    page = browser.new_page(viewport={"width": 1500, "height": 950})
    errors = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    return page, errors


def test_static_view_opens_without_errors_and_shows_every_point(browser, tmp_path, capsys):
    plans = []
    for name in ("ga", "astar"):
        f = tmp_path / f"{name}.json"
        assert main(["plan", "--env", "1", "--start", "50,47", "--goal", "3,14",
                     "--planner", name, "--json"]) == 0
        f.write_text(capsys.readouterr().out)
        plans += ["--plan", str(f)]
    out = tmp_path / "view.html"
    assert main(["view", "--env", "1", "--sections", "2", "--index", "50,47", *plans,
                 "--out", str(out)]) == 0
    assert "<script src=" not in out.read_text()  # self-contained: nothing to fetch
    page, errors = _page(browser)
    page.goto(out.as_uri())
    page.wait_for_function("document.querySelector('#view').data !== undefined")
    counts = page.evaluate("document.querySelector('#view').data"
                           ".filter(t => t.name.startsWith('points')).map(t => t.x.length)")
    names = page.evaluate("document.querySelector('#view').data.map(t => t.name)")
    assert counts == [165, 165]
    assert any(n.startswith("ga F=") for n in names)
    assert any(n.startswith("astar F=") for n in names)
    page.wait_for_timeout(500)
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "static_view.png"))
    assert errors == []


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def app_server(tmp_path):
    import uvicorn

    from crplan.web.server import create_app

    db = tmp_path / "app.db"
    port = _free_port()
    server = uvicorn.Server(uvicorn.Config(create_app(db, board="sim://?seed=1"),
                                           host="127.0.0.1", port=port, log_level="warning"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.time() + 20
    while not server.started and time.time() < deadline:
        time.sleep(0.05)
    assert server.started
    yield f"http://127.0.0.1:{port}/", db
    server.should_exit = True
    thread.join(timeout=10)


def test_app_judgements_goal_plans_and_execute(browser, app_server):
    url, db = app_server
    page, errors = _page(browser)
    page.goto(url)
    page.wait_for_function("window.crplanReady === true", timeout=30_000)
    # the board boots not homed: the page offers to home it; then board and store agree
    page.click("#home")
    page.wait_for_function("document.querySelector('#status').textContent === 'board homed'",
                           timeout=30_000)
    assert "(in sync)" in page.text_content("#live")
    assert page.get_attribute("#status", "class") == "ok"
    assert page.text_content("#weights").startswith("0.250, 0.250")
    # judgements update the weights live
    page.fill("#j-distance-motor", "2")
    page.wait_for_function("!document.querySelector('#weights').textContent"
                           ".startsWith('0.250')")
    weights = [float(x) for x in page.text_content("#weights").split(",")]
    assert weights[0] > weights[1] and abs(sum(weights) - 1) < 3e-3  # shown to 3 places
    assert page.text_content("#cr").endswith("(consistent)")
    # clicking a goal point (plotly's click event on section 1's point 3) plans with all three
    page.evaluate("document.getElementById('view').emit('plotly_click', "
                  "{points: [{customdata: [0, 3]}]})")
    page.wait_for_selector("tr.plan-row", timeout=30_000)
    rows = page.eval_on_selector_all("tr.plan-row td:first-child",
                                     "els => els.map(e => e.textContent)")
    assert rows == ["ga", "astar", "optimal"]
    page.screenshot(path=str(ARTIFACTS / "app_plans.png"))
    with WearStore.open(db) as s:
        before = int(s.segment_traversals("demo", 0, _env()).sum())
    page.click("button.execute[data-planner='optimal']")
    page.wait_for_function("document.querySelector('#status').textContent"
                           ".startsWith('executed optimal')", timeout=30_000)
    assert page.get_attribute("#status", "class") == "ok"  # success is not an error
    page.wait_for_function("document.querySelector('#live').textContent"
                           ".includes('[[-210,280]')", timeout=30_000)  # point 3's motors
    with WearStore.open(db) as s:
        after = int(s.segment_traversals("demo", 0, _env()).sum())
        assert s.move_count("demo") == 1
        assert s.robot("demo").pose[0] == 3
    assert after > before
    assert page.evaluate("window.crplanTotalTraversals") > 0  # wear colours come from this
    page.wait_for_timeout(500)
    page.screenshot(path=str(ARTIFACTS / "app_executed.png"))
    assert errors == []


def _env():
    from crplan.geometry.environments import build_environment
    from crplan.robot import Robot

    return Robot.section_graph(build_environment(1))  # the robot's motor states


def test_a_script_in_a_plan_file_does_not_run_in_the_view(browser, tmp_path, capsys):
    """Issue 14: a planner name holding </script><script>... closed the page's script
    element and ran when the view was opened."""
    import json

    assert main(["plan", "--env", "1", "--goal", "3,14", "--json"]) == 0
    plan = json.loads(capsys.readouterr().out)
    plan["planner"] = ("</script><script>document.title='pwned'</script>"
                       "<img src=x onerror=\"document.title='pwned'\">")
    f = tmp_path / "evil.json"
    f.write_text(json.dumps(plan))
    out = tmp_path / "view.html"
    assert main(["view", "--env", "1", "--plan", str(f), "--out", str(out)]) == 0
    page, errors = _page(browser)
    page.goto(out.as_uri())
    page.wait_for_function("document.querySelector('#view').data !== undefined")
    names = page.evaluate("document.querySelector('#view').data.map(t => t.name)")
    assert page.title() != "pwned" and not errors, errors
    assert any(n.startswith("</script><script>") for n in names)  # shown as text
    page.close()
