"""The robot cost model: tools, tool rules, motion profiles, put-down places, from TOML.

The shipped default is ``robot.toml`` beside this module; :func:`load_robot` reads a user's
file with the same fields, and every field is required (a missing one is a
:class:`~glare.errors.ConfigError` naming it), so a typo never silently becomes a default.

Examples
--------
>>> robot = default_robot()
>>> sorted(robot.tools)
['gripper', 'hexkey', 'microcup', 'screwdriver', 'socket', 'suction']
>>> round(robot.transfer.time(1000.0), 3)   # 1 m at 500 mm/s, 2000 mm/s^2
2.25
"""

from __future__ import annotations

import fnmatch
import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from ..cell.tools import Cell, cell_from_dict, read_cell_file, shipped_cell_file
from ..errors import ConfigError
from ..model.plan import PrimitiveType, SDof, Step
from ..tolerances import MM_PER_UNIT

__all__ = [
    "FORMAT", "MotionProfile", "Tool", "ToolRule", "Robot", "load_robot", "robot_from_dict",
    "default_robot",
]

FORMAT = "glare.robot/1"


@dataclass(frozen=True, slots=True)
class MotionProfile:
    """A straight Cartesian move with a trapezoidal velocity profile.

    Attributes
    ----------
    speed : float
        Cruise speed, robot units/s (> 0).
    acceleration : float
        Acceleration and deceleration, robot units/s² (> 0).
    """

    speed: float
    acceleration: float

    def time(self, distance):
        """Duration of moves of `distance` (scalar or array, robot units), in s.

        Long moves accelerate, cruise and decelerate: ``d / v + v / a``; moves shorter
        than ``v² / a`` never reach `speed`: ``2 sqrt(d / a)``.
        """
        d = np.abs(np.asarray(distance, dtype=np.float64))
        v, a = self.speed, self.acceleration
        out = np.where(d >= v * v / a, d / v + v / a, 2.0 * np.sqrt(d / a))
        return float(out) if out.ndim == 0 else out


@dataclass(frozen=True, slots=True)
class Tool:
    """An end effector and its fixed times (s)."""

    name: str
    grasp_s: float
    release_s: float


@dataclass(frozen=True, slots=True)
class ToolRule:
    """``tool`` for steps with a `primitive`, an `sdof`, or a part name matching the glob `part`."""

    tool: str
    primitive: PrimitiveType | None = None
    sdof: SDof | None = None
    part: str | None = None

    def matches(self, step: Step) -> bool:
        if self.primitive is not None and not any(p.type == self.primitive for p in step.primitives):
            return False
        if self.sdof is not None and step.sdof != self.sdof:
            return False
        if self.part is not None and not fnmatch.fnmatchcase(step.part, self.part):
            return False
        return True


