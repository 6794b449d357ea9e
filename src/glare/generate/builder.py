"""Collect parts, true relations and a true sequence, then place the assembly in the world.

A family function draws its parameters and describes the design in a local frame (z up,
axis-aligned where the design is): parts as :mod:`~glare.generate.csg` trees, each
contact it creates as a relation, and one feasible disassembly sequence. The truth comes
from those parameters. :meth:`Builder.build` only measures what the parameters already
fix (the overlap outline of a planar contact, the axial overlap of a fit) from the
design meshes, then turns everything by one random rotation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely

from ..model.assembly import Assembly, Part
from ..model.relation import Region, Relation, RelationalModel, RelationSource, RelationType
from .csg import Difference, Placed, Shape, manifold_arrays, rigid, to_manifold

__all__ = ["GenPart", "TruthStep", "Generated", "Builder", "random_rotation", "z_rotation", "plane_frame"]

#: Two triangles lie in one contact plane when their distance along the normal is below
#: this (mm); design coordinates are exact up to float rounding.
_PLANE_EPS = 1e-5
#: Cosine limit for "facing the contact normal" (design faces are exactly parallel).
_FACING_COS = float(np.cos(np.radians(0.5)))


@dataclass(frozen=True)
class GenPart:
    """One generated part: its name, its solid (world frame) and whether it carries a thread."""

    name: str
    shape: Shape
    threaded: bool = False


@dataclass(frozen=True)
class TruthStep:
    """One removal of the true sequence.

    Attributes
    ----------
    part : str
    direction : (3,) float
        Unit removal direction, world frame.
    twist : bool
        True for a screwed part: it is unscrewed about `direction` before it is pulled.
    distance : float
        Travel (mm) until the part is past every part still in place along `direction`
        (for a group, until every member is).
    parts : tuple of str
        Every part the step moves, `part` (the one grasped) first: ``(part,)`` for a single
        part, more for a group that leaves as one rigid unit (see ``Generated.groups``).
    """

    part: str
    direction: np.ndarray
    twist: bool = False
    distance: float = 0.0
    parts: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "parts", (self.part,) + tuple(p for p in self.parts if p != self.part))


@dataclass(frozen=True)
class Generated:
    """A generated assembly with its ground truth, in the world frame.

    Attributes
    ----------
    name, family : str
    seed : int
        Reproduces this assembly exactly with :func:`glare.generate.generate_assembly`.
    parts : tuple of GenPart
    meshes : dict of str to ((n, 3) float, (m, 3) int)
        World-frame triangle mesh of each part (conservatively tessellated, see csg).
    relations : RelationalModel
        The true relations; ``threaded`` names the fasteners.
    sequence : tuple of TruthStep
        A feasible disassembly order; when `translational` is False, the removable prefix.
        A step may move a group as one unit (``TruthStep.parts``).
    translational : bool
        False when no sequence of translations takes the assembly apart (interlocked).
        True when the sequence takes every part out, a group counting as one rigid unit:
        its members leave together and are never separated from each other.
    remaining : tuple of str
        Parts that stay interlocked after `sequence` (empty when `translational`).
    rotation : (3, 3) float
        World = rotation @ design frame.
    validation : str
        Verdict of :func:`glare.verify.validate` on the true sequence: ``valid``,
        ``invalid``, ``error``, or ``skipped`` (no planner yet, or too many parts).
    up : (3,) float or None
        World direction against gravity, for families built to stand (design +z, kept up
        by a rotation about z only); None where the family has no up (random rotation).
    groups : tuple of tuple of str
        Parts that no translation separates from each other (riveted, interlinked) and
        that leave the assembly as one rigid unit, in one step of `sequence`.
    modules : tuple of tuple of str
        Parts fastened into one subassembly (a cartridge with its bearing and shaft); they
        can come apart, but belong together (the fasteners joining a module to the rest are
        not in it).
    stable_before : tuple of (str, str)
        Pairs (a, b): every gravity-stable assembly order places a before b (b rests on
        a). The family says which pairs it lists (:mod:`glare.generate.families.gravity`).
    """

    name: str
    family: str
    seed: int
    parts: tuple[GenPart, ...]
    meshes: dict
    relations: RelationalModel
    sequence: tuple[TruthStep, ...]
    translational: bool = True
    remaining: tuple[str, ...] = ()
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    validation: str = "skipped"
    up: np.ndarray | None = None
    groups: tuple[tuple[str, ...], ...] = ()
    modules: tuple[tuple[str, ...], ...] = ()
    stable_before: tuple[tuple[str, str], ...] = ()

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.parts]

    def assembly(self) -> Assembly:
        """The assembly as glare parts built from the generated meshes (no B-rep faces)."""
        parts = tuple(
            Part(name=p.name, vertices=self.meshes[p.name][0], triangles=self.meshes[p.name][1],
                 source=f"generated:{self.name}")
            for p in self.parts
        )
        return Assembly(self.name, parts, "mm", f"generated:{self.family}:{self.seed}")


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """(3, 3) rotation drawn uniformly (normalised Gaussian quaternion)."""
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def z_rotation(rng: np.random.Generator) -> np.ndarray:
    """(3, 3) rotation about +z by an angle drawn uniformly in [0, 2 pi): +z stays up."""
    angle = float(rng.uniform(0.0, 2.0 * np.pi))
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def plane_frame(normal: np.ndarray) -> np.ndarray:
    """(2, 3) float: two unit vectors spanning the plane of unit `normal`."""
    helper = np.eye(3)[int(np.argmin(np.abs(normal)))]
    u = np.cross(normal, helper)
    u /= np.linalg.norm(u)
    return np.array([u, np.cross(normal, u)])


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


@dataclass
class _Contact:
    kind: RelationType
    parts: tuple[str, str]
    point: np.ndarray
    direction: np.ndarray
    radius: float = float("nan")
    clearance: float = 0.0


class Builder:
    """Accumulates one design in its local frame; :meth:`build` places it in the world.

    Parameters
    ----------
    family : str
    seed : int
    rng : numpy.random.Generator
        The family draws its parameters from it; the world rotation comes last.
    """

    def __init__(self, family: str, seed: int, rng: np.random.Generator) -> None:
        self.family = family
        self.seed = int(seed)
        self.rng = rng
        self._shapes: dict[str, Shape] = {}
        self._cuts: dict[str, list[Shape]] = {}
        self._threaded: set[str] = set()
        self._contacts: list[_Contact] = []
        self._steps: list[tuple[str, np.ndarray, bool, tuple[str, ...]]] = []
        self._remaining: list[str] = []
        self._up = False
        self._groups: list[tuple[str, ...]] = []
        self._modules: list[tuple[str, ...]] = []
        self._before: list[tuple[str, str]] = []

    # -- description ---------------------------------------------------------------

    def add(self, name: str, shape: Shape, *, threaded: bool = False) -> str:
        """Add part `name` (unique) with its solid in the design frame."""
        if name in self._shapes:
            raise ValueError(f"generator bug: part {name!r} added twice")
        self._shapes[name] = shape
        self._cuts[name] = []
        if threaded:
            self._threaded.add(name)
        return name

    def cut(self, name: str, *tools: Shape) -> None:
        """Remove `tools` from part `name` (holes and pockets that other parts fill)."""
        self._cuts[name].extend(tools)

    def __contains__(self, name: str) -> bool:
        return name in self._shapes

    @property
    def part_count(self) -> int:
        return len(self._shapes)

    @property
    def groups(self) -> tuple[tuple[str, ...], ...]:
        """The groups declared so far (:meth:`group`)."""
        return tuple(self._groups)

    @property
    def threaded(self) -> frozenset:
        """Names of the parts added with ``threaded=True`` (fasteners)."""
        return frozenset(self._threaded)

    def congruent(self, a: str, b: str, point, normal) -> None:
        """Planar contact in the plane through `point` with `normal` pointing from b into a."""
        self._contacts.append(_Contact(RelationType.CONGRUENT, (a, b), np.asarray(point, float), _unit(normal)))

    def axial(self, shaft: str, hole: str, point, axis, radius: float, *, clearance: float = 0.0,
              screwed: bool = False) -> None:
        """`shaft` in a cylindrical hole of `hole`: axis through `point`, oriented the way the
        shaft leaves the hole; `radius` is the shaft's, `clearance` the radial gap."""
        kind = RelationType.SCREWED if screwed else RelationType.CONCENTRIC
        self._contacts.append(_Contact(kind, (shaft, hole), np.asarray(point, float), _unit(axis),
                                       float(radius), float(clearance)))

    def step(self, part: str, direction, *, twist: bool = False, parts=()) -> None:
        """Append the removal of `part` along `direction` (design frame) to the true sequence.

        With `parts`, the step moves them all as one rigid unit, `part` (grasped) first.
        """
        self._steps.append((part, _unit(direction), twist, (part,) + tuple(p for p in parts if p != part)))

    def stuck(self, *parts: str) -> None:
        """Mark `parts` as interlocked: no translation separates them."""
        self._remaining.extend(parts)

    # -- gravity -------------------------------------------------------------------

    def keep_up(self) -> None:
        """Keep design +z up in the world: :meth:`build` turns about z only and records `up`."""
        self._up = True

    def group(self, *parts: str) -> None:
        """Mark `parts` as one group: inseparable by translation, they leave as one unit."""
        self._groups.append(tuple(parts))

    def module(self, *parts: str) -> None:
        """Mark `parts` as one module: fastened together into a subassembly."""
        self._modules.append(tuple(parts))

    def before(self, a: str, b: str) -> None:
        """Gravity needs `a` placed before `b` in every stable assembly order."""
        if (a, b) not in self._before:
            self._before.append((a, b))

    def resting(self) -> list[tuple[str, str]]:
        """(support, part) for every declared planar contact whose normal is design +z:
        `part` lies on an upward face of `support`. In declaration order, without repeats."""
        pairs = []
        for c in self._contacts:
            if c.kind is RelationType.CONGRUENT and c.direction[2] > _FACING_COS:
                pair = (c.parts[1], c.parts[0])
                if pair not in pairs:
                    pairs.append(pair)
        return pairs

    # -- placement -----------------------------------------------------------------

    def build(self, name: str, *, rotation: np.ndarray | None = None) -> Generated:
        """Tessellate, measure the contact regions, rotate into the world.

        Parameters
        ----------
        name : str
        rotation : (3, 3) float, optional
            World rotation; drawn from the builder's generator when omitted (about z only
            after :meth:`keep_up`).

        Raises
        ------
        ValueError
            A generator bug: a group, module, pair or step names an unknown part, or a
            `rotation` given after :meth:`keep_up` tilts +z.
        """
        names = list(self._shapes)
        self._check_names()
        shapes = {n: Difference(self._shapes[n], tuple(self._cuts[n])) if self._cuts[n] else self._shapes[n]
                  for n in names}
        local = {n: manifold_arrays(to_manifold(shapes[n])) for n in names}
        if rotation is None:
            rotation = z_rotation(self.rng) if self._up else random_rotation(self.rng)
        rotation = np.asarray(rotation, dtype=np.float64)
        if self._up and not np.allclose(rotation[:, 2], (0.0, 0.0, 1.0), atol=1e-9):
            raise ValueError(f"generator bug: {self.family} keeps +z up, but the rotation takes it to "
                             f"{rotation[:, 2].round(6).tolist()}")
        self._polygons: dict = {}
        relations = [r for c in self._contacts for r in self._relations(c, local, rotation)]
        meshes = {n: (v @ rotation.T, f) for n, (v, f) in local.items()}
        steps, gone = [], set()
        for part, direction, twist, moved in self._steps:
            gone.update(moved)
            rest = [m for m in names if m not in gone]
            d = direction
            own = min(float((local[m][0] @ d).min()) for m in moved)
            others = max((float((local[m][0] @ d).max()) for m in rest), default=own)
            distance = max(others - own, 0.0) + 1.0
            steps.append(TruthStep(part, rotation @ d, twist, round(distance, 6), moved))
        world = rigid(rotation)
        parts = tuple(GenPart(n, Placed(shapes[n], world), n in self._threaded) for n in names)
        model = RelationalModel(tuple(relations), frozenset(self._threaded), units="mm")
        return Generated(
            name=name, family=self.family, seed=self.seed, parts=parts, meshes=meshes, relations=model,
            sequence=tuple(steps), translational=not self._remaining, remaining=tuple(self._remaining),
            rotation=rotation, up=rotation[:, 2].copy() if self._up else None, groups=tuple(self._groups),
            modules=tuple(self._modules), stable_before=tuple(self._before),
        )

    def _check_names(self) -> None:
        named = [("group", p) for g in self._groups for p in g] + [("module", p) for m in self._modules for p in m]
        named += [("stable_before pair", p) for pair in self._before for p in pair]
        named += [("step", p) for _, _, _, moved in self._steps for p in moved]
        unknown = sorted({f"{what} {p!r}" for what, p in named if p not in self._shapes})
        if unknown:
            raise ValueError(f"generator bug in {self.family}: unknown parts in " + ", ".join(unknown))

    def _relations(self, c: _Contact, local: dict, rotation: np.ndarray) -> list[Relation]:
        """The relations of one declared contact: one per separate planar overlap (the two
        strips beside a dovetail are two contacts), one per fit."""
        if c.kind is RelationType.CONGRUENT:
            pieces = self._planar_regions(c, local)
            found = [(Region(polygon=None if reg.polygon is None else reg.polygon @ rotation.T, area=reg.area),
                      origin, 0.0) for reg, origin in pieces]
        else:
            lo, hi = _axial_overlap(local[c.parts[0]], local[c.parts[1]], c.point, c.direction, c.radius,
                                    c.radius + c.clearance)
            origin = c.point + c.direction * ((lo + hi) / 2.0)
            area = float(2 * np.pi * c.radius * max(hi - lo, 0.0))
            found = [(Region(area=area, interval=(-(hi - lo) / 2.0, (hi - lo) / 2.0), radius=c.radius), origin,
                      c.clearance)]
        return [
            Relation(type=c.kind, parts=c.parts, origin=rotation @ origin, direction=rotation @ c.direction,
                     region=region, clearance=clearance, confidence=1.0, source=RelationSource.GEOMETRIC)
            for region, origin, clearance in found
        ]


    def _planar_regions(self, c: _Contact, local: dict) -> list[tuple[Region, np.ndarray]]:
        """Overlaps of a's faces facing -normal and b's facing +normal in the contact plane,
        one (region, centroid) per connected piece; one empty region when they do not meet."""
        normal = c.direction
        point = normal * float(normal @ c.point)  # canonical anchor: outlines are shared per plane
        frame = plane_frame(normal)
        # one plane of a part meets many others (a base plate): outline it once
        key = tuple(np.round(np.append(normal, normal @ point), 6))
        outlines = []
        for name, facing in ((c.parts[0], -normal), (c.parts[1], normal)):
            if (name, key, facing @ normal > 0) not in self._polygons:
                self._polygons[(name, key, facing @ normal > 0)] = _plane_polygon(local[name], point, normal, facing, frame)
            outlines.append(self._polygons[(name, key, facing @ normal > 0)])
        return _pieces(outlines[0].intersection(outlines[1]), point, frame)


