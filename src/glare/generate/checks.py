"""Self-check of a generated assembly: what the generator writes must be true.

- No two parts overlap: the manifold3d intersection volume of every pair whose boxes
  (in the design frame) overlap stays within :data:`OVERLAP_VOLUME` (plus a relative part).
- Every part touches the assembly, and the parts form one connected whole. Two parts touch
  when a true relation between them has a measured contact (a planar overlap, a
  zero-clearance fit), or else when their manifold3d gap is at most :data:`TOUCH_GAP`.
- Every true relation has a contact: a planar overlap of positive area, an axial overlap
  of positive length.
- The true sequence is feasible: each part leaves along its direction without hitting a
  part still in place (:func:`sweep_blockers`, the planner's swept collision). A group
  step moves its parts as one unit: each member is swept against the parts outside it.
- An interlocked assembly's remaining parts are blocked along every tested direction.
- Each group (``Generated.groups``) leaves in one step, and each member is blocked by the
  other members along every tested direction: the group really is one unit.
- Each ``stable_before`` pair (a, b) agrees with the reversed sequence: a's step comes
  after b's in the disassembly (or a remains), never before it; pairs inside one step are
  a generator bug too (they are placed together).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import manifold3d
import networkx as nx
import numpy as np

from ..geometry.sweep import CollisionWorld
from .builder import Generated
from .csg import to_manifold

log = logging.getLogger(__name__)

__all__ = ["CheckReport", "check_generated", "sweep_blockers", "OVERLAP_VOLUME", "TOUCH_GAP"]

#: Intersection volume (mm³) still counted as touching: exact booleans of coincident faces
#: leave slivers of float rounding, far below this.
OVERLAP_VOLUME = 1e-3
#: Largest gap (mm) that counts as touching. A zero-clearance fit is tessellated with a gap of
#: about r (pi / n)^2 (csg), below 0.03 mm for every radius the families use.
TOUCH_GAP = 0.05


@dataclass
class CheckReport:
    """What the self-check found; `ok` when nothing."""

    overlaps: list = field(default_factory=list)      # (a, b, volume mm³)
    floating: list = field(default_factory=list)      # parts touching nothing
    components: int = 1                               # connected groups of touching parts
    empty_relations: list = field(default_factory=list)  # (index, parts, why)
    blocked_steps: list = field(default_factory=list)  # (step index, part, blockers)
    free_remaining: list = field(default_factory=list)  # interlocked parts that could leave
    loose_groups: list = field(default_factory=list)  # (group member, why): not one unit
    unstable_pairs: list = field(default_factory=list)  # stable_before (a, b) the sequence breaks
    validate: str = "skipped"  # glare.verify.validate: valid, invalid, error, or skipped

    @property
    def ok(self) -> bool:
        """Nothing found by the generator's own checks. The planner's verdict (`validate`) is
        reported beside it, not part of it: a false alarm there must not shape the corpus."""
        return not (self.overlaps or self.floating or self.components != 1 or self.empty_relations
                    or self.blocked_steps or self.free_remaining or self.loose_groups or self.unstable_pairs)

    def summary(self) -> str:
        items = []
        if self.overlaps:
            items.append("overlaps " + ", ".join(f"{a}/{b} {v:.3g} mm3" for a, b, v in self.overlaps[:5]))
        if self.floating:
            items.append("floating " + ", ".join(self.floating[:5]))
        if self.components != 1:
            items.append(f"{self.components} separate groups of parts")
        if self.empty_relations:
            items.append("relations without contact " + ", ".join(f"{i} {p}" for i, p, _ in self.empty_relations[:5]))
        if self.blocked_steps:
            items.append("blocked steps " + ", ".join(f"{i} {p} by {b[:3]}" for i, p, b in self.blocked_steps[:5]))
        if self.free_remaining:
            items.append("interlocked parts that can leave " + ", ".join(self.free_remaining[:5]))
        if self.loose_groups:
            items.append("groups that are no unit " + ", ".join(f"{p} ({why})" for p, why in self.loose_groups[:5]))
        if self.unstable_pairs:
            items.append("stable_before pairs the sequence breaks " + ", ".join(
                f"{a}<{b}" for a, b in self.unstable_pairs[:5]))
        text = "; ".join(items) or "ok"
        if self.validate == "invalid":
            text += " (glare.verify.validate rejects the true sequence)"
        return text


def _boxes(gen: Generated) -> np.ndarray:
    """(n, 2, 3) bounds of each part in the design frame, where most contacts are axis-aligned."""
    out = []
    for n in gen.names:
        local = gen.meshes[n][0] @ gen.rotation
        out.append([local.min(axis=0), local.max(axis=0)])
    return np.array(out)


def _near_pairs(boxes: np.ndarray, pad: float) -> np.ndarray:
    """(k, 2) index pairs i < j whose boxes, grown by `pad`, meet."""
    lo, hi = boxes[:, 0] - pad, boxes[:, 1] + pad
    meet = np.all(lo[:, None] <= hi[None], axis=2) & np.all(lo[None] <= hi[:, None], axis=2)
    return np.argwhere(np.triu(meet, k=1))


def _components(n: int, edges) -> int:
    """Number of connected components of the graph on `n` nodes with `edges` (pairs)."""
    graph = nx.Graph()
    graph.add_nodes_from(range(n))
    graph.add_edges_from(edges)
    return nx.number_connected_components(graph)


def check_generated(gen: Generated, *, sweep: bool = True, validate: bool = True) -> CheckReport:
    """Run every self-check on `gen` (see the module docstring)."""
    report = CheckReport()
    names = gen.names
    index = {n: k for k, n in enumerate(names)}
    solids = [to_manifold(p.shape) for p in gen.parts]
    boxes = _boxes(gen)
    touching = set()
    for k, r in enumerate(gen.relations.relations):
        if r.region is None or r.region.area <= 0.0:
            report.empty_relations.append((k, r.parts, "no overlap"))
        elif r.type.value == "congruent" or r.clearance <= 0.0:
            # a measured planar overlap or a zero-clearance fit: the pair touches
            touching.add(tuple(sorted((index[r.parts[0]], index[r.parts[1]]))))
    # Boxes that only share a face (thickness below the touch gap) cannot hold a volume overlap.
    pairs = _near_pairs(boxes, -TOUCH_GAP)
    for i in np.unique(pairs[:, 0]) if len(pairs) else ():
        others = pairs[pairs[:, 0] == i, 1]
        if len(others) > 3:
            # one part against many (a base plate): test against their union first
            union = manifold3d.Manifold.batch_boolean([solids[j] for j in others], manifold3d.OpType.Add)
            common = manifold3d.Manifold.batch_boolean([solids[i], union], manifold3d.OpType.Intersect)
            if common.volume() <= OVERLAP_VOLUME:
                continue
        for j in others:
            common = manifold3d.Manifold.batch_boolean([solids[i], solids[j]], manifold3d.OpType.Intersect)
            volume = common.volume()
            if volume > OVERLAP_VOLUME + 1e-6 * min(solids[i].volume(), solids[j].volume()):
                report.overlaps.append((names[i], names[int(j)], float(volume)))
                touching.add((int(i), int(j)))
    if len(names) > 1:
        touched = {k for pair in touching for k in pair}
        lonely = [k for k in range(len(names)) if k not in touched]
        if lonely:
            # parts no true relation connects: measure their gaps to the neighbours
            for i, j in _near_pairs(boxes, TOUCH_GAP):
                if (i in lonely or j in lonely) and solids[i].min_gap(solids[j], 2 * TOUCH_GAP) <= TOUCH_GAP:
                    touching.add((int(i), int(j)))
            touched = {k for pair in touching for k in pair}
        report.floating = [names[k] for k in range(len(names)) if k not in touched]
        report.components = _components(len(names), touching)
    _check_stable_before(gen, report)
    if sweep:
        _check_sequence(gen, report)
    if validate and gen.translational:
        report.validate = _planner_validate(gen)
    return report


# --------------------------------------------------------------------------- sweep


def sweep_blockers(gen: Generated, part: str, direction, present, *, world: CollisionWorld | None = None,
                   first: bool = False) -> list[str]:
    """Parts of `present` that `part` would hit when translated along `direction` to infinity.

    The planner's swept collision (:class:`glare.geometry.sweep.CollisionWorld`) decides:
    resting contacts and fasteners modelled at nominal size do not block, so what the
    generator calls feasible is what the planner can find. With `first`, stops at the first
    blocker. Pass one `world` for many sweeps of one assembly.
    """
    world = world or CollisionWorld(gen.assembly(), seed=gen.seed)
    return list(world.sweep(part, direction, present, stop_at_first=first).blockers)


def _check_stable_before(gen: Generated, report: CheckReport) -> None:
    """Every pair (a, b) of ``stable_before``: b leaves in an earlier step than a (or a stays)."""
    step_of = {p: k for k, s in enumerate(gen.sequence) for p in s.parts}
    last = len(gen.sequence)
    for a, b in gen.stable_before:
        if b not in step_of or step_of.get(a, last) <= step_of[b]:
            report.unstable_pairs.append((a, b))


def _check_sequence(gen: Generated, report: CheckReport) -> None:
    rng = np.random.default_rng(gen.seed)
    world = CollisionWorld(gen.assembly(), seed=gen.seed)
    present = list(gen.names)
    for k, step in enumerate(gen.sequence):
        for name in step.parts:
            present.remove(name)
        # a group moves as one unit: each member against the parts outside it
        blockers = sorted({q for name in step.parts
                           for q in sweep_blockers(gen, name, step.direction, present, world=world)})
        if blockers:
            report.blocked_steps.append((k, step.part, blockers))
    if gen.groups:
        _check_groups(gen, report, world, np.random.default_rng([gen.seed, 1]))
    if gen.translational:
        if len(present) > 1:
            report.blocked_steps.append((len(gen.sequence), present[0], ["sequence leaves parts " + ", ".join(present)]))
        return
    # Interlocked: every remaining part must be stuck along many directions, others in place.
    directions = _test_directions(rng)
    for part in gen.remaining:
        for d in directions:
            if not sweep_blockers(gen, part, d, present, world=world, first=True):
                report.free_remaining.append(part)
                break


def _check_groups(gen: Generated, report: CheckReport, world: CollisionWorld, rng) -> None:
    """Each group leaves in one step, and no member leaves the other members alone."""
    moved_together = [set(s.parts) for s in gen.sequence]
    directions = _test_directions(rng)
    for group in gen.groups:
        if set(group) not in moved_together:
            report.loose_groups.append((group[0], "not moved in one step"))
        for part in group:
            others = [p for p in group if p != part]
            for d in directions:
                if not sweep_blockers(gen, part, d, others, world=world, first=True):
                    report.loose_groups.append((part, f"leaves the group along {np.round(d, 3).tolist()}"))
                    break


def _test_directions(rng) -> np.ndarray:
    grid = np.array([(x, y, z) for x in (-1, 0, 1) for y in (-1, 0, 1) for z in (-1, 0, 1) if (x, y, z) != (0, 0, 0)],
                    dtype=np.float64)
    extra = rng.normal(size=(34, 3))
    out = np.concatenate([grid, extra])
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def _planner_validate(gen: Generated) -> str:
    """``valid``/``invalid`` from :func:`glare.verify.validate` (``error`` when it raised)."""
    from ..verify import validate  # noqa: PLC0415 - the checker is heavy; only this check needs it
    from .truth import truth_plan

    try:
        report = validate(gen.assembly(), truth_plan(gen))
    except Exception as exc:  # noqa: BLE001 - the checker is another group's code; report, do not crash
        log.warning("glare.verify.validate failed on %s: %r", gen.name, exc)
        return "error"
    return "valid" if report.valid else "invalid"