@dataclass(frozen=True)
class Robot:
    """Everything the optimizer needs to turn an order of steps into robot seconds.

    Attributes
    ----------
    units : str
        Length unit of every position, distance, speed and acceleration here.
    tool_change_s : float
        Seconds per tool change.
    initial_tool : str or None
        Tool mounted at the start; None means the first step's tool, for free.
    home : (3,) float
        Start position (and end position when `return_home`).
    return_home : bool
    tools : dict of str to Tool
    default_tool : str
    tool_rules : tuple of ToolRule
    approach, transfer, retract : MotionProfile
    approach_distance : float
        Standoff along the removal direction from which the final approach starts.
    twist_s_per_turn, default_turns : float
    refixture_s : float
        Seconds to turn the parts in place over and set them back on the cell's fixture
        (``[fixture] refixture_s``: a person or a turnover station; :mod:`glare.cell.task`).
    put_down : (3,) float or None
        The one put-down location, or None when a tray is used.
    tray : (k, 3) float or None
        Explicit tray slots, or None.
    tray_grid : (origin (3,), pitch (2,), columns int) or None
        A grid tray with as many rows as needed.
    source : str
        File it was read from.
    cell : Cell
        The hands of the tools that have a ``kind`` (:mod:`glare.cell.tools`), for grasps.
    """

    units: str
    tool_change_s: float
    initial_tool: str | None
    home: tuple[float, float, float]
    return_home: bool
    tools: dict[str, Tool]
    default_tool: str
    tool_rules: tuple[ToolRule, ...]
    approach: MotionProfile
    approach_distance: float
    transfer: MotionProfile
    retract: MotionProfile
    twist_s_per_turn: float
    default_turns: float
    refixture_s: float = 20.0
    put_down: tuple[float, float, float] | None = None
    tray: tuple[tuple[float, float, float], ...] | None = None
    tray_grid: tuple[tuple[float, float, float], tuple[float, float], int] | None = None
    source: str = ""
    cell: Cell = field(default_factory=Cell)

    def tool_for(self, step: Step) -> str:
        """The tool `step` needs on this robot (first matching rule, else the planner's, else the default)."""
        for rule in self.tool_rules:
            if rule.matches(step):
                return rule.tool
        return step.tool if step.tool in self.tools else self.default_tool

    def drop_positions(self, slots: np.ndarray) -> np.ndarray:
        """Put-down positions for tray slot numbers.

        Parameters
        ----------
        slots : (n,) int
            Slot of each part (its rank in the assembly's part list).

        Returns
        -------
        (n, 3) float
            Robot units.

        Raises
        ------
        ConfigError
            If an explicit tray has fewer poses than parts.
        """
        slots = np.asarray(slots, dtype=np.int64)
        if self.put_down is not None:
            return np.tile(np.asarray(self.put_down), (len(slots), 1))
        if self.tray is not None:
            poses = np.asarray(self.tray, dtype=np.float64)
            if len(slots) and slots.max() >= len(poses):
                raise ConfigError(
                    f"{self.source}: the tray has {len(poses)} poses but the plan puts down "
                    f"{slots.max() + 1} parts; add poses or use a grid tray (origin, pitch, columns)"
                )
            return poses[slots]
        origin, pitch, columns = self.tray_grid
        out = np.tile(np.asarray(origin, dtype=np.float64), (len(slots), 1))
        out[:, 0] += (slots % columns) * pitch[0]
        out[:, 1] += (slots // columns) * pitch[1]
        return out


def _where(source: str, key: str) -> str:
    return f"{source}: {key}" if source else key


def _get(table: dict, key: str, source: str, prefix: str = ""):
    name = f"{prefix}{key}"
    if not isinstance(table, dict):
        raise ConfigError(_where(source, f"{prefix.rstrip('.')} must be a table"))
    if key not in table:
        raise ConfigError(_where(source, f"missing field {name!r}; see the shipped robot.toml for every field"))
    return table[key]


def _number(table: dict, key: str, source: str, prefix: str = "", *, positive: bool = False) -> float:
    value = _get(table, key, source, prefix)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(_where(source, f"{prefix}{key} must be a number, got {value!r}"))
    if value < 0 or (positive and value == 0):
        bound = "> 0" if positive else ">= 0"
        raise ConfigError(_where(source, f"{prefix}{key} must be {bound}, got {value!r}"))
    return float(value)


def _point(value, name: str, source: str) -> tuple[float, float, float]:
    try:
        point = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        point = np.zeros(0)
    if point.shape != (3,) or not np.isfinite(point).all():
        raise ConfigError(_where(source, f"{name} must be a list of 3 numbers [x, y, z], got {value!r}"))
    return tuple(float(x) for x in point)


def _profile(table: dict, name: str, source: str) -> MotionProfile:
    section = _get(table, name, source, "motion.")
    prefix = f"motion.{name}."
    return MotionProfile(
        speed=_number(section, "speed", source, prefix, positive=True),
        acceleration=_number(section, "acceleration", source, prefix, positive=True),
    )


def _tool_name(name, tools: dict, field_name: str, source: str) -> str:
    if name not in tools:
        raise ConfigError(_where(
            source, f"{field_name} names unknown tool {name!r}; the robot's tools are {sorted(tools)} "
            "(add it under [tools.NAME] or fix the name)"
        ))
    return name


def _rule(raw, index: int, tools: dict, source: str) -> ToolRule:
    where = f"tool_rules[{index}]"
    if not isinstance(raw, dict):
        raise ConfigError(_where(source, f"{where} must be a table"))
    unknown = set(raw) - {"tool", "primitive", "sdof", "part"}
    if unknown:
        raise ConfigError(_where(source, f"{where} has unknown keys {sorted(unknown)}; use primitive, sdof, part, tool"))
    tool = _tool_name(_get(raw, "tool", source, f"{where}."), tools, f"{where}.tool", source)
    if not {"primitive", "sdof", "part"} & set(raw):
        raise ConfigError(_where(source, f"{where} matches nothing; give primitive, sdof or part"))
    try:
        primitive = None if "primitive" not in raw else PrimitiveType(raw["primitive"])
    except ValueError:
        raise ConfigError(_where(
            source, f"{where}.primitive {raw['primitive']!r} is not one of {[p.value for p in PrimitiveType]}"
        )) from None
    try:
        sdof = None if "sdof" not in raw else SDof(raw["sdof"])
    except ValueError:
        raise ConfigError(_where(source, f"{where}.sdof {raw['sdof']!r} is not one of {[s.value for s in SDof]}")) from None
    part = raw.get("part")
    if part is not None and not isinstance(part, str):
        raise ConfigError(_where(source, f"{where}.part must be a glob string, got {part!r}"))
    return ToolRule(tool=tool, primitive=primitive, sdof=sdof, part=part)


def _put_down(data: dict, source: str) -> dict:
    section = _get(data, "put_down", source)
    if not isinstance(section, dict) or ("location" in section) == ("tray" in section):
        raise ConfigError(_where(source, "put_down must have exactly one of 'location' or 'tray'"))
    if "location" in section:
        return {"put_down": _point(section["location"], "put_down.location", source)}
    tray = section["tray"]
    if not isinstance(tray, dict):
        raise ConfigError(_where(source, "put_down.tray must be a table"))
    if "poses" in tray:
        poses = tray["poses"]
        if not isinstance(poses, list) or not poses:
            raise ConfigError(_where(source, "put_down.tray.poses must be a non-empty list of [x, y, z]"))
        return {"tray": tuple(_point(p, f"put_down.tray.poses[{i}]", source) for i, p in enumerate(poses))}
    origin = _point(_get(tray, "origin", source, "put_down.tray."), "put_down.tray.origin", source)
    pitch = _get(tray, "pitch", source, "put_down.tray.")
    if (not isinstance(pitch, list) or len(pitch) != 2
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in pitch)):
        raise ConfigError(_where(source, f"put_down.tray.pitch must be [dx, dy], got {pitch!r}"))
    columns = _get(tray, "columns", source, "put_down.tray.")
    if isinstance(columns, bool) or not isinstance(columns, int) or columns < 1:
        raise ConfigError(_where(source, f"put_down.tray.columns must be a positive integer, got {columns!r}"))
    return {"tray_grid": (origin, (float(pitch[0]), float(pitch[1])), columns)}


