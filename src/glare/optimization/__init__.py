"""Sequence optimisation: order a plan's steps for minimum robot time (paper section 3.3).

:func:`optimize` reorders a :class:`~glare.model.Plan` within its precedences
(:mod:`.precedence`) for the robot time of :mod:`.cost` under a robot model read from TOML
(:mod:`.robot`), exactly (:mod:`.exact`) or heuristically (:mod:`.heuristic`).
:func:`sequence_cost` prices a given order; ``optimize(..., method="nn")`` is the
nearest-neighbour baseline.
"""

from .cost import Instance, build_instance, clearance_distances, order_cost, sequence_cost, with_clearance
from .exact import lower_bound, solve_exact
from .heuristic import improve, local_search, nearest_neighbour
from .optimizer import METHODS, Solution, optimize, solve
from .precedence import precedence_matrix, respects
from .robot import Robot, default_robot, load_robot, robot_from_dict

__all__ = [
    "optimize", "solve", "Solution", "METHODS", "sequence_cost",
    "Instance", "build_instance", "order_cost", "clearance_distances", "with_clearance",
    "nearest_neighbour", "local_search", "improve", "solve_exact", "lower_bound",
    "precedence_matrix", "respects",
    "Robot", "load_robot", "robot_from_dict", "default_robot",
]
