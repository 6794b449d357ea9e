"""How long the annotator page takes to load an assembly in headless Chromium.

    python bench/annotate_load.py ../shared/data/freecad-aplan/008_toy_truck/asm_cement_mixer_truck.stp \
        --repeat 5 --screenshot shot.png --json bench-annotate.json

The README's picture (the KlickSwipe dock at step 14 of its plan, labels on):

    glare plan ../shared/data/real/klickswipe_dock -o dock.plan.json
    python bench/annotate_load.py ../shared/data/real/klickswipe_dock --plan dock.plan.json \
        --repeat 1 --explode 0 --step 14 --labels --screenshot docs/annotator.png

Stages: reading the assembly, extracting relations (when no --relations), packing the scene,
and in the browser, in seconds from navigation start (``window.glare.timing``): the page's
script running (three.js parsed), the scene and state fetched, the meshes built, and the
first frame drawn; plus the wall time from ``page.goto`` to ready as Playwright sees it.
Each repeat opens a fresh browser page (a cold load, nothing cached).
Needs playwright and Debian's chromium (/usr/bin/chromium).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path
from _provenance import git_commit as _git_commit, cpu as _cpu

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run", "--enable-unsafe-swiftshader"]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("path", help="assembly (STEP, mesh folder, or example:NAME)")
    parser.add_argument("--relations", type=Path, help="glare.relations/1 file (default: extract)")
    parser.add_argument("--plan", type=Path, help="glare.plan file whose failure report the page shows")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--explode", type=int, default=25, help="exploded-view slider for the screenshot, 0..100")
    parser.add_argument("--screenshot", type=Path, help="save a screenshot of the loaded page here")
    parser.add_argument("--step", type=int, help="with --plan: step the screenshot's disassembly to this step")
    parser.add_argument("--labels", action="store_true", help="part labels on in the screenshot")
    parser.add_argument("--json", type=Path, help="write the results here")
    parser.add_argument("--chromium", default="/usr/bin/chromium")
    args = parser.parse_args(argv)

    from playwright.sync_api import sync_playwright

    from glare.annotate import AnnotationSession, AnnotatorApp, make_server
    from glare.cli.annotate import _load
    from glare.io import read_plan, write_relations

    stages: dict[str, float] = {}
    t0 = time.perf_counter()
    assembly = _load(args.path)
    stages["load_assembly_s"] = time.perf_counter() - t0
    work = Path(tempfile.mkdtemp(prefix="glare-bench-annotate-"))
    relations = args.relations
    if relations is None:
        from glare.relations import extract_relations

        t0 = time.perf_counter()
        model = extract_relations(assembly)
        stages["extract_relations_s"] = time.perf_counter() - t0
        relations = write_relations(model, work / "relations.json")
    t0 = time.perf_counter()
    plan = read_plan(args.plan, assembly) if args.plan else None
    session = AnnotationSession.open(assembly, relations, plan=plan)
    app = AnnotatorApp(session, work)
    stages["session_and_scene_s"] = time.perf_counter() - t0
    server = make_server(app, 0)
    threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True).start()
    url = "http://%s:%d/" % server.server_address[:2]

    runs = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=args.chromium, args=ARGS)
        for i in range(args.repeat):
            page = browser.new_page(viewport={"width": 1400, "height": 850}, bypass_csp=True)
            start = time.perf_counter()
            page.goto(url)
            page.wait_for_function("window.glare.ready === true", timeout=120_000)
            wall = time.perf_counter() - start
            timing = page.evaluate("window.glare.timing")
            runs.append({"wall_s": wall, **{k.replace("_ms", "_s"): v / 1000.0 for k, v in timing.items()}})
            if args.screenshot and i == args.repeat - 1:
                page.fill("#explode", str(args.explode))
                page.dispatch_event("#explode", "input")
                if args.labels:
                    page.check("#labels")
                if args.step is not None:
                    page.fill("#step", str(args.step))
                    page.dispatch_event("#step", "input")
                    page.wait_for_function(f"window.glare.app.step.pos === {int(args.step)}", timeout=30_000)
                page.click("#fit")
                page.wait_for_timeout(300)
                args.screenshot.parent.mkdir(parents=True, exist_ok=True)
                page.screenshot(path=str(args.screenshot))
            page.close()
        browser.close()
    server.shutdown()

    keys = ["wall_s", "script_s", "fetched_s", "built_s", "first_frame_s"]
    print(f"{assembly.name}: {len(assembly)} parts, {sum(len(p.triangles) for p in assembly)} triangles, "
          f"{len(session.model())} relations, scene {len(app.scene_blob) / 1e6:.2f} MB"
          + (f", plan {'ok' if plan.success else 'failed'}" if plan else ""))
    for k, v in stages.items():
        print(f"  {k:24s} {v:8.3f} s")
    print(f"  {'page (median of %d)' % len(runs):24s} " + "  ".join(
        f"{k.removesuffix('_s')}={statistics.median(r[k] for r in runs):.3f}s" for k in keys))
    result = {
        "command": " ".join([sys.executable, *sys.argv]), "commit": _git_commit(), "cpu": _cpu(),
        "assembly": assembly.name, "parts": len(assembly), "triangles": int(sum(len(p.triangles) for p in assembly)),
        "relations": len(session.model()), "plan": str(args.plan) if args.plan else None, "scene_bytes": len(app.scene_blob), "stages": stages, "runs": runs,
        "median": {k: statistics.median(r[k] for r in runs) for k in keys},
    }
    if args.json:
        args.json.write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
