"""Issue 14: what each lever of the learned relation extraction moved, commit by commit.

    python bench/learned_levers.py --results     # 10 generated assemblies + the real CAD, class none
    python bench/learned_levers.py --quick       # 2 generated + 1 real assembly, a smoke run
    python bench/learned_levers.py --commits 5610e6b,HEAD --json out.json
    python bench/learned_levers.py --clean       # remove the worktrees this script made

The learned extraction (:func:`glare.learning.extract_learned_relations`) gained its
levers one commit at a time on top of the same network weights. Each row is one commit:
its code runs in a git worktree of that commit (``git worktree add --detach``, under
``bench/.levers/`` when git ignores that folder, else under the temporary folder), in a
subprocess of the same Python with ``PYTHONPATH=<worktree>/src`` and one torch thread, with
that commit's shipped model (``src/glare/learning/weights``). It writes each assembly's
relations with that commit's relations writer (``glare.io.write_relations``; a hand-made
``type``/``parts``/``origin``/``direction`` dump where a commit has none). A commit whose
code cannot run is a row saying why.

The relations of every commit are scored here, with this checkout's code and the reference
and matching of ``bench/learned_relations.py`` (its functions, imported): the 10 generated
assemblies of ``glare generate --family all --count 10 --seed 7 --tolerance-variants``
against the generator's true relations, and the STEP assemblies of ``../shared/data``
against the geometric relations whose faces are all analytic (plane, cylinder, cone). No
displacement (class ``none`` only). Matching: :func:`glare.relations.compare`, origin
within 1 mm, direction within 5°. Accuracy is the paper's relation accuracy (recall).
The commits run one after another, one process at a time.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _provenance import ROOT, SHARED, corpus, markdown_table, shared_note, write_results
from learned_relations import TYPES, _analytic, _pr, jobs

#: The commits of issue 14 and their lever, oldest first. ``6c7bcbf^`` is the baseline.
LEVERS = {
    "6c7bcbf^": "baseline: the network's proposals, no geometric checks",
    "6c7bcbf": "geometric post-checks (plane contacts on planes only, axial on surfaces of revolution, "
               "no bore-in-bore), thread cue screwed vs concentric, per-type thresholds",
    "4111b21": "thread cue needs a fastener's hexagon; plane/axis slack and candidate margin per pair "
               "from ISO 2768",
    "272ba49": "every pair read both ways round, the two readings merged",
    "cee27b4": "a shaft drawn wider than its bore is screwed at any size",
    "5610e6b": "calibrated thresholds stored in the checkpoint (weights unchanged)",
    "HEAD": "current main",
}
#: Where the network and its post-processing live: commits touching it between the levers are rows too.
LEARNING = "src/glare/learning"
#: Matching of bench/learned_relations.py for class none (no displacement to add).
MAX_DISTANCE = 1.0
#: Generated corpus of bench/learned_relations.py (its ``jobs``), made here with one worker first.
GENERATED = {"full": dict(family="all", count=10, seed=7, variants=True),
             "quick": dict(family="all", count=3, seed=7, parts_max=12, variants=True)}
_ONE_THREAD = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}


def _git(*args: str) -> str:
    return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=True).stdout.strip()


def levers_folder() -> Path:
    """``bench/.levers`` when git ignores it, else ``<tmp>/glare-levers`` (worktrees must not show as untracked)."""
    inside = ROOT / "bench" / ".levers"
    ignored = subprocess.run(["git", "check-ignore", "-q", str(inside / "x")], cwd=ROOT).returncode == 0
    return inside if ignored else Path(tempfile.gettempdir()) / "glare-levers"


def commits(revs: list[str] | None) -> list[dict]:
    """The rows: rev, full and short sha, lever in words, oldest first.

    Default: the commits of :data:`LEVERS`, plus any other commit between the baseline and
    HEAD that touched ``src/glare/learning`` (its subject is its lever).
    """
    if revs is None:
        known = {_git("rev-parse", r): r for r in LEVERS}
        base = _git("rev-parse", "6c7bcbf^")
        touched = _git("rev-list", "--reverse", "--topo-order", f"{base}..HEAD", "--", LEARNING).split()
        shas = [base, *touched]
        head = _git("rev-parse", "HEAD")
        if head not in shas:
            shas.append(head)
    else:
        shas = [_git("rev-parse", r) for r in revs]
        known = {}
    head = _git("rev-parse", "HEAD")
    rows = []
    for sha in shas:
        rev = known.get(sha) or next((r for r in LEVERS if r != "HEAD" and _git("rev-parse", r) == sha), None)
        if rev is None and sha == head:
            rev = "HEAD"
        if rev is not None:
            words = LEVERS[rev]
        else:
            words = _git("log", "-1", "--format=%s", sha).split(":")[0][:120]
        if sha == head and rev == "HEAD":
            previous = shas[-2] if len(shas) > 1 else sha
            later = _git("rev-list", "--count", f"{previous}..{sha}")
            inside = _git("rev-list", "--count", f"{previous}..{sha}", "--", LEARNING)
            words += f" ({later} commits after the row above, {inside} of them under {LEARNING})"
        rows.append({"rev": rev or sha[:7], "sha": sha, "short": _git("rev-parse", "--short=7", sha), "lever": words})
    return rows


def worktree(sha: str, short: str, folder: Path) -> Path:
    """A detached worktree of `sha` at ``folder/<short>``, reused when it is there."""
    path = folder / short
    if path.is_dir():
        at = subprocess.run(["git", "-C", str(path), "rev-parse", "HEAD"], capture_output=True, text=True).stdout
        if at.strip() != sha:
            raise SystemExit(f"{path} is not a worktree of {sha} ({at.strip() or 'no git'}); remove it "
                             f"(git worktree remove --force {path}) and run again")
        return path
    folder.mkdir(parents=True, exist_ok=True)
    _git("worktree", "add", "--detach", str(path), sha)
    return path


def clean(folder: Path) -> None:
    """Remove the worktrees under `folder` (git worktree remove) and the relations written there."""
    import shutil

    lines = _git("worktree", "list", "--porcelain").splitlines()
    for line in lines:
        if line.startswith("worktree "):
            path = Path(line.split(" ", 1)[1])
            if path.parent == folder:
                _git("worktree", "remove", "--force", str(path))
                print(f"removed worktree {path}")
    shutil.rmtree(folder / "relations", ignore_errors=True)
    if folder.is_dir() and not any(folder.iterdir()):
        folder.rmdir()


def held_out(quick: bool) -> list[dict]:
    """The held-out assemblies of bench/learned_relations.py: 10 generated and the real CAD (quick: 2 + 1)."""
    corpus(**GENERATED["quick" if quick else "full"], workers=1)  # made with one worker; jobs() then reuses it
    todo = jobs(["generated", "real CAD"], quick)
    if quick:
        real = [j for j in todo if j["set"] == "real CAD"][:1]
        todo = [j for j in todo if j["set"] == "generated"] + real
    for job in todo:
        path = Path(job["path"])
        where = path.relative_to(SHARED) if path.is_relative_to(SHARED) else Path(path.name)
        job["key"] = re.sub(r"[^A-Za-z0-9_.-]+", "__", str(where.with_suffix("") if job["geometric"] else where))
    assert len({j["key"] for j in todo}) == len(todo), "two held-out assemblies share a key"
    return todo


# -- the commit's side: runs with PYTHONPATH=<worktree>/src ---------------------------------------------------------

def _extract(spec_path: Path) -> int:
    """Extract the relations of every job with the code on ``PYTHONPATH``; write them and ``extract.json``."""
    spec = json.loads(spec_path.read_text())
    out = Path(spec["out"])
    summary = {"sha": spec["sha"], "jobs": []}

    def finish(**extra) -> int:
        (out / "extract.json").write_text(json.dumps({**summary, **extra}, indent=1) + "\n", encoding="utf-8")
        return 0

    try:
        import torch

        torch.set_num_threads(1)
        import glare

        where = Path(glare.__file__).resolve()
        if not where.is_relative_to(Path(spec["src"]).resolve()):
            return finish(error=f"imported glare from {where}, not from {spec['src']}")
        from glare import load_assembly
        from glare.learning import extract_learned_relations
        from glare.learning.dataset import load_corpus_item
        from glare.learning.predict import DEFAULT_MODEL
        from glare.learning.train import RelationSegmenter

        segmenter = RelationSegmenter.load(DEFAULT_MODEL, best=True)
    except Exception as exc:  # an old commit without the API: the row says so
        return finish(error=f"{type(exc).__name__}: {exc}")
    try:
        from glare.io import write_relations
    except ImportError:
        write_relations = None
    summary["model"] = str(DEFAULT_MODEL)
    summary["thresholds"] = dict(getattr(segmenter, "thresholds_", {}) or {})
    summary["writer"] = "glare.io.write_relations" if write_relations else "type/parts/origin/direction dump"
    for job in spec["jobs"]:
        record = {"key": job["key"], "set": job["set"], "path": job["path"]}
        try:
            started = time.perf_counter()
            assembly = load_assembly(job["path"]) if job["geometric"] else load_corpus_item(Path(job["path"]))[0]
            loaded, cpu = time.perf_counter(), time.process_time()
            predicted = extract_learned_relations(assembly, segmenter=segmenter, seed=spec["seed"])
            record["seconds"] = time.perf_counter() - loaded
            record["cpu_s"] = time.process_time() - cpu
            record["load_s"] = loaded - started
            path = out / f"{job['key']}.relations.json"
            if write_relations is not None:
                write_relations(predicted, path)
            else:
                path.write_text(json.dumps({"format": "glare.relations/1", "units": assembly.units, "threaded": [],
                                            "relations": [{"type": r.type.value, "parts": list(r.parts),
                                                           "origin": [float(x) for x in r.origin],
                                                           "direction": [float(x) for x in r.direction]}
                                                          for r in predicted.relations]}) + "\n")
            record.update(relations=path.name, found=len(predicted.relations), parts=len(assembly))
        except Exception as exc:
            record["error"] = f"{type(exc).__name__}: {exc}"
        summary["jobs"].append(record)
        print(f"  {spec['short']} {job['key']:>60} " + (record.get("error") or
              f"{record['found']:>4} relations {record['seconds']:6.1f} s"), flush=True)
    return finish()


# -- this checkout's side: references, scores, tables ---------------------------------------------------------------

def reference(job: dict):
    """The assembly and reference of a job, as bench/learned_relations.py builds them."""
    from glare import extract_relations, load_assembly
    from glare.learning.dataset import load_corpus_item
    from glare.model import RelationalModel

    if not job["geometric"]:
        return load_corpus_item(Path(job["path"]))
    assembly = load_assembly(job["path"])
    found = extract_relations(assembly)
    return assembly, RelationalModel(tuple(r for r in found.relations if _analytic(r, assembly)),
                                     found.threaded, found.tolerances, found.units)


def run_commit(row: dict, todo: list[dict], folder: Path, seed: int, reuse: bool) -> dict:
    """Extract with the commit's code in a subprocess; the summary it wrote plus ``wall_s``."""
    out = folder / "relations" / row["short"]
    done = out / "extract.json"
    keys = [j["key"] for j in todo]
    if reuse and done.is_file():
        summary = json.loads(done.read_text())
        if summary.get("error") or [j["key"] for j in summary["jobs"]] == keys:
            print(f"{row['short']}: reusing {done}", flush=True)
            return summary
    tree = worktree(row["sha"], row["short"], folder)
    out.mkdir(parents=True, exist_ok=True)
    done.unlink(missing_ok=True)
    spec = out / "spec.json"
    spec.write_text(json.dumps({"sha": row["sha"], "short": row["short"], "src": str(tree / "src"), "out": str(out),
                                "seed": seed, "jobs": todo}, indent=1) + "\n")
    env = {**os.environ, **_ONE_THREAD, "PYTHONPATH": str(tree / "src")}
    print(f"{row['short']} ({row['rev']}): {row['lever']}", flush=True)
    started, load = time.perf_counter(), os.getloadavg()[0]
    proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--extract", str(spec)], env=env,
                          cwd=tree, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - started
    if done.is_file():
        summary = json.loads(done.read_text())
    else:
        last = (proc.stderr or "").strip().splitlines()[-1:] or ["no output"]
        summary = {"sha": row["sha"], "jobs": [], "error": f"exit code {proc.returncode}: {last[0]}"}
    summary.update(wall_s=wall, load=[round(load, 2), round(os.getloadavg()[0], 2)])
    done.write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    return summary


