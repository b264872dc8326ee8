"""A real browser: ``btac view --web-port`` on a live realtime graph, in headless Chromium.

Chromium (Debian's package; ``tools/setup.sh`` installs it as root) is driven through
Playwright with the system browser. The page must load without a JavaScript exception, and
within 90 s the 3D view must show the robot (not one flat colour, not the loading screen).
"""
import pathlib
import re
import shutil
import sys
import time

import pytest

from btac_ros.view.session import free_port
from ros_helpers import child_env, Children, fresh_domain, node_argv

pytest.importorskip('rerun', reason="pip install '.[view]'")
pytestmark = pytest.mark.timeout(240)
ROOT = pathlib.Path(__file__).resolve().parents[1]
SHOTS = ROOT / 'runs' / 'test-logs' / 'live_view'
CHROMIUM_ARGS = ['--no-sandbox', '--enable-unsafe-swiftshader', '--use-angle=swiftshader']
VIEW_3D = (10, 70, 630, 270)  # the default layout's robot view at 1280 x 800 (left, top)


def chromium():
    path = shutil.which('chromium') or shutil.which('chromium-browser')
    if path is None:
        pytest.fail('Chromium is missing: sudo apt-get install chromium (tools/setup.sh does '
                    'it when run as root)', pytrace=False)
    return path


def colours(png, box):
    from PIL import Image
    with Image.open(png) as image:
        return len(image.convert('RGB').crop(box).getcolors(maxcolors=1 << 24))


def test_the_web_viewer_shows_the_robot_learning(tmp_path):
    from playwright.sync_api import sync_playwright
    browser_path = chromium()
    kids = Children(child_env(fresh_domain(), tmp_path), tmp_path)
    port = free_port()
    try:
        kids.start('simulator', node_argv('simulator_node', robot='a', mode='realtime'))
        kids.start('learner', node_argv('learner_node', mode='realtime'))
        kids.start('view', [sys.executable, '-m', 'btac_ros.cli', 'view', '--robot', 'a',
                            '--web-port', str(port)])
        deadline = time.monotonic() + 60
        url = None
        while url is None and time.monotonic() < deadline:
            found = re.search(r'live view: (http://127\.0\.0\.1:\d+/\S+)', kids.log('view'))
            url = found.group(1) if found else time.sleep(0.2)
        assert url and url.startswith(f'http://127.0.0.1:{port}/'), kids.log('view')
        errors, shot = [], tmp_path / 'live_view.png'
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=browser_path, headless=True,
                                        args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={'width': 1280, 'height': 800})
            page.on('pageerror', lambda exc: errors.append(str(exc)))
            page.goto(url)
            seen = 0
            end = time.monotonic() + 90
            while time.monotonic() < end:
                time.sleep(3)
                page.screenshot(path=str(shot))
                seen = colours(shot, VIEW_3D)
                if seen > 200:
                    break
            time.sleep(3)  # the plots fill in
            page.screenshot(path=str(shot))
            browser.close()
        SHOTS.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(shot, SHOTS / shot.name)
        assert errors == [], errors
        assert seen > 200, f'the 3D view shows {seen} colours: still loading? {SHOTS}'
    finally:
        kids.close()
