"""The annotator in real headless Chromium: review, pick, thread and save on an example; re-plan;
a stale tab of another annotator refused; the validator's reason in the headline; a duplicate
relation warned of; the step-through.

Needs ``playwright`` (PyPI) and Debian's ``chromium`` at /usr/bin/chromium; skips otherwise.
The screenshot is kept under ``test-artifacts/``.
"""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from playwright import sync_api

import glare
from glare import examples
from glare.annotate import AnnotationSession, AnnotatorApp
from glare.io import write_relations
from glare.model import Plan, Relation, Step, SurfaceType

from .helpers import face_where, serving, tilted_case


CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run", "--enable-unsafe-swiftshader"]
ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts"

pytestmark = [
    pytest.mark.e2e,
    pytest.mark.skipif(not CHROMIUM.exists(), reason="the browser test needs Debian's chromium: apt-get install -y chromium"),
]


def _wait_state(page, condition: str) -> None:
    page.wait_for_function(f"(() => {{ const s = window.glare.app.state; return {condition}; }})()", timeout=30_000)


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

            # Review mode lists the learned relations first, by confidence; A accepts.
            page.click("#review")
            assert f"1 of {count} reviewed" in page.inner_text("#review-count")
            assert "screwed · screw#4 – base" in page.inner_text("#reviewbox")
            page.keyboard.press("a")
            _wait_state(page, "s.relations.filter(r => r.original_source === 'learned' && r.status === 'confirmed').length === 1")
            page.wait_for_function(f"document.getElementById('review-count').textContent.includes('2 of {count} reviewed')")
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
    rejected = [tuple(r["parts"]) for r in saved["relations"] if r.get("status") == "rejected"]
    assert rejected == [("screw", "screw#2")]  # kept, marked, so re-extraction does not bring it back
    saved["relations"] = [r for r in saved["relations"] if r.get("status") != "rejected"]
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
    from glare.planning import plan

    assembly, _, broken = tilted_case()
    relations_file = write_relations(broken, tmp_path / "tilted.relations.json")
    session = AnnotationSession.open(assembly, relations_file, plan=plan(assembly, broken, fallback=False))
    errors: list[str] = []
    with serving(AnnotatorApp(session, tmp_path, strict=True)) as url, sync_api.sync_playwright() as pw:
        browser, page = _open(pw, url, errors)
        try:
            assert page.inner_text("#failure-title").startswith("Planning failed")
            assert page.locator("#failure .unremoved").count() == 2
            assert "plate" in page.inner_text('[data-unremoved="peg"]')
            # The concentric relation with the wrong axis goes; the person picks the peg's wall and the bore.
            page.click('[data-label="r1"] .reject')
            _wait_state(page, "s.relations.find(r => r.label === 'r1').status === 'rejected'")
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


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


# The glare under test, also in the annotator's own process (not another one installed).
_SRC = Path(glare.__file__).resolve().parents[1]


def _annotator(cwd, example: str, relations: Path, port: int) -> subprocess.Popen:
    """``glare annotate`` in its own process, as a person runs it; returns once it serves."""
    cmd = [sys.executable, "-c", "import sys; from glare.cli import main; sys.exit(main())",
           "annotate", f"example:{example}", "--relations", str(relations), "--port", str(port)]
    proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env={"COLUMNS": "200", "PATH": "/usr/bin:/bin", "PYTHONPATH": str(_SRC)})
    lines = []
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        lines.append(line)
        if not line or f"127.0.0.1:{port}/" in line:
            break
    assert f"127.0.0.1:{port}/" in lines[-1], "".join(lines)
    return proc


