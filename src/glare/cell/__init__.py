"""The robot cell: its hands and the grasps they offer.

- :mod:`.tools`: the gripper, suction cup, screwdriver, socket and hexagon key of the cell file
  (``robot.toml``).
- :mod:`.grasps`: grasp candidates per part, and whether a hand can hold a removal.

The planner asks this package whether a step can be held; it never imports the planner.
Import the module you need (``from glare.cell.grasps import Holder``).
"""

__all__: list[str] = []