def score(summary: dict, out: Path, references: dict) -> list[dict]:
    """Per job of a commit: {key, set, seconds, classes: {none: {type: {tp, predicted, truth}}}} or an error."""
    from glare.io import read_relations
    from glare.relations import compare

    rows = []
    for record in summary["jobs"]:
        row = {k: record.get(k) for k in ("key", "set", "path", "seconds", "cpu_s", "load_s", "found", "parts",
                                          "error")}
        if not record.get("error"):
            assembly, ref = references[record["key"]]
            try:
                predicted = read_relations(out / record["relations"], assembly)
                scores = compare(predicted, ref, max_distance=MAX_DISTANCE)
                row["classes"] = {"none": {t: {f: scores[t][f] for f in ("tp", "predicted", "truth")} for t in TYPES}}
            except Exception as exc:  # e.g. part names the checkout's loader does not know
                row["error"] = f"scoring: {type(exc).__name__}: {exc}"
        rows.append(row)
    return rows


def _percent(tp: int, pred: int, true: int) -> str:
    recall = f"{100 * tp / true:.1f}" if true else "-"
    precision = f"{100 * tp / pred:.1f}" if pred else "-"
    return f"{recall} / {precision}"


def _delta(now: tuple, before: tuple) -> str:
    def pp(a, b):
        return "-" if a is None or b is None else f"{a - b:+.1f}"

    def rates(tp, pred, true):
        return (100 * tp / true if true else None, 100 * tp / pred if pred else None)

    (r1, p1), (r0, p0) = rates(*now), rates(*before)
    return f"{pp(r1, r0)} / {pp(p1, p0)}"


