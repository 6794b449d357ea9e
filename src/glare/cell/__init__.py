"""The robot cell: its hands, the grasps they offer, and the arm's program.

- :mod:`.tools`: the gripper, suction cup, screwdriver, socket and hexagon key of the cell file
  (``robot.toml``).
- :mod:`.grasps`: grasp candidates per part, and whether a hand can hold a removal.
- :mod:`.layout`: the arm's base, the put-down table and the fixture of ``--cell``.
- :mod:`.arm`: the URDF arm (Pinocchio kinematics and IK, coal link collisions).
- :mod:`.motion`: transfers (OMPL) and timing (TOPP-RA).
- :mod:`.putdown`: where each step's parts lie on the put-down table.
- :mod:`.task`: reach per step, re-fixturing and the robot program (``glare.task/1``).
- :mod:`.placement`: the side of the assembly the arm stands on.

The planner asks this package whether a step can be held; it never imports the planner.
Import the module you need (``from glare.cell.grasps import Holder``).
"""

__all__: list[str] = []
