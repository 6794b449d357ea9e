"""Benchmark statistics and the ``report.md`` / ``report.html`` of a ``glare bench`` run.

Tables follow the paper: success rate and median runtime by part-count bucket (table 4),
per-assembly stage timings (table 3), relation precision/recall per type (table 1), and
figure 7 (relations per assembly; planning time per removed part). Medians are over the
assemblies that returned a plan (valid or not); timeouts, crashes and errors are counted
in their own columns, never as a time.
"""

from __future__ import annotations

import base64
import html
import io
import math
from pathlib import Path

import numpy as np

from ..io.atomic import atomic_write_text as write_text
from .harness import read_results

__all__ = [
    "BUCKETS", "bucket_of", "bucket_table", "stage_table", "relation_table", "blocking_table", "compare_runs",
    "figures", "write_report", "markdown_table",
]

#: Part-count buckets of the paper's table 4: (label, lower bound exclusive, upper bound inclusive).
BUCKETS = (("≤5", -math.inf, 5), ("(5,10]", 5, 10), ("(10,20]", 10, 20), ("(20,30]", 20, 30), (">30", 30, math.inf))
_FINISHED = ("ok", "failed")
_STAGES = ("raycast_s", "directions_s", "collision_s", "symbolic_s")


def bucket_of(parts) -> str | None:
    """The bucket label of a part count; None when unknown (the assembly never loaded).

    >>> bucket_of(5), bucket_of(6), bucket_of(31), bucket_of(None)
    ('≤5', '(5,10]', '>30', None)
    """
    if parts is None:
        return None
    for label, lo, hi in BUCKETS:
        if lo < parts <= hi:
            return label
    return None


def _median(values) -> float | None:
    values = [float(v) for v in values if v is not None]
    return float(np.median(values)) if values else None


def _plan_time(record: dict) -> float | None:
    return (record.get("stages") or {}).get("plan_s")


def bucket_table(records: list[dict]) -> list[dict]:
    """Success and median runtime per part-count bucket, plus an ``all`` row.

    Returns
    -------
    list of dict
        One per bucket with assemblies, then ``all``: ``bucket``, ``n``, ``success``
        (count), ``success_rate`` (fraction of n), ``median_plan_s`` (planning only,
        the paper's t_AG), ``median_wall_s`` (load to validation), ``timeouts``,
        ``errors`` (error, crashed, memory). Assemblies that never loaded have no part
        count and appear only in ``all``.
    """
    rows = []
    groups = [(label, [r for r in records if bucket_of(r.get("parts")) == label]) for label, _, _ in BUCKETS]
    groups.append(("all", list(records)))
    for label, group in groups:
        if not group and label != "all":
            continue
        finished = [r for r in group if r.get("status") in _FINISHED]
        success = sum(bool(r.get("success")) for r in group)
        rows.append({
            "bucket": label, "n": len(group), "success": success,
            "success_rate": success / len(group) if group else None,
            "median_plan_s": _median(_plan_time(r) for r in finished),
            "median_wall_s": _median(r.get("wall_s") for r in finished),
            "timeouts": sum(r.get("status") == "timeout" for r in group),
            "errors": sum(r.get("status") in ("error", "crashed", "memory") for r in group),
        })
    return rows


def stage_table(records: list[dict]) -> list[dict]:
    """Per-assembly stage timings (paper table 3), sorted by name; ``longest`` names the top stage."""
    rows = []
    for r in sorted(records, key=lambda r: r["name"]):
        stages = r.get("stages") or {}
        present = {k: stages[k] for k in _STAGES if stages.get(k) is not None}
        cost = r.get("cost") or {}
        rows.append({
            "name": r["name"], "parts": r.get("parts"), "relations": r.get("relations"), "status": r.get("status"),
            "plan_s": stages.get("plan_s"), **{k: stages.get(k) for k in _STAGES},
            "longest": max(present, key=present.get) if present and max(present.values()) > 0 else None,
            "relations_s": stages.get("relations_s"), "optimize_s": stages.get("optimize_s"),
            "cost_s": cost.get("total_s"), "method": cost.get("method"), "wall_s": r.get("wall_s"),
            "nn_cost_s": (r.get("optimizer") or {}).get("nn_cost_s"),
            "improvement": (r.get("optimizer") or {}).get("improvement"),
            "slowdown": (r.get("optimizer") or {}).get("slowdown"),
            "peak_mem_mb": r.get("peak_mem_mb"),
        })
    return rows