def _stop(proc: subprocess.Popen) -> None:
    proc.send_signal(signal.SIGTERM)
    try:
        proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_a_tab_of_another_assembly_on_the_same_port_is_refused_and_the_file_kept(tmp_path):
    """Issue 15, item 1: a tab of shaft_bearings, left open while bolted_plate's annotator
    starts on the port, must not edit bolted_plate's file."""
    port = _free_port()
    shaft_file = write_relations(examples.truth("shaft_bearings"), tmp_path / "shaft_bearings.relations.json")
    plate_file = write_relations(examples.truth("bolted_plate"), tmp_path / "bolted_plate.relations.json")
    plate_before = plate_file.read_bytes()
    errors: list[str] = []
    first = _annotator(tmp_path, "shaft_bearings", shaft_file, port)
    second = None
    try:
        with sync_api.sync_playwright() as pw:
            browser, page = _open(pw, f"http://127.0.0.1:{port}/", errors)
            try:
                rows = page.locator("#relations .rel")
                assert rows.count() >= 1 and "bearing" in page.inner_text("#relations")
                _stop(first)
                second = _annotator(tmp_path, "bolted_plate", plate_file, port)
                rows.first.locator(".reject").click()  # the old tab rejects "housing – bearing"
                page.wait_for_selector('#banner[data-kind="session"]', timeout=15_000)
                banner = page.inner_text("#banner")
                assert "earlier annotator session" in banner and str(plate_file) in banner, banner
                assert page.locator('#banner button', has_text="Reload").count() == 1
            finally:
                browser.close()
        assert plate_file.read_bytes() == plate_before
        journal = (tmp_path / "bolted_plate.relations.json.journal").read_text().splitlines()
        assert len(journal) == 1, journal  # the header only: no edit reached bolted_plate
    finally:
        for proc in (first, second):
            if proc is not None and proc.poll() is None:
                _stop(proc)
    # The page logs the refused request (409) to the console; anything else is a bug.
    assert all("409" in e for e in errors), errors


def _peg_plate_plan(assembly, relations):
    from glare.planning import plan as make_plan

    plan = make_plan(assembly, relations)
    assert plan.success, plan.unremoved
    return plan


def test_the_headline_gives_the_validators_reason_for_a_refuted_plan(tmp_path, assembly, relations_file, monkeypatch):
    from types import SimpleNamespace

    import glare.pipeline
    from glare.verify import validate

    # A planner that claims success by lifting the plate through the block resting on it.
    up = (0.0, 0.0, 1.0)
    bad = Plan("peg_plate", "", tuple(assembly.names), True, (
        Step(0, "plate", 0, "free", up, 60.0), Step(1, "block", 0, "free", up, 30.0), Step(2, "peg", 0, "free", up, 40.0)))
    monkeypatch.setattr(glare.pipeline, "run",
                        lambda a, options, **arguments: SimpleNamespace(plan=bad, validation=validate(a, bad)))
    errors: list[str] = []
    with serving(AnnotatorApp(AnnotationSession.open(assembly, relations_file), tmp_path)) as url, \
            sync_api.sync_playwright() as pw:
        browser, page = _open(pw, url, errors)
        try:
            page.click("#replan")
            page.wait_for_selector("#replan-verdict", timeout=60_000)
            title = page.inner_text("#failure-title")
            assert title.startswith("Plan NOT valid") and "succeeded" not in title.lower()
            reasons = page.inner_text("#headline-reasons")
            assert "step 0: plate: collision" in reasons and "block" in reasons, reasons
            assert page.locator("#replan-verdict").get_attribute("data-valid") == "false"
        finally:
            browser.close()
    assert not errors, errors


def test_picking_faces_already_related_warns_of_the_duplicate(tmp_path, assembly, relations_file):
    errors: list[str] = []
    with serving(AnnotatorApp(AnnotationSession.open(assembly, relations_file), tmp_path)) as url, \
            sync_api.sync_playwright() as pw:
        browser, page = _open(pw, url, errors)
        try:
            page.click("#add-relation")
            _pick(page, "peg", face_where(assembly.part("peg"), SurfaceType.CYLINDER))
            _pick(page, "plate", face_where(assembly.part("plate"), SurfaceType.CYLINDER))
            page.wait_for_selector("#proposal-add", timeout=10_000)
            warning = page.locator('#proposal .warning[data-clash="duplicate"]')
            assert warning.count() == 1 and "duplicate of r1" in warning.inner_text()
            page.click("#proposal-add")  # added anyway: both are flagged in the list
            _wait_state(page, "s.relations.length === 4")
            assert "duplicate of r1" in page.inner_text('[data-label="r3"] .clash')
            assert "duplicate of r3" in page.inner_text('[data-label="r1"] .clash')
        finally:
            browser.close()
    assert not errors, errors


