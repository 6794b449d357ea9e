"""Where things stand in the cell: the arm, the put-down table and the fixture, from the cell file.

The cell file is the ``robot.toml`` the optimiser reads (:mod:`glare.optimization.robot`) and
grasp planning reads (:mod:`glare.cell.tools`); this module reads its ``[cell]``, ``[arm]``,
``[putdown]`` and ``[fixture]`` tables. The shipped ``robot.toml`` documents every field.

Positions are in the file's ``units``. With ``[cell] frame = "assembly"`` they are
coordinates of the assembly's frame; with ``frame = "bounds"`` they are offsets from the
bottom centre of the assembly's bounding box (its lowest point along z, centred in x and y),
so one cell file fits any assembly: the shipped default is such a cell. :meth:`CellLayout.placed`
turns either into coordinates of one assembly, in its units.

The assembly's +z is up: the arm's base, the put-down table and the fixture stand on planes
normal to it.

In the ``bounds`` frame the whole cell may stand turned about the vertical through the
bottom centre in quarter turns (``turns``; :meth:`CellLayout.sides` gives all four), so the
arm faces another side of the assembly; ``[cell] choose_side`` lets the task take the side
from which the arm does most steps (:mod:`glare.cell.placement`).

Examples
--------
>>> layout = default_layout()
>>> layout.arm.model, layout.frame
('panda', 'bounds')
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from ..errors import ConfigError
from ..io.urdf import ARM_MODELS
from ..tolerances import MM_PER_UNIT
from .tools import read_cell_file, shipped_cell_file

__all__ = ["ArmPlacement", "Slab", "CellLayout", "footprint", "layout_from_dict", "load_layout", "default_layout"]

_FRAMES = ("assembly", "bounds")


@dataclass(frozen=True, slots=True)
class ArmPlacement:
    """The arm: which one, where its base stands, and how fast it may move.

    Attributes
    ----------
    model : str
        ``panda`` or ``ur5`` (:data:`glare.io.urdf.ARM_MODELS`).
    base : (3,) float
        The base frame's origin (the URDF's root), in the layout's frame and units.
    base_rpy_deg : (3,) float
        The base frame's roll, pitch and yaw about the cell's x, y and z (degrees, applied
        as ``Rz(yaw) Ry(pitch) Rx(roll)``); zeros stand the arm upright facing +x.
    max_velocity : tuple of float or None
        Joint speed limits, rad/s, one per joint; None takes the URDF's.
    max_acceleration : tuple of float or None
        Joint acceleration limits, rad/s²; None takes the manufacturer's
        (:attr:`glare.io.urdf.ArmDescription.max_acceleration`).
    home : tuple of float or None
        Joint configuration the arm starts and ends at, rad; None takes the model's ready pose.
    """

    model: str
    base: tuple[float, float, float]
    base_rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    max_velocity: tuple[float, ...] | None = None
    max_acceleration: tuple[float, ...] | None = None
    home: tuple[float, ...] | None = None

    @property
    def base_pose(self) -> np.ndarray:
        """(4, 4) float: the base frame in the layout's frame (translation in its units)."""
        roll, pitch, yaw = np.radians(self.base_rpy_deg)
        cx, sx, cy, sy, cz, sz = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
        rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
        ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
        rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
        pose = np.eye(4)
        pose[:3, :3] = rz @ ry @ rx
        pose[:3, 3] = self.base
        return pose


@dataclass(frozen=True, slots=True)
class Slab:
    """A box standing on the cell's floor plane: the put-down table or the fixture.

    Attributes
    ----------
    position : (3,) float
        Centre of its top face, in the layout's frame and units.
    size : (3,) float
        Extent along x, y and z; the box lies below `position`.
    """

    position: tuple[float, float, float]
    size: tuple[float, float, float]

    @property
    def center(self) -> np.ndarray:
        """(3,) float: the box's centre."""
        return np.asarray(self.position) - [0.0, 0.0, self.size[2] / 2.0]