def relation_table(records: list[dict]) -> list[dict]:
    """Relation precision and recall per type, summed over assemblies with true relations."""
    totals: dict[str, list[int]] = {}
    for r in records:
        for kind, s in (r.get("relation_scores") or {}).items():
            t = totals.setdefault(kind, [0, 0, 0, 0])
            t[0] += s.get("tp", 0)
            t[1] += s.get("predicted", 0)
            t[2] += s.get("truth", 0)
            t[3] += 1
    rows = []
    for kind in ("congruent", "concentric", "screwed", "all"):
        if kind not in totals:
            continue
        tp, pred, true, n = totals[kind]
        rows.append({"type": kind, "assemblies": n, "tp": tp, "predicted": pred, "truth": true,
                     "precision": tp / pred if pred else None, "recall": tp / true if true else None})
    return rows


def blocking_table(records: list[dict]) -> list[dict]:
    """Blocking-graph scores of assemblies with a FreeCAD-APLAN ground truth."""
    rows = []
    for r in sorted(records, key=lambda r: r["name"]):
        s = r.get("blocking_scores")
        if not s:
            continue
        rows.append({"name": r["name"], **s["all"],
                     "differences": [f"{d['direction']} {d['link'][0]}→{d['link'][1]} ({d['kind']}"
                                     + (", tolerance-sensitive" if d.get("tolerance_sensitive") else "") + ")"
                                     for d in s.get("differences", [])],
                     "sensitive": [f"{d['direction']} {d['link'][0]}→{d['link'][1]}" for d in s.get("sensitive", [])]})
    return rows


def compare_runs(a, b) -> dict:
    """Two runs side by side: bucket tables, and per assembly the plan-time ratio b / a.

    Parameters
    ----------
    a, b : path or list of dict
        Result folders (or ``results.jsonl`` files) or their records.

    Returns
    -------
    dict
        ``{"a": bucket rows, "b": bucket rows, "assemblies": [{name, parts, a_status,
        b_status, a_plan_s, b_plan_s, ratio}], "only_a": [...], "only_b": [...]}``;
        ``ratio`` is None unless both planned the assembly; ``geomean_ratio`` is the
        geometric mean of the ratios.
    """
    ra = a if isinstance(a, list) else read_results(a)
    rb = b if isinstance(b, list) else read_results(b)
    by_a, by_b = {r["name"]: r for r in ra}, {r["name"]: r for r in rb}
    rows = []
    for name in sorted(set(by_a) & set(by_b)):
        x, y = by_a[name], by_b[name]
        ta, tb = _plan_time(x), _plan_time(y)
        ratio = tb / ta if ta and tb is not None and x.get("status") in _FINISHED and y.get("status") in _FINISHED else None
        rows.append({"name": name, "parts": x.get("parts") or y.get("parts"), "a_status": x.get("status"),
                     "b_status": y.get("status"), "a_success": bool(x.get("success")),
                     "b_success": bool(y.get("success")), "a_plan_s": ta, "b_plan_s": tb, "ratio": ratio})
    ratios = [r["ratio"] for r in rows if r["ratio"]]
    return {"a": bucket_table(ra), "b": bucket_table(rb), "assemblies": rows,
            "geomean_ratio": float(np.exp(np.mean(np.log(ratios)))) if ratios else None,
            "only_a": sorted(set(by_a) - set(by_b)), "only_b": sorted(set(by_b) - set(by_a))}


# ---------------------------------------------------------------------------------- figures