def test_the_step_through_moves_each_part_out_along_its_direction(tmp_path, assembly, relations_file):
    from glare.io import read_relations

    plan = _peg_plate_plan(assembly, read_relations(relations_file, assembly))
    first = plan.steps[0]
    session = AnnotationSession.open(assembly, relations_file, plan=plan)
    errors: list[str] = []
    with serving(AnnotatorApp(session, tmp_path)) as url, sync_api.sync_playwright() as pw:
        browser, page = _open(pw, url, errors)
        try:
            assert page.locator("#plan th").all_inner_texts()[:3] == ["#", "part", "direction"]
            position = f"window.glare.app.parts.get({json.dumps(first.part)}).mesh.position.toArray()"
            assert page.evaluate(position) == [0, 0, 0]
            page.fill("#step", "1")
            page.dispatch_event("#step", "input")
            page.wait_for_function("window.glare.app.step.anim === null && window.glare.app.step.pos === 1", timeout=10_000)
            moved = np.array(page.evaluate(position))
            # Out along the plan's direction, past its travel.
            assert float(moved @ np.array(first.direction)) > first.distance
            assert np.linalg.norm(moved - (moved @ np.array(first.direction)) * np.array(first.direction)) < 1e-3
            others = [s.part for s in plan.steps[1:]]
            for name in others:
                assert page.evaluate(f"window.glare.app.parts.get({json.dumps(name)}).mesh.position.length()") == 0
            assert f"step 1 of {len(plan.steps)}: {first.part} leaves along" in page.inner_text("#step-label")
            assert "current" in page.get_attribute('#plan tr[data-step="0"]', "class")
            # Play takes the rest apart; back to 0 puts everything in place again.
            page.click("#play")
            page.wait_for_function(f"window.glare.app.step.pos === {len(plan.steps)}", timeout=15_000)
            for name in others:
                assert page.evaluate(f"window.glare.app.parts.get({json.dumps(name)}).mesh.position.length()") > 0
            page.fill("#step", "0")
            page.dispatch_event("#step", "input")
            page.wait_for_function("window.glare.app.step.pos === 0", timeout=10_000)
            assert page.evaluate(position) == [0, 0, 0]
            # Labels name every part; the one under the cursor is outlined.
            assert sorted(page.locator("#labels-layer .label3d").all_inner_texts()) == sorted(assembly.names)
            point = page.evaluate("window.glare.viewFace('block', 0)")
            page.mouse.move(point["x"], point["y"])
            page.wait_for_function("window.glare.app.hover && window.glare.app.hover.part === 'block'", timeout=5_000)
            assert page.evaluate("window.glare.app.parts.get('block').outline.visible")
            # Fit view closes in on what is isolated: all of it in view, below the toolbar, filling it.
            page.click('[data-part="peg"] .isolate')
            page.click("#fit")
            _assert_framed(page, "peg", fill=0.5)
        finally:
            browser.close()
    assert not errors, errors


def _assert_framed(page, name: str, fill: float = 0.0) -> None:
    """All of part `name` lies in the view, below the toolbar; with `fill`, it spans at least
    that share of the view's height or width."""
    seen = page.evaluate(f"window.glare.screenBox({json.dumps(name)})")
    x0, y0, x1, y1 = seen["box"]
    assert x0 >= 0 and x1 <= seen["width"] and y1 <= seen["height"], seen
    assert y0 >= seen["toolbarBottom"], seen
    assert max((y1 - y0) / seen["height"], (x1 - x0) / seen["width"]) >= fill, seen


def test_a_file_changed_on_disk_offers_keep_mine_with_a_backup(tmp_path, assembly, relations_file):
    errors: list[str] = []
    with serving(AnnotatorApp(AnnotationSession.open(assembly, relations_file), tmp_path)) as url, \
            sync_api.sync_playwright() as pw:
        browser, page = _open(pw, url, errors)
        try:
            assert page.inner_text("#savestate") == "saved · v0"
            page.click('[data-label="r2"] .reject')
            _wait_state(page, "s.version === 1")
            theirs = relations_file.read_text().replace('"threaded": []', '"threaded": ["block"]')
            relations_file.write_text(theirs)  # another program saves meanwhile
            page.click("#save")
            page.wait_for_selector('#banner[data-kind="conflict"]', timeout=10_000)
            assert "changed on disk" in page.inner_text("#banner")
            page.click("#keep-mine")
            _wait_state(page, "!s.dirty && !s.disk_changed")
            assert page.locator("#banner").is_hidden()
            assert "the version it replaced is in peg_plate.relations.json.bak" in page.inner_text("#messages")
        finally:
            browser.close()
    assert (tmp_path / "peg_plate.relations.json.bak").read_text() == theirs
    assert [r.get("status") for r in json.loads(relations_file.read_text())["relations"]] == [None, None, "rejected"]
    assert all("409" in e for e in errors), errors


