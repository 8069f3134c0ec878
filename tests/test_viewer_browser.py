"""The 3-D replay pages in a real browser: headless Chromium (Debian's ``chromium``, installed by
.ci/run) driven by Playwright. Pages of ``mavpin view`` (iris: meshes), ``mavpin plan
--html`` and ``mavpin simulate --html`` (one trajectory, and a plan with its replay: two in one
scene) must load with every request but the file itself aborted and none made, log no console
error, draw the vehicle (pixel variance, the magenta centre of mass), change while playing, and
move the vehicle to the trajectory's position when the slider moves.

Without Chromium or Playwright these tests FAIL with the command that installs them; they are
never skipped."""
import io
import os
import shutil

import numpy as np
import pytest

from mavpin.trajectory import Trajectory

CHROMIUM = os.environ.get("MAVPIN_CHROMIUM", "/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
VIEWPORT = {"width": 800, "height": 560}


def cli(*args, cwd):
    """A ``mavpin`` command in this process (``mavpin.cli.main``), in ``cwd``, plans interpreted."""
    from mavpin.cli import main

    saved = os.getcwd(), os.environ.get("MAVPIN_OCP_INTERPRETED")
    os.chdir(cwd)
    os.environ["MAVPIN_OCP_INTERPRETED"] = "1"
    try:
        assert main([str(a) for a in args]) == 0, args
    finally:
        os.chdir(saved[0])
        if saved[1] is None:
            os.environ.pop("MAVPIN_OCP_INTERPRETED")
        else:
            os.environ["MAVPIN_OCP_INTERPRETED"] = saved[1]


@pytest.fixture(scope="module")
def browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail("the browser tests need Playwright: pip install -e '.[test]'")
    if not (os.path.isfile(CHROMIUM) and os.access(CHROMIUM, os.X_OK)):
        found = shutil.which("chromium")
        pytest.fail(f"the browser tests need Chromium at {CHROMIUM} (found: {found}); install it with "
                    "'apt-get install -y --no-install-recommends chromium' (as .ci/run does) or set MAVPIN_CHROMIUM")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    """The pages under test, written by the command line: name -> (path, trajectories shown)."""
    d = tmp_path_factory.mktemp("pages")
    cli("view", "iris", "--html", d / "view_iris.html", cwd=d)
    cli("plan", "phantom2", "--to", 1, 0, 0.5, "--yaw", 0, "--duration", 2, "--intervals", 10,
        "--npz", d / "plan.npz", "--html", d / "plan.html", cwd=d)
    cli("simulate", "--plan", d / "plan.npz", "--npz", d / "sim.npz", "--html", d / "simulate.html", cwd=d)
    return d


class Page:
    """A page opened with every request but the file itself aborted (and recorded)."""

    def __init__(self, browser, path):
        self.url = path.resolve().as_uri()
        self.page = browser.new_page(viewport=VIEWPORT)
        self.requests, self.errors = [], []
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on("requestfailed", lambda r: self.requests.append(r.url) if r.url != self.url else None)

        def route(r):
            if r.request.url == self.url:
                r.continue_()
            else:
                self.requests.append(r.request.url)
                r.abort()

        self.page.route("**/*", route)
        self.page.goto(self.url)
        self.page.wait_for_selector("body[data-mavpin-ready]", timeout=60_000)
        self.page.wait_for_timeout(300)

    def shot(self) -> np.ndarray:
        from PIL import Image

        return np.asarray(Image.open(io.BytesIO(self.page.locator("canvas").first.screenshot())).convert("RGB"),
                          dtype=float)

    def frame(self) -> np.ndarray:
        """The canvas as WebGL draws it now (meshcat's ``capture_image``: render, then read the
        drawing buffer), without waiting for the compositor, which is slow while a software-GL
        page animates."""
        import base64

        from PIL import Image

        url = self.js("viewer.capture_image()")
        return np.asarray(Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))).convert("RGB"), dtype=float)

    def js(self, code):
        return self.page.evaluate(code)

    def close(self):
        self.page.close()


