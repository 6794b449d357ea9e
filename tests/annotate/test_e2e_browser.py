"""The annotator in real headless Chromium on an example: reject, add by picking two faces, mark threaded, save.

Needs ``playwright`` (PyPI) and Debian's ``chromium`` at /usr/bin/chromium; skips otherwise.
The screenshot is kept under ``test-artifacts/``.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from glare import examples
from glare.annotate import AnnotationSession, AnnotatorApp
from glare.io import write_relations
from glare.model import Relation, SurfaceType

from .helpers import face_where, serving, tilted_case

sync_api = pytest.importorskip("playwright.sync_api", reason="the browser test needs playwright: pip install playwright==1.65.2")

CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run", "--enable-unsafe-swiftshader"]
ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts"

pytestmark = [
    pytest.mark.e2e,
    pytest.mark.skipif(not CHROMIUM.exists(), reason="the browser test needs Debian's chromium: apt-get install -y chromium"),
]


def _wait_state(page, condition: str) -> None:
    page.wait_for_function(f"(() => {{ const s = window.glare.app.state; return {condition}; }})()", timeout=15_000)


def _pick(page, part: str, face: int) -> None:
    page.click(f'[data-part="{part}"] .isolate')
    point = page.evaluate(f"window.glare.viewFace({json.dumps(part)}, {face})")
    page.mouse.click(point["x"], point["y"])


@pytest.fixture
def bolted_plate(tmp_path):
    """The bolted_plate example with its true relations, less the plate-base contact (missed),
    plus a wrong learned relation, one right relation marked learned, and screw#4 not yet threaded."""
    assembly = examples.load("bolted_plate")
    truth = examples.truth("bolted_plate")
    # One right relation as a network would give it: learned, unsure.
    kept = [replace(r, source="learned", confidence=0.55) if r.type == "screwed" and "screw#4" in r.parts else r
            for r in truth if set(r.parts) != {"plate", "base"}]
    wrong = Relation("congruent", ("screw", "screw#2"), (0, -20, 30), (1, 0, 0), confidence=0.27, source="learned")
    model = replace(truth, relations=tuple(kept + [wrong]), threaded=truth.threaded - {"screw#4"})
    return assembly, write_relations(model, tmp_path / "bolted_plate.relations.json")


def _open(pw, url, errors):
    browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
    # bypass_csp: the page's policy forbids eval, which Playwright's wait_for_function uses.
    page = browser.new_page(viewport={"width": 1280, "height": 800}, bypass_csp=True)
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.on("console", lambda msg: errors.append(msg.text) if msg.type == "error" else None)
    page.goto(url)
    page.wait_for_function("window.glare.ready === true", timeout=30_000)
    return browser, page