def tables(results: list[dict], sets: list[str]) -> dict[str, str]:
    """``main``: acc / prec % per set and type, seconds; ``deltas``: percentage points against the row above."""
    truth = {}
    for r in results:
        for s in sets:
            mine = [j for j in r["jobs"] if j["set"] == s and "classes" in j]
            if mine and s not in truth:
                truth[s] = {t: _pr(mine, t, ["none"])[2] for t in TYPES}
    header = ["commit", "lever", *(f"{s}: {t} acc / prec % ({truth.get(s, {}).get(t, '-')} true)"
                                   for s in sets for t in TYPES), "extraction s (CPU s)", "load"]
    body, deltas, previous = [], [], None
    for r in results:
        head = [r["short"], r["lever"]]
        if r.get("error"):
            body.append([*head, *([f"could not run: {r['error']}"] + ["-"] * (len(sets) * len(TYPES) - 1)), "-", "-"])
            continue
        cells, counts = [], {}
        for s in sets:
            mine = [j for j in r["jobs"] if j["set"] == s]
            failed = [j for j in mine if j.get("error")]
            for t in TYPES:
                if failed:
                    cells.append(f"could not run on {failed[0]['key']}: {failed[0]['error']}"
                                 + (f" (+{len(failed) - 1} more)" if len(failed) > 1 else ""))
                else:
                    counts[s, t] = _pr(mine, t, ["none"])
                    cells.append(_percent(*counts[s, t]))
        seconds = sum(j["seconds"] or 0.0 for j in r["jobs"])
        cpu = sum(j["cpu_s"] or 0.0 for j in r["jobs"])
        load = r.get("load") or ["-", "-"]
        body.append([*head, *cells, f"{seconds:.0f} ({cpu:.0f})", f"{load[0]} → {load[1]}"])
        if previous is not None:
            deltas.append([r["short"], r["lever"],
                           *(_delta(counts[k], previous[k]) if k in counts and k in previous else "-"
                             for k in ((s, t) for s in sets for t in TYPES))])
        previous = counts
    delta_header = ["commit", "lever", *(f"{s}: {t} acc / prec (pp)" for s in sets for t in TYPES)]
    return {"main": markdown_table(header, body), "deltas": markdown_table(delta_header, deltas)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--commits", help="comma-separated revisions (default: the issue-14 levers and HEAD)")
    parser.add_argument("--seed", type=int, default=0, help="point sampling of the extraction (default 0)")
    parser.add_argument("--quick", action="store_true", help="2 generated assemblies and 1 real, a smoke run")
    parser.add_argument("--reuse", action="store_true", help="reuse a commit's relations already extracted")
    parser.add_argument("--results", action="store_true", help="write bench/results/learned_levers.json and .md")
    parser.add_argument("--json", type=Path)
    parser.add_argument("--clean", action="store_true", help="remove the worktrees and relations, then exit")
    parser.add_argument("--extract", type=Path, help=argparse.SUPPRESS)  # the subprocess of one commit
    args = parser.parse_args(argv)
    if args.extract:
        return _extract(args.extract)
    folder = levers_folder()
    if args.clean:
        clean(folder)
        return 0
    start = time.perf_counter()
    rows = commits(args.commits.split(",") if args.commits else None)
    note = shared_note()
    sets = ["generated"] + ([] if note else ["real CAD"])
    todo = held_out(args.quick)
    print(f"{len(rows)} commits x {len(todo)} assemblies, class none; levers folder {folder}"
          + (f"; {note}" if note else ""), flush=True)
    references, reference_s = {}, 0.0
    for job in todo:
        t0 = time.perf_counter()
        references[job["key"]] = reference(job)
        reference_s += time.perf_counter() - t0
        print(f"  reference {job['key']:>60} {len(references[job['key']][1]):>4} relations "
              f"{time.perf_counter() - t0:6.1f} s", flush=True)
    results = []
    for row in rows:
        summary = run_commit(row, todo, folder, args.seed, args.reuse)
        result = {**row, **{k: summary.get(k) for k in ("wall_s", "load", "thresholds", "writer", "error")},
                  "jobs": []}
        if result["error"]:
            print(f"{row['short']}: could not run: {result['error']}", flush=True)
        else:
            result["jobs"] = score(summary, folder / "relations" / row["short"], references)
            scored = {s: [j for j in result["jobs"] if j["set"] == s and "classes" in j] for s in sets}
            print(f"{row['short']}: " + "; ".join(f"{s} " + " ".join(
                f"{t[:4]} {_percent(*_pr(scored[s], t, ['none']))}" for t in TYPES) for s in sets)
                  + f"; {result['wall_s']:.0f} s", flush=True)
        results.append(result)
    seconds = time.perf_counter() - start
    out = tables(results, sets)
    print(out["main"])
    print(out["deltas"])
    dirty = _git("status", "--porcelain", "--untracked-files=no", "--", "src").splitlines()
    payload = {"sets": sets, "classes": ["none"], "seed": args.seed, "max_distance": MAX_DISTANCE,
               "seconds": seconds, "reference_s": reference_s, "levers_folder": str(folder),
               "scoring_code": "this checkout", "uncommitted_src_files": [line[3:] for line in dirty],
               "assemblies": [{k: j[k] for k in ("key", "set", "path")} for j in todo],
               "reference": {k: len(v[1]) for k, v in references.items()}, "commits": results}
    if args.json:
        args.json.write_text(json.dumps(payload, indent=1) + "\n", encoding="utf-8")
    if args.results:
        names = {s: [j["key"] for j in todo if j["set"] == s] for s in sets}
        write_results("learned_levers", payload, out, quick=args.quick,
                      title="Learned relation extraction, lever by lever (issue 14)",
                      data="; ".join(f"{s}: {', '.join(n)}" for s, n in names.items())
                           + f"; class none (no displacement); seed {args.seed}; {len(rows)} commits one after "
                             f"another, one process, one torch thread; {seconds:.0f} s in all",
                      notes=["Each row runs that commit's code and shipped model (src/glare/learning/weights) "
                             "in a git worktree (PYTHONPATH=<worktree>/src); its relations are scored with this "
                             "checkout's code. acc = relation accuracy (recall), prec = precision, in %; (true) = "
                             "reference relations. Generated: glare generate --family all --count 10 --seed 7 "
                             "--tolerance-variants (not trained on), against the generator's true relations. "
                             "Real CAD: the STEP assemblies of ../shared/data, against the geometric relations "
                             "whose faces are all analytic (plane, cylinder, cone), which is geometric extraction, "
                             "not ground truth. Matching as bench/learned_relations.py: origin within 1 mm, "
                             "direction within 5°. extraction s: extract_learned_relations over both sets, "
                             "loading excluded, wall clock (CPU seconds of the process); load: the machine's "
                             "1-minute load average before and after the row (2 cores shared with other work, "
                             "so compare CPU seconds). The deltas table gives percentage points against the row above."
                             + (f" {note}" if note else "")])
    print(f"{seconds:.0f} s in all")
    return 0


if __name__ == "__main__":
    sys.exit(main())