def figures(records: list[dict]) -> dict[str, bytes]:
    """Figure 7 as PNG bytes: ``relations_histogram.png`` and ``time_per_part.png``.

    (a) histogram of relations per assembly (and mate connections, part pairs with any
    relation); (b) box plot of planning time per removed part, one box per part-count
    bucket, each point one assembly (a plan records its stage totals, not per-step times).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = {}
    relations = [r["relations"] for r in records if r.get("relations") is not None]
    mates = [r["mate_connections"] for r in records if r.get("mate_connections") is not None]
    fig, ax = plt.subplots(figsize=(6.0, 3.6), dpi=110)
    if relations:
        top = max(max(relations), 1)
        bins = np.linspace(0, top + 1, min(30, top + 2))
        ax.hist(relations, bins=bins, color="#4878a8", alpha=0.85, label="relations")
        if mates:
            ax.hist(mates, bins=bins, color="#e0883a", alpha=0.6, label="mate connections")
        ax.legend()
    else:
        ax.text(0.5, 0.5, "no assembly reached relation extraction", ha="center", transform=ax.transAxes)
    ax.set_xlabel("count per assembly")
    ax.set_ylabel("assemblies")
    ax.set_title("(a) relations per assembly")
    out["relations_histogram.png"] = _png(fig, plt)
    fig, ax = plt.subplots(figsize=(6.0, 3.6), dpi=110)
    data, labels = [], []
    for label, _, _ in BUCKETS:
        values = [r["per_part_s"] for r in records
                  if bucket_of(r.get("parts")) == label and r.get("per_part_s") is not None]
        if values:
            data.append(values)
            labels.append(f"{label}\n(n={len(values)})")
    if data:
        ax.boxplot(data, tick_labels=labels, showfliers=True)
        for i, values in enumerate(data, start=1):
            jitter = np.random.default_rng(i).uniform(-0.12, 0.12, len(values))
            ax.scatter(i + jitter, values, s=10, color="#4878a8", alpha=0.7, zorder=3)
        ax.set_yscale("log")
    else:
        ax.text(0.5, 0.5, "no plan with a removed part", ha="center", transform=ax.transAxes)
    ax.set_xlabel("parts")
    ax.set_ylabel("planning time per removed part [s]")
    ax.set_title("(b) planning time per removed part")
    out["time_per_part.png"] = _png(fig, plt)
    return out


def _png(fig, plt) -> bytes:
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    return buffer.getvalue()


# ---------------------------------------------------------------------------------- writing

def _fmt(value, digits: int = 2) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if math.isnan(value):
            return "-"
        return f"{value:.{digits}f}"
    return str(value)


def _pct(value) -> str:
    return "-" if value is None else f"{100 * value:.1f} %"


def markdown_table(header, rows) -> str:
    """A GitHub markdown table from a header and rows of already formatted cells."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _sections(records: list[dict]) -> list[tuple[str, list[str], list[list[str]], str]]:
    """(title, header, rows, note) of every table, shared by markdown and HTML."""
    out = []
    buckets = bucket_table(records)
    out.append(("Success and median runtime by part count (paper table 4)",
                ["parts", "n", "success", "success rate", "median planning s", "median end-to-end s", "timeouts",
                 "errors"],
                [[b["bucket"], b["n"], b["success"], _pct(b["success_rate"]), _fmt(b["median_plan_s"]),
                  _fmt(b["median_wall_s"]), b["timeouts"], b["errors"]] for b in buckets],
                "Medians over the assemblies that returned a plan; planning = glare.planning.plan only; "
                "end-to-end = load, relations, planning, optimisation, validation. For reference, the paper "
                "(ASAP test set, 240 assemblies, Ryzen 7 5700X): 85.83 % success, medians 1.32 / 8.04 / 15.69 / "
                "25.35 / 80.9 s."))
    stage_rows = []
    for s in stage_table(records):
        cells = [s["name"], _fmt(s["parts"]), _fmt(s["relations"]), s["status"], _fmt(s["plan_s"])]
        for key in _STAGES:
            cell = _fmt(s[key])
            cells.append(f"**{cell}**" if key == s["longest"] else cell)
        cells += [_fmt(s["relations_s"]), _fmt(s["optimize_s"]), _fmt(s["slowdown"], 1), _fmt(s["nn_cost_s"]),
                  _fmt(s["cost_s"]), s["method"] or "-", _pct(s["improvement"]), _fmt(s["wall_s"]),
                  _fmt(s["peak_mem_mb"], 0)]
        stage_rows.append(cells)
    out.append(("Stage timings per assembly (paper table 3)",
                ["assembly", "n_comp", "n_rel", "status", "t_AG s", "t_dr raycast", "t_da directions",
                 "t_C collision", "t_sdl symbolic", "relations s", "optimise s", "t_deg", "Cost_NN s", "cost s",
                 "optimiser", "t_imp", "wall s", "peak MB"], stage_rows,
                "Longest planning stage in bold. Stages can run several times per part, so they need not sum to t_AG. "
                "Cost_NN: robot time of the nearest-neighbour order; cost: of the optimiser's order (method shown); "
                "t_imp = 1 - cost / Cost_NN; t_deg = optimiser time / nearest-neighbour time."))
    rel = relation_table(records)
    if rel:
        out.append(("Relation extraction against true relations (paper table 1)",
                    ["type", "assemblies", "true", "predicted", "matched", "precision", "recall"],
                    [[r["type"], r["assemblies"], r["truth"], r["predicted"], r["tp"], _pct(r["precision"]),
                      _pct(r["recall"])] for r in rel], "glare.relations.compare, default thresholds."))
    blocking = blocking_table(records)
    if blocking:
        out.append(("Directional blocking graphs against FreeCAD-APLAN ground truth",
                    ["assembly", "true links", "our links", "precision", "recall", "differences",
                     "tolerance-sensitive links"],
                    [[b["name"], b["truth"], b["predicted"], _pct(b["precision"]), _pct(b["recall"]),
                      "; ".join(b["differences"]) or "none", "; ".join(b["sensitive"]) or "none"] for b in blocking],
                    "POS_X/Y/Z; a tolerance-sensitive link changes between 1/1000 and 10x the contact tolerance "
                    "(sliding fits)."))
    bad = [r for r in sorted(records, key=lambda r: r["name"]) if not r.get("success")]
    if bad:
        out.append(("Assemblies not planned", ["assembly", "parts", "status", "reason"],
                    [[r["name"], _fmt(r.get("parts")), r.get("status"), (r.get("reason") or "-")[:300]] for r in bad],
                    ""))
    return out


