"""Meshcat views: static pages that render in a real browser, a loopback-only live server."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import tempfile
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from planner import PlannerSettings, StancePlanner
from planner.view import LocalWindow, LoopbackServer, Viewer
from robots import Goal, find_start_configuration, load_scenario

CHROMIUM = shutil.which("chromium")

NEED_BROWSER = os.environ.get("CI", "").lower() in ("1", "true", "yes")
"""Under CI (``CI=true``, as .ci/run is called) the browser tests must run: a missing chromium
or playwright is a failure there, a skip elsewhere."""


def require_chromium() -> str:
    """Chromium's path, or skip (fail under CI)."""
    if CHROMIUM is None:
        if NEED_BROWSER:
            pytest.fail("chromium is missing under CI: `make test` installs it")
        pytest.skip("chromium is installed by make test")
    return CHROMIUM


@pytest.fixture(scope="module")
def short_plan():
    sc = load_scenario("climber-wall")
    q0, _ = find_start_configuration(sc)
    sc.goal = Goal(cm_min=(-10.0, -10.0, sc.robot().com(q0)[2] + 0.05))
    result = StancePlanner(sc, PlannerSettings(time_limit=60, seed=1)).solve(q0)
    assert result.found
    return sc, result.plan


def test_a_static_page_holds_the_robot_holds_regions_and_animation(tmp_path, short_plan):
    sc, plan = short_plan
    viewer = Viewer(sc)
    frames = viewer.animate(plan, speed=2)
    assert frames > len(plan.steps)
    page = viewer.save_html(tmp_path / "plan.html").read_text()
    assert "MeshCat.Viewer" in page and page.count('"') > 100
    paths = {str(p) for p in _paths(viewer.window)}
    assert any(p.startswith("meshcat/robot/") for p in paths)
    assert any(p.startswith("meshcat/holds/h") for p in paths)
    assert any("region_inner" in p for p in paths) and any("cones" in p for p in paths)


def _paths(window: LocalWindow, node=None, prefix=""):
    node = window.tree if node is None else node
    for k, v in node.items():
        yield prefix + k
        yield from _paths(window, v, prefix + k + "/")


def test_the_cm_marker_is_red_outside_the_region(short_plan):
    sc, _ = short_plan
    viewer = Viewer(sc)
    q0, _ = find_start_configuration(sc)
    assert viewer.show(q0, sc.start_stance)
    q = q0.copy()
    q[0] += 1.0  # the whole robot (and its CM) 1 m away from the wall
    assert not viewer.show(q, sc.start_stance)


def test_the_static_page_renders_a_3d_scene_in_headless_chromium(tmp_path, short_plan):
    require_chromium()
    sc, plan = short_plan
    viewer = Viewer(sc)
    viewer.animate(plan, speed=4)
    page = viewer.save_html(tmp_path / "plan.html")
    shot = tmp_path / "shot.png"
    subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
                    "--enable-unsafe-swiftshader", "--virtual-time-budget=10000",
                    "--disable-quic", "--no-first-run", "--disable-background-networking",
                    "--disable-component-update", "--disable-sync",
                    f"--user-data-dir={tempfile.mkdtemp()}", "--window-size=800,600",
                    f"--screenshot={shot}", page.as_uri()],
                   capture_output=True, timeout=120, check=False)
    import matplotlib.image as mpimg

    img = mpimg.imread(shot)[:, :, :3]
    # Meshcat's background is a vertical sky gradient: count pixels far from their row's mode.
    rows = np.median(img, axis=1, keepdims=True)
    drawn = np.mean(np.abs(img - rows).sum(axis=2) > 0.15)
    assert drawn > 0.02, drawn