def _triangle_normals(vertices: np.ndarray, triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    corners = vertices[triangles]
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    norm = np.linalg.norm(cross, axis=1)
    return cross / np.where(norm > 0, norm, 1.0)[:, None], corners


def _plane_polygon(mesh, point, normal, facing, frame):
    normals, corners = _triangle_normals(*mesh)
    on_plane = np.abs((corners - point) @ normal).max(axis=1) <= _PLANE_EPS * max(1.0, float(np.abs(point).max()))
    keep = on_plane & (normals @ facing >= _FACING_COS)
    if not keep.any():
        return shapely.Polygon()
    flat = (corners[keep] - point) @ frame.T
    return shapely.union_all(shapely.polygons(flat)).buffer(0)


def _pieces(overlap, point: np.ndarray, frame: np.ndarray) -> list[tuple[Region, np.ndarray]]:
    pieces = [overlap] if overlap.geom_type == "Polygon" else [
        g for g in getattr(overlap, "geoms", []) if g.geom_type == "Polygon"]
    # slivers from float rounding along shared edges are not contacts
    pieces = [g for g in pieces if g.area > 1e-6]
    if not pieces:
        return [(Region(area=0.0), point)]
    out = []
    for piece in pieces:
        ring = np.asarray(piece.exterior.coords)[:-1]
        centre = np.asarray(piece.centroid.coords[0])
        out.append((Region(polygon=point + ring @ frame, area=float(piece.area)), point + centre @ frame))
    return out


def _axial_overlap(mesh_shaft, mesh_hole, point, axis, r_shaft, r_hole) -> tuple[float, float]:
    """Axial interval (along `axis` from `point`) where both parts have vertices on their cylinders."""

    def span(vertices, radius):
        rel = vertices - point
        along = rel @ axis
        radial = np.linalg.norm(rel - np.outer(along, axis), axis=1)
        band = 0.05 * radius + 0.02
        on = np.abs(radial - radius) <= band
        if not on.any():
            return np.inf, -np.inf
        return float(along[on].min()), float(along[on].max())

    lo_s, hi_s = span(mesh_shaft[0], r_shaft)
    # the band also covers the circumscribed hole polygon, whose vertices lie at r / cos(pi / n)
    lo_h, hi_h = span(mesh_hole[0], r_hole)
    return max(lo_s, lo_h), min(hi_s, hi_h)