@dataclass(frozen=True)
class CellLayout:
    """The arm, the put-down table and the fixture of a cell.

    Attributes
    ----------
    arm : ArmPlacement
    putdown : Slab
        The table parts are put down on (disassembly) and picked from (assembly): each part
        gets a feeder pose on its top face (:func:`glare.cell.putdown.put_down_layout`, which
        grows the table away from the assembly where the parts do not fit it as written).
    fixture : Slab
        The clamp the assembly stands on; the arm's links must clear it.
    gap : float
        Space between parts on the put-down table.
    frame : str
        ``assembly`` or ``bounds`` (see the module).
    long_side : bool
        With frame ``bounds``: the whole cell turns a quarter turn about the vertical through
        the bounds' bottom centre when the assembly is longer along x than along y, so the arm
        (written on the -x side, facing +x) faces the assembly's long side, and parts that
        leave along the long axis leave sideways to the arm instead of straight away from it.
    fixture_within : bool
        With frame ``bounds``: the fixture is no wider along x and y than the assembly's
        bounds (a clamp under the assembly, not a plate beyond it that a hand holding a part
        low from the side would meet).
    fixture_footprint : bool
        With frame ``bounds``: the fixture stands under what the assembly stands on (its
        points on its lowest plane, :meth:`placed`'s `footprint`), centred there and no wider:
        where no part rests, a hand may reach below the assembly's bottom.
    arm_standoff : float or None
        With frame ``bounds``: the arm's base stands this far from the assembly's near side
        (along the arm's facing, after the long-side turn) instead of at ``arm.base``'s x, so
        a deep assembly does not push its far side out of the arm's reach; the put-down table
        moves with the arm, and back where its edge towards the assembly would pass the near
        side (beside the assembly, the links that reach low there would meet it).
    putdown_clearance : float
        With `arm_standoff`: how far behind the near side the table's edge towards the
        assembly stays.
    turns : int
        With frame ``bounds``: quarter turns (counter-clockwise seen from above) of the whole
        cell about the vertical through the bounds' bottom centre, after `long_side`'s: 2
        stands the arm on the far side (:meth:`sides`).
    choose_side : bool
        With frame ``bounds``: plan on whichever of the four sides (:meth:`sides`) lets the
        arm do the most steps (:func:`glare.cell.placement.build_task_on_best_side`).
    units : str
        Unit of every position, size and gap here.
    source : str
    """

    arm: ArmPlacement
    putdown: Slab
    fixture: Slab
    gap: float = 10.0
    frame: str = "assembly"
    units: str = "mm"
    source: str = ""
    long_side: bool = False
    fixture_within: bool = False
    fixture_footprint: bool = False
    arm_standoff: float | None = None
    putdown_clearance: float = 0.0
    turns: int = 0
    choose_side: bool = False

    def sides(self) -> tuple["CellLayout", ...]:
        """With frame ``bounds``, the layout turned to face each of the assembly's four sides:
        itself first, then ``turns`` one, two and three more quarter turns; else itself alone."""
        if self.frame != "bounds":
            return (self,)
        return tuple(replace(self, turns=(self.turns + k) % 4) for k in range(4))

    def placed(self, bounds: np.ndarray, units: str, footprint: np.ndarray | None = None) -> "CellLayout":
        """The layout in an assembly's frame and units.

        Parameters
        ----------
        bounds : (2, 3) float
            The assembly's bounding box (min, max), in `units`.
        units : str
            The assembly's length unit.
        footprint : (2, 2) float or None
            The xy box (min, max) of the assembly's points on its lowest plane
            (:func:`footprint`), in `units`; None: the bounds' xy box.
        """
        k = MM_PER_UNIT[self.units] / MM_PER_UNIT[units]
        origin = np.zeros(3)
        quarter = 0
        if self.frame == "bounds":
            bounds = np.asarray(bounds, dtype=np.float64)
            origin = np.array([(bounds[0, 0] + bounds[1, 0]) / 2, (bounds[0, 1] + bounds[1, 1]) / 2, bounds[0, 2]])
            extent = bounds[1] - bounds[0]
            quarter = (int(self.long_side and extent[0] > extent[1]) + self.turns) % 4
        turn = quarter % 2 == 1
        shift = np.zeros(3)  # of the arm and the table, cell frame before the turn
        if self.frame == "bounds" and self.arm_standoff is not None:
            half_depth = (extent[1] if turn else extent[0]) / 2 / k
            shift[0] = -(half_depth + self.arm_standoff) - self.arm.base[0]
        c, s_ = [(1, 0), (0, 1), (-1, 0), (0, -1)][quarter]

        def point(p):
            p = np.asarray(p, dtype=np.float64)
            p = np.array([c * p[0] - s_ * p[1], s_ * p[0] + c * p[1], p[2]])  # quarter turns about +z
            return tuple(float(x) for x in origin + k * p)

        def slab(s: Slab) -> Slab:
            size = (s.size[1], s.size[0], s.size[2]) if turn else s.size
            return Slab(point(s.position), tuple(float(x) * k for x in size))

        rpy = self.arm.base_rpy_deg
        rpy = (rpy[0], rpy[1], rpy[2] + 90.0 * quarter)
        fixture = slab(self.fixture)
        if self.frame == "bounds" and self.fixture_within:
            fixture = Slab(fixture.position, (min(fixture.size[0], float(extent[0])),
                                              min(fixture.size[1], float(extent[1])), fixture.size[2]))
        if self.frame == "bounds" and self.fixture_footprint:
            box = bounds[:, :2] if footprint is None else np.asarray(footprint, dtype=np.float64)
            offset = np.asarray(fixture.position[:2]) - origin[:2]
            center = (box[0] + box[1]) / 2 + offset
            span = box[1] - box[0]
            fixture = Slab((float(center[0]), float(center[1]), fixture.position[2]),
                           (min(fixture.size[0], float(span[0])), min(fixture.size[1], float(span[1])),
                            fixture.size[2]))
        putdown = replace(self.putdown, position=tuple(np.asarray(self.putdown.position) + shift))
        if self.frame == "bounds" and self.arm_standoff is not None:
            # Not beside the assembly: its edge towards it `putdown_clearance` behind the near
            # side, so the links that reach low at the assembly do not meet it (the wrist of a
            # hand that holds a part low at the near side, along the assembly's long axis,
            # hangs over that edge), nor the assembly's parts the links that reach for the
            # table's front.
            front = putdown.position[0] + putdown.size[0] / 2 - (-half_depth - self.putdown_clearance)
            if front > 0:
                putdown = replace(putdown, position=(putdown.position[0] - front, *putdown.position[1:]))
        return replace(self, arm=replace(self.arm, base=point(np.asarray(self.arm.base) + shift), base_rpy_deg=rpy),
                       putdown=slab(putdown), fixture=fixture, gap=self.gap * k,
                       frame="assembly", units=units, long_side=False, fixture_within=False,
                       fixture_footprint=False, arm_standoff=None, putdown_clearance=0.0, turns=0,
                       choose_side=False)