def _refixture_s(data: dict, source: str) -> float:
    fixture = data.get("fixture", {})
    if not isinstance(fixture, dict):
        raise ConfigError(_where(source, "fixture must be a table ([fixture])"))
    if "refixture_s" not in fixture:
        return Robot.refixture_s
    return _number(fixture, "refixture_s", source, "fixture.")


def robot_from_dict(data: dict, source: str = "") -> Robot:
    """Validate a parsed robot TOML document and build the :class:`Robot`.

    Raises
    ------
    ConfigError
        For a missing field, a negative or zero speed, acceleration or time, an unknown
        tool, unit, primitive or sdof, or a malformed put-down place. The message names
        the field.
    """
    if not isinstance(data, dict):
        raise ConfigError(_where(source, "a robot file must be a TOML table"))
    if data.get("format", FORMAT) != FORMAT:
        raise ConfigError(_where(source, f"format is {data['format']!r}; this version reads {FORMAT!r}"))
    units = _get(data, "units", source)
    if units not in MM_PER_UNIT:
        raise ConfigError(_where(source, f"units {units!r} is not one of {sorted(MM_PER_UNIT)}"))
    raw_tools = _get(data, "tools", source)
    if not isinstance(raw_tools, dict) or not raw_tools:
        raise ConfigError(_where(source, "tools must define at least one [tools.NAME] table"))
    tools = {
        name: Tool(name, _number(t, "grasp_s", source, f"tools.{name}."), _number(t, "release_s", source, f"tools.{name}."))
        for name, t in raw_tools.items()
    }
    initial = data.get("initial_tool")
    motion = _get(data, "motion", source)
    approach = _get(motion, "approach", source, "motion.")
    twist = _get(data, "twist", source)
    rules = _get(data, "tool_rules", source)
    if not isinstance(rules, list):
        raise ConfigError(_where(source, "tool_rules must be an array of tables ([[tool_rules]])"))
    return_home = _get(data, "return_home", source)
    if not isinstance(return_home, bool):
        raise ConfigError(_where(source, f"return_home must be true or false, got {return_home!r}"))
    return Robot(
        units=units,
        tool_change_s=_number(data, "tool_change_s", source),
        initial_tool=None if initial is None else _tool_name(initial, tools, "initial_tool", source),
        home=_point(_get(data, "home", source), "home", source),
        return_home=return_home,
        tools=tools,
        default_tool=_tool_name(_get(data, "default_tool", source), tools, "default_tool", source),
        tool_rules=tuple(_rule(r, i, tools, source) for i, r in enumerate(rules)),
        approach=_profile(motion, "approach", source),
        approach_distance=_number(approach, "distance", source, "motion.approach."),
        transfer=_profile(motion, "transfer", source),
        retract=_profile(motion, "retract", source),
        twist_s_per_turn=_number(twist, "s_per_turn", source, "twist."),
        default_turns=_number(twist, "default_turns", source, "twist."),
        refixture_s=_refixture_s(data, source),
        source=source,
        cell=cell_from_dict(data, source),
        **_put_down(data, source),
    )


def load_robot(path) -> Robot:
    """Read a robot TOML file (format ``glare.robot/1``; the shipped ``robot.toml`` documents it).

    Raises
    ------
    ConfigError
        If the file does not exist, is not TOML, or a field is missing or invalid.
    """
    return robot_from_dict(read_cell_file(path, "robot file"), str(path))


@lru_cache(maxsize=1)
def default_robot() -> Robot:
    """The shipped ``robot.toml``."""
    return robot_from_dict(shipped_cell_file(), "robot.toml")