def test_review_pick_thread_and_save_in_chromium(tmp_path, bolted_plate):
    assembly, relations_file = bolted_plate
    session = AnnotationSession.open(assembly, relations_file)
    wrong_id = session.state()["relations"][-1]["id"]
    count = len(session.state()["relations"])
    errors: list[str] = []
    with serving(AnnotatorApp(session, tmp_path)) as url, sync_api.sync_playwright() as pw:
        browser, page = _open(pw, url, errors)
        try:
            # The learned, low-confidence relation is flagged for checking.
            assert page.locator(f'[data-rel="{wrong_id}"] .badge').inner_text().startswith("check")

            page.click(f'[data-rel="{wrong_id}"] .reject')
            _wait_state(page, f"s.relations.find(r => r.id === '{wrong_id}').status === 'rejected'")

            # Review mode goes through the learned relations by confidence; A accepts.
            page.click("#review")
            assert "1 of 2 reviewed" in page.inner_text("#review-count")
            assert "screwed · screw#4 – base" in page.inner_text("#reviewbox")
            page.keyboard.press("a")
            _wait_state(page, "s.relations.filter(r => r.original_source === 'learned' && r.status === 'confirmed').length === 1")
            page.wait_for_function("document.getElementById('review-count').textContent.includes('2 of 2 reviewed')")
            page.keyboard.press("Escape")

            # Add the missed plate-base contact by picking the two touching faces.
            plate, base = assembly.part("plate"), assembly.part("base")
            page.click("#add-relation")
            _pick(page, "plate", face_where(plate, SurfaceType.PLANE, (0, 0, -1)))
            _pick(page, "base", face_where(base, SurfaceType.PLANE, (0, 0, 1), near=(0, 0, 20)))
            page.wait_for_selector("#proposal-add", timeout=10_000)
            assert "congruent between plate and base" in page.inner_text("#proposal")
            page.click("#proposal-add")
            _wait_state(page, f"s.relations.length === {count + 1}")

            page.click('[data-part="screw#4"] .threaded')
            _wait_state(page, "s.threaded.includes('screw#4')")

            page.click("#show-all")
            page.fill("#explode", "40")
            page.dispatch_event("#explode", "input")
            page.click("#fit")
            page.click("#save")
            _wait_state(page, "!s.dirty")
            ARTIFACTS.mkdir(exist_ok=True)
            page.screenshot(path=str(ARTIFACTS / "annotator-e2e.png"))
        finally:
            browser.close()

    saved = json.loads(relations_file.read_text())
    assert saved["format"] == "glare.relations/1"
    assert set(saved["threaded"]) == {"screw", "screw#2", "screw#3", "screw#4"}
    pairs = [tuple(r["parts"]) for r in saved["relations"]]
    assert ("screw", "screw#2") not in pairs  # the rejected one is gone
    accepted = next(r for r in saved["relations"] if r["type"] == "screwed" and "screw#4" in r["parts"])
    assert accepted["source"] == "user" and accepted["confidence"] == 1.0
    added = saved["relations"][-1]
    assert added["type"] == "congruent" and added["parts"] == ["plate", "base"] and added["source"] == "user"
    # Congruent directions point from b into a: from the base up into the plate.
    assert added["direction"] == pytest.approx([0, 0, 1], abs=1e-6)
    assert added["region"]["area"] == pytest.approx(min(f.area for f in (plate.face(4), base.face(2))), rel=0.05)
    assert not errors, errors
    assert (ARTIFACTS / "annotator-e2e.png").stat().st_size > 10_000


def test_fix_a_relation_and_replan_in_chromium(tmp_path):
    pytest.importorskip("glare.planning", reason="re-planning needs the planner (glare.planning)")
    from glare.planning import plan

    assembly, _, broken = tilted_case()
    relations_file = write_relations(broken, tmp_path / "tilted.relations.json")
    session = AnnotationSession.open(assembly, relations_file, plan=plan(assembly, broken, fallback=False))
    errors: list[str] = []
    with serving(AnnotatorApp(session, tmp_path, {"fallback": False})) as url, sync_api.sync_playwright() as pw:
        browser, page = _open(pw, url, errors)
        try:
            assert page.inner_text("#failure-title").startswith("Planning failed")
            assert page.locator("#failure .unremoved").count() == 2
            assert "plate" in page.inner_text('[data-unremoved="peg"]')
            # The concentric relation with the wrong axis goes; the person picks the peg's wall and the bore.
            page.click('[data-rel="r1"] .reject')
            _wait_state(page, "s.relations.find(r => r.id === 'r1').status === 'rejected'")
            page.click("#add-relation")
            _pick(page, "peg", face_where(assembly.part("peg"), SurfaceType.CYLINDER))
            _pick(page, "plate", face_where(assembly.part("plate"), SurfaceType.CYLINDER))
            page.wait_for_selector("#proposal-add", timeout=10_000)
            assert "concentric between peg and plate" in page.inner_text("#proposal")
            page.click("#proposal-add")
            _wait_state(page, "s.relations.length === 3")
            page.click("#replan")
            page.wait_for_selector("#replan-verdict", timeout=60_000)
            verdict = page.locator("#replan-verdict")
            assert verdict.get_attribute("data-success") == "true" and verdict.get_attribute("data-valid") == "true"
            assert page.locator("#failure .unremoved").count() == 0
            assert page.inner_text("#failure-title").startswith("Plan valid")
            page.click("#show-all")
            page.click("#fit")
            page.screenshot(path=str(ARTIFACTS / "annotator-replan.png"))
        finally:
            browser.close()
    assert not errors, errors