def test_the_live_server_survives_disconnects_and_listens_on_loopback_only():
    import tornado.ioloop
    import tornado.websocket

    window = LocalWindow()
    import meshcat
    import meshcat.geometry as g

    vis = meshcat.Visualizer(window=window)
    for i in range(200):
        vis[f"s{i}"].set_object(g.Sphere(0.01))
    url = window.serve()
    server = window.server
    assert isinstance(server, LoopbackServer)
    assert server.host == "127.0.0.1"
    ws_url = f"ws://127.0.0.1:{server.port}/"

    async def connect_and_drop() -> int:
        conn = await tornado.websocket.websocket_connect(ws_url)
        got = 0
        for _ in range(5):  # read a little of the scene, then vanish mid-stream
            if await conn.read_message() is not None:
                got += 1
        conn.close()
        return got

    loop = tornado.ioloop.IOLoop(make_current=False)
    for _ in range(5):
        assert loop.run_sync(connect_and_drop, timeout=10) == 5
        vis["late"].set_object(g.Box([0.1, 0.1, 0.1]))  # broadcast to nobody
    loop.close()
    assert urllib.request.urlopen(url, timeout=5).status == 200
    # Nothing listens on a non-loopback address for this port.
    with socket.socket() as s:
        s.settimeout(1.0)
        host = socket.gethostbyname(socket.gethostname())
        if not host.startswith("127."):
            assert s.connect_ex((host, server.port)) != 0
    window.close()
    with pytest.raises(OSError):
        urllib.request.urlopen(url, timeout=2)


def test_the_server_refuses_non_loopback_addresses():
    with pytest.raises(ValueError, match="loopback"):
        LoopbackServer(LocalWindow(), host="0.0.0.0")


def test_the_view_command_writes_a_page_and_rejects_bad_input(tmp_path, short_plan, capsys):
    from experiments.cli import main

    _, plan = short_plan
    path = tmp_path / "plan.json"
    plan.save(path)
    out = tmp_path / "v.html"
    assert main(["view", str(path), "--html", str(out)]) == 0
    assert out.stat().st_size > 100_000
    assert main(["view", "no-such-scenario", "--html", str(out)]) == 2
    assert capsys.readouterr().err.startswith("error: ")
    assert Path(out).exists()


def test_the_three_js_scene_holds_the_robot_holds_and_region_in_the_browser(tmp_path,
                                                                            short_plan):
    require_chromium()
    try:
        import playwright.sync_api as playwright
    except ImportError:
        if NEED_BROWSER:
            pytest.fail("playwright is missing under CI")
        pytest.skip("playwright is not installed")
    sc, plan = short_plan
    viewer = Viewer(sc)
    viewer.animate(plan, speed=4)
    page_path = viewer.save_html(tmp_path / "plan.html")
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=[
            "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader"])
        page = browser.new_page()
        page.goto(page_path.as_uri())
        page.wait_for_function("window.stanceplan_commands !== undefined", timeout=60000)
        names = set(page.evaluate(
            "() => { const n = []; window.viewer.scene.traverse(o => n.push(o.name)); "
            "return n; }"))
        browser.close()
    assert {"robot", "holds", "terrain", "plan_stances", "plan_cm"} <= names
    assert "base_link_0" in names and "region_inner" in names and "h0" in names


def test_the_live_view_command_prints_a_loopback_url_and_stops_on_ctrl_c(tmp_path):
    import os
    import signal
    import sys
    import time

    # A suite launched in the background of a non-interactive shell ignores SIGINT, and a child
    # inherits that (Python then installs no KeyboardInterrupt handler): give Ctrl-C back.
    proc = subprocess.Popen([sys.executable, "-m", "experiments.cli", "view", "climber-wall"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        line = proc.stdout.readline()
        assert line.startswith("viewer: http://127.0.0.1:"), line
        url = line.split()[1]
        port = int(url.split(":")[2].split("/")[0])
        import tornado.ioloop
        import tornado.websocket

        async def drop() -> None:
            conn = await tornado.websocket.websocket_connect(f"ws://127.0.0.1:{port}/")
            await conn.read_message()
            conn.close()

        loop = tornado.ioloop.IOLoop(make_current=False)
        for _ in range(3):
            loop.run_sync(drop, timeout=10)
        loop.close()
        assert urllib.request.urlopen(url, timeout=5).status == 200
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=20)
        assert proc.returncode == 0
    finally:
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGKILL)
    time.sleep(0.5)
    with socket.socket() as s:
        assert s.connect_ex(("127.0.0.1", port)) != 0  # nothing left listening


def test_the_light_option_makes_mesh_robot_pages_much_smaller(tmp_path):
    sc = load_scenario("talos-wall-lean")
    q, _ = find_start_configuration(sc)
    sizes = {}
    for light in (False, True):
        viewer = Viewer(sc, light=light)
        viewer.show(q, sc.start_stance)
        sizes[light] = viewer.save_html(tmp_path / f"talos_{light}.html").stat().st_size
    assert sizes[True] < 0.2 * sizes[False]
    assert sizes[True] < 2_000_000