def test_reject_save_confirm_restart_brings_back_exactly_what_was_done(tmp_path):
    """Issue 24: after a restart the journal's confirmation landed on another relation, and a
    save with no edit pushed the previous version out of the .bak."""
    port = _free_port()
    plate_file = write_relations(examples.truth("bolted_plate"), tmp_path / "bolted_plate.relations.json")
    backup = tmp_path / "bolted_plate.relations.json.bak"
    errors: list[str] = []
    proc = _annotator(tmp_path, "bolted_plate", plate_file, port)
    try:
        with sync_api.sync_playwright() as pw:
            browser, page = _open(pw, f"http://127.0.0.1:{port}/", errors)
            try:
                page.click('[data-label="r1"] .reject')
                _wait_state(page, "s.relations.find(r => r.label === 'r1').status === 'rejected'")
                page.click("#save")
                _wait_state(page, "!s.dirty")
                after_save = (plate_file.read_bytes(), backup.read_bytes())
                # Ctrl+S twice with no edit: nothing is written, the .bak keeps the version before.
                for n in (2, 3):
                    page.keyboard.press("Control+s")
                    page.wait_for_function(f"window.glare.app.saves === {n}", timeout=15_000)
                assert "Nothing to save" in page.inner_text("#messages")
                assert (plate_file.read_bytes(), backup.read_bytes()) == after_save
                page.click('[data-label="r3"] .confirm')
                _wait_state(page, "s.relations.find(r => r.label === 'r3').status === 'confirmed' && s.dirty")
                before = page.evaluate("window.glare.app.state.relations.map(r => [r.id, r.type, r.status])")
            finally:
                browser.close()
            _stop(proc)
            proc = _annotator(tmp_path, "bolted_plate", plate_file, port)
            browser, page = _open(pw, f"http://127.0.0.1:{port}/", errors)
            try:
                after = page.evaluate("window.glare.app.state.relations.map(r => [r.id, r.type, r.status])")
                assert sorted(after) == sorted(before)  # the confirmed one confirmed, nothing else changed
                assert "restored 1 unsaved edit" in page.inner_text("#notes")
                assert "could not be applied" not in page.inner_text("#notes")
            finally:
                browser.close()
    finally:
        if proc.poll() is None:
            _stop(proc)
    assert [status for _, _, status in after].count("confirmed") == 1
    assert [status for _, _, status in after].count("rejected") == 1
    assert not errors, errors


def test_a_loaded_plan_that_collides_is_red_with_the_checkers_reason(tmp_path):
    """A plan file that claims success but drives a screw down into the base: checked when the
    page opens, red before any re-plan."""
    from glare.planning import plan as make_plan

    assembly, truth = examples.load("bolted_plate"), examples.truth("bolted_plate")
    good = make_plan(assembly, truth)
    down = (0.0, 0.0, -1.0)
    steps = tuple(replace(s, direction=down, primitives=()) if s.part == "screw" else s for s in good.steps)
    bad = replace(good, steps=steps)
    relations_file = write_relations(truth, tmp_path / "bolted_plate.relations.json")
    errors: list[str] = []
    app = AnnotatorApp(AnnotationSession.open(assembly, relations_file, plan=bad), tmp_path)
    with serving(app) as url, sync_api.sync_playwright() as pw:
        browser, page = _open(pw, url, errors)
        try:
            title = page.locator("#failure-title")
            assert title.get_attribute("data-colour") == "red", title.inner_text()
            assert title.inner_text().startswith("Plan NOT valid")
            reasons = page.inner_text("#headline-reasons")
            assert "screw" in reasons and "collision" in reasons and "base" in reasons, reasons
            assert page.locator("#replan-verdict").count() == 0  # no re-plan was needed for this
            assert "accept" not in (title.inner_text() + reasons).lower()
        finally:
            browser.close()
    assert not errors, errors