def footprint(vertices: np.ndarray, floor: float, band: float) -> np.ndarray | None:
    """(2, 2) float or None: the xy box (min, max) of the points of `vertices` (v, 3) within
    `band` above `floor` (z), what they stand on; None where none is that low."""
    vertices = np.asarray(vertices, dtype=np.float64)
    low = vertices[vertices[:, 2] <= floor + band]
    if not len(low):
        return None
    return np.array([low[:, :2].min(axis=0), low[:, :2].max(axis=0)])


def _where(source: str, text: str) -> str:
    return f"{source}: {text}" if source else text


def _table(data: dict, name: str, source: str) -> dict:
    table = data.get(name)
    if not isinstance(table, dict):
        raise ConfigError(_where(source, f"missing table [{name}]; a cell needs [arm], [putdown] and [fixture] "
                                         "(see the shipped robot.toml)"))
    return table


def _numbers(table: dict, key: str, where: str, source: str, count: int | None = 3, *,
             positive: bool = False, required: bool = True):
    if key not in table:
        if required:
            raise ConfigError(_where(source, f"missing field {where}{key}"))
        return None
    value = table[key]
    ok = isinstance(value, list) and (count is None or len(value) == count) and len(value) > 0 and all(
        isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in value)
    if ok and positive:
        ok = all(x > 0 for x in value)
    if not ok:
        what = f"{count} numbers" if count else "a list of numbers"
        raise ConfigError(_where(source, f"{where}{key} must be {what}{' > 0' if positive else ''}, got {value!r}"))
    return tuple(float(x) for x in value)


def _joint_list(table: dict, key: str, n: int, model: str, source: str, *, positive: bool):
    values = _numbers(table, key, "arm.", source, None, positive=positive, required=False)
    if values is not None and len(values) != n:
        raise ConfigError(_where(source, f"arm.{key} has {len(values)} values but the {model} has {n} joints"))
    return values


