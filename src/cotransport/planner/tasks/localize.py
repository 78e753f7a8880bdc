"""The "recognize own position" task: the paper's task (2), a sensing-only task.

Sec. III-A lists, among the tasks of a transport, "(2) recognizing own position by
measuring known landmarks", a task that needs only the "sensing" ability. Table I does not
detail it; the experiment of Sec. VI-B does it: the robot coming back to the object
"corrected its positioning error because of the dead reckoning by measuring the landmark
put on the handling object, and grasped the object at 72 s" (Fig. 12(e)).

Template: one required instance for each free robot that is not grasping, stands within
`sensor.range` of the object centre (the landmark is on the object) and has travelled more
than `localize.min_travel` metres since its last landmark fix (`RobotState.landmark_fixes`,
counted by the planner's Step 2), unless it has looked from where it stands for
`MAX_TRIES` cycles in a row without a fix (the mark is hidden from there). Its target
is the robot's own position, and that robot is its only taker (`TaskInstance.takers`:
another robot's reading fixes nothing; by distance alone the program once gave it to the
holder while the returning robot took a search part). C_config-task is 1; N_min = the
number of instances; term one cycle (the template generates it again until a fix arrives
or the robot grasps).

Motion planner: the sensing half only, the sensor turned to the object, where the
landmark is (`CommandPart(sensor_target=belief.object_position)`); the acting half stays
another task's (the approach of "handle").

Priority. Levels are relaxed "from the lower priority level until it becomes solvable"
(Sec. III-C): the largest P first, a whole level at once. With two robots the search
template asks for more one-shot parts than there are sensors, so level 1 (search) is
relaxed in most cycles; sharing it, this task's N_min row would be relaxed with it and the
returning robot's sensor would go to the heavier search weights, which is the failure this
task exists to fix. So `localize.priority` is 0, above the paper's three levels: its row is
the last to go. It can never make the program infeasible on its own: its instances are
sensing-only, at most one per free robot, and N_min equals their number, so a program
keeping only this row is always solvable; it takes at most the sensors of the robots that
need a fix, for one or a few cycles, while they walk back to the object.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from cotransport.driver import Point
from cotransport.geometry import distance
from cotransport.planner.belief import Belief, RobotState
from cotransport.planner.instances import Ability, TaskInstance
from cotransport.planner.tasks.base import (
    Assigned,
    Capabilities,
    CommandPart,
    Generated,
    Task,
    TaskParam,
    register_task,
)

#: Cycles in a row a robot may look for the landmark from one place without a fix; then
#: it is not asked again until it has moved (the mark is hidden from there: a required
#: instance that cannot be done would hold its sensor for ever).
MAX_TRIES = 3
MOVED = 0.1  # m


@register_task
class Localize(Task):
    """Task (2) of Sec. III-A, "recognizing own position by measuring known landmarks"."""

    name = "localize"
    ability = Ability.SENSE
    shared = True  # one instance per robot, whichever object it is near
    capabilities = Capabilities(letter="L")  # it never stops the object
    # Not in configs/paper.yaml: the paper does not detail this task.
    parameters = (
        # Above search's P = 1: see the module docstring.
        TaskParam("priority", "", int, (0, 1000), ">=0", default=0),
        TaskParam("C_surp", "", float, (None, 1e6), default=1.0),
        TaskParam("C_lack", "", float, (None, 1e6), default=1.0),
        # Metres walked (as dead-reckoned) before a robot asks for a new fix: with
        # odometry.drift 0.02 m/m the error's std. dev. after 1 m is 0.02 m, near the
        # +-25 mm a grasp can absorb (the ZEN hand's compliance, Sec. VI-A).
        TaskParam("min_travel", "m", float, (None, 1000.0), default=1.0),
    )

    def __init__(self, params: Any) -> None:
        super().__init__(params)
        # Robot id -> (its position at the last observe, metres walked since its last fix,
        # its fix count then).
        self._walk: dict[str, tuple[Point, float, int]] = {}
        # Robot id -> (where it stood, cycles in a row it looked from there without a fix).
        self._failed: dict[str, tuple[Point, int]] = {}
        self._asked: dict[str, int] = {}  # robot id -> fix count when last assigned

    def travelled(self, robot_id: str) -> float:
        """Metres walked by `robot_id` since its last landmark fix (0 if never seen)."""
        walk = self._walk.get(robot_id)
        return walk[1] if walk else 0.0

    def observe(self, belief: Belief) -> None:
        """After Step 2: add each robot's step since the last cycle; a new fix resets it."""
        for rid, robot in belief.robots.items():
            asked = self._asked.pop(rid, None)
            if asked is not None:
                if robot.landmark_fixes != asked:
                    self._failed.pop(rid, None)
                else:  # it looked and got no fix: the mark is hidden from there
                    where, n = self._failed.get(rid, (robot.position, 0))
                    near = distance(where, robot.position) <= MOVED
                    self._failed[rid] = (robot.position, n + 1 if near else 1)
            prev = self._walk.get(rid)
            if prev is None or robot.landmark_fixes != prev[2]:
                self._walk[rid] = (robot.position, 0.0, robot.landmark_fixes)
            else:
                step = distance(prev[0], robot.position)
                self._walk[rid] = (robot.position, prev[1] + step, prev[2])

    def needs_fix(self, belief: Belief, robot: RobotState) -> bool:
        """Not grasping, within sensor range of the landmark (the object centre), and
        walked more than `localize.min_travel` since its last fix."""
        failed = self._failed.get(robot.id)
        hidden = (failed is not None and failed[1] >= MAX_TRIES
                  and distance(failed[0], robot.position) <= MOVED)
        return (robot.base_free and not hidden
                and distance(robot.position, belief.object_position)
                <= float(self.params["sensor.range"])
                and self.travelled(robot.id) > float(self.param("min_travel")))

    def generate(self, belief: Belief, free: Sequence[RobotState]) -> Generated:
        """One required instance per free robot that needs a fix; target its own position."""
        instances = [
            TaskInstance(id=f"l{belief.cycle}-{r.id}", task=self.name, ability=self.ability,
                         priority=self.priority, required=True, target=r.position,
                         config_task=1.0, term="cycle", data={"robot": r.id},
                         takers=frozenset({r.id}))
            for r in free if self.needs_fix(belief, r)
        ]
        return Generated(instances=instances, n_min=len(instances))

    def plan(self, belief: Belief, assigned: Sequence[Assigned], moving: bool
             ) -> dict[str, CommandPart]:
        """Turn the assigned robot's sensor to the object, where the landmark is."""
        mine = [a for a in assigned if a.instance.task == self.name]
        for a in mine:
            self._asked[a.robot.id] = a.robot.landmark_fixes
        return {a.robot.id: CommandPart(sensor_target=belief.object_position) for a in mine}