def test_the_step_through_camera_follows_the_parts_and_hides_what_is_gone(tmp_path):
    from glare.planning import plan as make_plan

    assembly, truth = examples.load("bolted_plate"), examples.truth("bolted_plate")
    plan = make_plan(assembly, truth)
    relations_file = write_relations(truth, tmp_path / "bolted_plate.relations.json")
    errors: list[str] = []
    app = AnnotatorApp(AnnotationSession.open(assembly, relations_file, plan=plan), tmp_path)
    with serving(app) as url, sync_api.sync_playwright() as pw:
        browser, page = _open(pw, url, errors)
        try:
            page.check("#labels")
            for k in (2, len(plan.steps) - 2):
                page.fill("#step", str(k))
                page.dispatch_event("#step", "input")
                page.wait_for_function(f"window.glare.app.step.anim === null && window.glare.app.step.pos === {k}"
                                       " && !window.glare.app.camera.moving", timeout=20_000)
                moving = plan.steps[k - 1].part
                _assert_framed(page, moving)  # the part of this step, out along its way, still in view
                for name in (s.part for s in plan.steps[k:]):
                    _assert_framed(page, name)  # and what is left in place
                # Relations of parts that have left are not drawn where they were.
                gone = {s.part for s in plan.steps[:k]}
                drawn = set(page.evaluate("window.glare.drawnRelations()"))
                state = page.evaluate("window.glare.app.state.relations")
                assert drawn and all(not gone & set(r["parts"]) for r in state if r["id"] in drawn)
                assert any(gone & set(r["parts"]) for r in state)
                # No label sits under the toolbar.
                bar = page.locator("#toolbar").bounding_box()
                for label in page.locator("#labels-layer .label3d").all():
                    box = label.bounding_box()
                    if box is None or not label.is_visible():
                        continue
                    assert box["y"] >= bar["y"] + bar["height"] or box["y"] + box["height"] <= bar["y"], label.inner_text()
            # Picking a part in the view shows its row in the part list.
            page.evaluate("document.getElementById('side').scrollTop = 0")
            point = page.evaluate("window.glare.viewFace('base', 0)")
            page.mouse.click(point["x"], point["y"])
            page.wait_for_function("window.glare.app.selectedPart !== null", timeout=5_000)
            picked = page.evaluate("window.glare.app.selectedPart")
            row = page.locator(f'#parts [data-part="{picked}"]')
            assert row.is_visible() and row.bounding_box()["y"] < page.viewport_size["height"]
            ARTIFACTS.mkdir(exist_ok=True)
            page.screenshot(path=str(ARTIFACTS / "annotator-step-camera.png"))
        finally:
            browser.close()
    assert not errors, errors


def test_the_step_through_draws_the_hand_at_its_grasp_and_moves_it_with_the_part(tmp_path, assembly, relations_file):
    from glare.cell.tools import default_cell
    from glare.io import read_relations
    from glare.planning import plan as make_plan

    plan = make_plan(assembly, read_relations(relations_file, assembly), cell=default_cell())
    held = [i for i, s in enumerate(plan.steps) if s.grasp is not None]
    assert held, [s.grasp_reason for s in plan.steps]
    k = held[0]
    step = plan.steps[k]
    session = AnnotationSession.open(assembly, relations_file, plan=plan)
    errors: list[str] = []
    visible = "window.glare.app.step.attached.get(%d).filter(o => o.visible).length" % k
    with serving(AnnotatorApp(session, tmp_path)) as url, sync_api.sync_playwright() as pw:
        browser, page = _open(pw, url, errors)
        try:
            assert page.evaluate(f"window.glare.app.step.attached.has({k})")
            assert page.evaluate(visible) == 0  # nothing drawn before the step runs
            page.fill("#step", str(k + 1))
            page.dispatch_event("#step", "input")
            page.wait_for_function(f"window.glare.app.step.anim === null && window.glare.app.step.pos === {k + 1}",
                                   timeout=15_000)
            assert page.evaluate(visible) == 1
            # The hand rides with the part: same offset, and its boxes are the grasp's hand.
            hand = page.evaluate(f"window.glare.app.step.attached.get({k})[0].position.toArray()")
            part = page.evaluate(f"window.glare.app.parts.get({json.dumps(step.part)}).mesh.position.toArray()")
            assert np.allclose(hand, part) and float(np.array(part) @ np.array(step.direction)) > 0
            boxes = page.evaluate(f"window.glare.app.step.attached.get({k})[0].children.length")
            assert boxes == 2 * len(plan.hand(step.grasp.tool).boxes(step.grasp.width))
        finally:
            browser.close()
    assert not errors, errors