def write_report(results, out_dir=None, *, title: str = "glare bench") -> tuple[Path, Path]:
    """Write ``report.md`` and ``report.html`` (figures embedded) for a run.

    Parameters
    ----------
    results : path or list of dict
        A results folder (or its ``results.jsonl``), or the records.
    out_dir : path or None
        Where to write; default the results folder.

    Returns
    -------
    (Path, Path)
        The markdown and HTML files.
    """
    if isinstance(results, list):
        records, folder = results, Path(out_dir)
    else:
        folder = Path(results) if Path(results).is_dir() else Path(results).parent
        records = read_results(results)
    out = Path(out_dir) if out_dir is not None else folder
    out.mkdir(parents=True, exist_ok=True)
    pngs = figures(records)
    for name, data in pngs.items():
        (out / name).write_bytes(data)
    sections = _sections(records)
    ok = sum(bool(r.get("success")) for r in records)
    headline = f"{ok} of {len(records)} assemblies planned and validated ({_pct(ok / len(records) if records else None)})."
    md = [f"# {title}", "", headline, ""]
    for name, header, rows, note in sections:
        md += [f"## {name}", "", markdown_table(header, rows), ""]
        if note:
            md += [f"_{note}_", ""]
    md += ["## Figures (paper figure 7)", "", "![relations per assembly](relations_histogram.png)",
           "![planning time per removed part](time_per_part.png)", ""]
    md_path = write_text(out / "report.md", "\n".join(md))
    html_path = write_text(out / "report.html", _html(title, headline, sections, pngs, records, out))
    return md_path, html_path


def _html(title, headline, sections, pngs, records, out: Path) -> str:
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title><style>"
             "body{font-family:system-ui,sans-serif;margin:24px;color:#222}table{border-collapse:collapse;"
             "margin:8px 0 6px}td,th{border:1px solid #ccc;padding:3px 7px;font-size:13px;text-align:left}"
             "th{background:#f3f3f3}.note{color:#666;font-size:13px;margin-bottom:18px}"
             ".grid{display:flex;flex-wrap:wrap;gap:10px}figure{margin:0;width:300px}img{max-width:100%}"
             "figcaption{font-size:12px}</style></head><body>",
             f"<h1>{html.escape(title)}</h1><p>{html.escape(headline)}</p>"]
    for name, header, rows, note in sections:
        parts.append(f"<h2>{html.escape(name)}</h2><table><tr>"
                     + "".join(f"<th>{html.escape(str(h))}</th>" for h in header) + "</tr>")
        for row in rows:
            cells = []
            for cell in row:
                text = str(cell)
                if text.startswith("**") and text.endswith("**"):
                    cells.append(f"<td><b>{html.escape(text[2:-2])}</b></td>")
                else:
                    cells.append(f"<td>{html.escape(text)}</td>")
            parts.append("<tr>" + "".join(cells) + "</tr>")
        parts.append("</table>")
        if note:
            parts.append(f"<div class='note'>{html.escape(note)}</div>")
    parts.append("<h2>Figures (paper figure 7)</h2><div class='grid' style='gap:20px'>")
    for name, data in pngs.items():
        parts.append(f"<img style='width:560px' alt='{name}' src='data:image/png;base64,"
                     f"{base64.b64encode(data).decode()}'>")
    parts.append("</div>")
    thumbs = [r for r in sorted(records, key=lambda r: r["name"]) if r.get("picture") and (out / r["picture"]).is_file()]
    if thumbs:
        parts.append("<h2>Exploded views</h2><div class='grid'>")
        for r in thumbs:
            data = (out / r["picture"]).read_bytes()
            state = "valid plan" if r.get("success") else r.get("status")
            parts.append(f"<figure><img alt='{html.escape(r['name'])}' src='data:image/png;base64,"
                         f"{base64.b64encode(data).decode()}'><figcaption>{html.escape(r['name'])} · "
                         f"{r.get('parts')} parts · {html.escape(str(state))}</figcaption></figure>")
        parts.append("</div>")
    parts.append("</body></html>\n")
    return "".join(parts)