def layout_from_dict(data: dict, source: str = "") -> CellLayout:
    """The :class:`CellLayout` of a parsed cell TOML document.

    Raises
    ------
    ConfigError
        For a missing table or field, an unknown arm model or frame, a size that is not
        positive, or a joint list of the wrong length. The message names the field.
    """
    if not isinstance(data, dict):
        raise ConfigError(_where(source, "a cell file must be a TOML table"))
    units = data.get("units")
    if units not in MM_PER_UNIT:
        raise ConfigError(_where(source, f"units {units!r} is not one of {sorted(MM_PER_UNIT)}"))
    frame = data.get("cell", {}).get("frame", "assembly")
    if frame not in _FRAMES:
        raise ConfigError(_where(source, f"cell.frame {frame!r} is not one of {list(_FRAMES)}"))
    long_side = data.get("cell", {}).get("long_side", False)
    if not isinstance(long_side, bool):
        raise ConfigError(_where(source, f"cell.long_side must be true or false, got {long_side!r}"))
    choose_side = data.get("cell", {}).get("choose_side", False)
    if not isinstance(choose_side, bool):
        raise ConfigError(_where(source, f"cell.choose_side must be true or false, got {choose_side!r}"))
    arm = _table(data, "arm", source)
    model = arm.get("model")
    if model not in ARM_MODELS:
        raise ConfigError(_where(source, f"arm.model {model!r} is not one of {sorted(ARM_MODELS)}"))
    n = len(ARM_MODELS[model].joints)
    placement = ArmPlacement(
        model=model,
        base=_numbers(arm, "base", "arm.", source),
        base_rpy_deg=_numbers(arm, "base_rpy_deg", "arm.", source, required=False) or (0.0, 0.0, 0.0),
        max_velocity=_joint_list(arm, "max_velocity", n, model, source, positive=True),
        max_acceleration=_joint_list(arm, "max_acceleration", n, model, source, positive=True),
        home=_joint_list(arm, "home", n, model, source, positive=False),
    )
    putdown, fixture = _table(data, "putdown", source), _table(data, "fixture", source)
    within = fixture.get("within_bounds", False)
    if not isinstance(within, bool):
        raise ConfigError(_where(source, f"fixture.within_bounds must be true or false, got {within!r}"))
    on_footprint = fixture.get("on_footprint", False)
    if not isinstance(on_footprint, bool):
        raise ConfigError(_where(source, f"fixture.on_footprint must be true or false, got {on_footprint!r}"))
    standoff = arm.get("standoff")
    if standoff is not None and (isinstance(standoff, bool) or not isinstance(standoff, (int, float))
                                 or not math.isfinite(standoff) or standoff < 0):
        raise ConfigError(_where(source, f"arm.standoff must be a number >= 0, got {standoff!r}"))
    clearance = putdown.get("clearance", 0.0)
    if isinstance(clearance, bool) or not isinstance(clearance, (int, float)) or not math.isfinite(clearance) \
            or clearance < 0:
        raise ConfigError(_where(source, f"putdown.clearance must be a number >= 0, got {clearance!r}"))
    gap = putdown.get("gap", 10.0)
    if isinstance(gap, bool) or not isinstance(gap, (int, float)) or not gap >= 0:
        raise ConfigError(_where(source, f"putdown.gap must be a number >= 0, got {gap!r}"))
    return CellLayout(
        arm=placement,
        putdown=Slab(_numbers(putdown, "position", "putdown.", source),
                     _numbers(putdown, "size", "putdown.", source, positive=True)),
        fixture=Slab(_numbers(fixture, "position", "fixture.", source),
                     _numbers(fixture, "size", "fixture.", source, positive=True)),
        gap=float(gap), frame=frame, units=units, source=source, long_side=long_side, fixture_within=within,
        fixture_footprint=on_footprint, arm_standoff=None if standoff is None else float(standoff),
        putdown_clearance=float(clearance), choose_side=choose_side,
    )


def load_layout(path) -> CellLayout:
    """The layout of a cell TOML file.

    Raises
    ------
    ConfigError
        If the file does not exist, is not TOML, or a field is missing or invalid.
    """
    return layout_from_dict(read_cell_file(path), str(path))


@lru_cache(maxsize=1)
def default_layout() -> CellLayout:
    """The layout of the shipped ``robot.toml``: a Panda beside the assembly (frame ``bounds``)."""
    return layout_from_dict(shipped_cell_file(), "robot.toml")