def magenta(img: np.ndarray) -> int:
    """Pixels of the centre-of-mass marker (#ff00ff)."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return int(np.sum((r > 200) & (b > 200) & (g < 80)))


def check_loaded(p: Page) -> np.ndarray:
    assert p.requests == [], f"the page requested {p.requests[:5]}"
    assert p.errors == [], p.errors[:5]
    p.js("window.mavpin.pause()")  # a flight page plays on load; a still page is quick to capture
    img = p.shot()
    assert img.std() > 10.0  # not one colour
    assert magenta(img) > 20  # the vehicle is drawn (its centre-of-mass marker)
    return img


@pytest.mark.parametrize("name", ["view_iris"])  # meshes; phantom2's primitives fly below
def test_vehicle_page_loads_offline_and_draws_the_vehicle(browser, pages, name):
    p = Page(browser, pages / f"{name}.html")
    try:
        check_loaded(p)
        assert p.js("window.mavpin.duration") == 0 and p.js("document.getElementById('mv-bar').style.display") == "none"
        assert "thrust arrows" in p.page.inner_text("#mv-legend")
    finally:
        p.close()


@pytest.mark.parametrize("name, flights", [("plan", ["plan.npz"]), ("simulate", ["plan.npz", "sim.npz"])])
def test_flight_page_plays_and_the_slider_moves_the_vehicle(browser, pages, name, flights):
    trajs = [Trajectory.from_npz(pages / f) for f in flights]
    p = Page(browser, pages / f"{name}.html")
    try:
        check_loaded(p)
        assert p.js("window.mavpin.duration") == pytest.approx(max(t.t[-1] for t in trajs), abs=1e-9)
        legend = p.page.inner_text("#mv-legend")
        assert all(lab in legend for lab in (["plan"] if name == "plan" else ["plan", "simulation"]))
        # playing: two screenshots at different times differ
        p.page.select_option("#mv-speed", "0.1")  # the menu sets the replay speed ...
        assert p.js("document.getElementById('mv-speed').value") == "0.1"
        p.js("window.mavpin.setSpeed(0.05)")  # ... slower still: a 2 s flight plays for 40 s
        mid = 0.4 * trajs[0].t[-1]  # from mid-flight, where the vehicle is fast
        p.js(f"window.mavpin.seek({mid}); window.mavpin.play()")
        p.page.wait_for_function(f"window.mavpin.time() > {mid + 0.01}")
        a, ta = p.frame(), p.js("window.mavpin.time()")
        p.page.wait_for_function(f"window.mavpin.time() > {ta + 0.1}", timeout=60_000)
        b, tb = p.frame(), p.js("window.mavpin.time()")
        assert p.js("window.mavpin.playing()") and ta < tb < trajs[0].t[-1], (ta, tb)
        assert np.abs(a - b).mean() > 0.05 and np.sum(np.abs(a - b).max(axis=-1) > 30) > 50
        # the slider: pause, move it to the start and to 80 % of the flight
        p.js("window.mavpin.seek(0); window.mavpin.play()")
        p.page.click("#mv-play")  # the button pauses
        assert not p.js("window.mavpin.playing()") and p.page.inner_text("#mv-play") == "play"
        for frac in (0.0, 0.8):
            tq = frac * trajs[0].t[-1]
            p.page.locator("#mv-slider").fill(f"{tq:.6f}")
            assert p.js("window.mavpin.time()") == pytest.approx(tq, abs=1e-6)
            got = np.array(p.js("window.mavpin.bodyPositions()"))
            want = np.array([t.sample(min(tq, t.t[-1])).q[:3] for t in trajs])
            np.testing.assert_allclose(got, want, atol=2e-3)  # three.js interpolates float32 keys
            if frac == 0.0:
                start = p.shot()
        end = p.shot()
        assert np.sum(np.abs(start - end).max(axis=-1) > 30) > 50  # the picture changed too
        assert p.requests == [] and p.errors == []
    finally:
        p.close()
