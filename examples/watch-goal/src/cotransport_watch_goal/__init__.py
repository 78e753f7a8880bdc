"""A third-party task for cotransport: look at the goal before the object arrives there.

A task is a task template and a motion planner (Sec. II-A of Miyata et al. 2002). This
one is sensing only, like the paper's task (2), "recognizing own position by measuring
known landmarks" (Sec. III-A). Template: one instance a cycle whose target is the goal,
optional while the goal's cell has been seen within `watch_goal.fresh` seconds or the
object is farther than `watch_goal.near` metres from it, required otherwise (N_min = 1).
Motion planner: the sensor of the robot assigned it turns to the goal. It keeps the
object still ("stop_goal_unseen", ranked after the built-in statuses) while, near the
goal, the goal's cell is older than `watch_goal.fresh`.

`cotransport.tasks.check(WatchGoal)` runs it through the conformance check.
"""

from __future__ import annotations

from collections.abc import Sequence

from cotransport.tasks import (
    Ability,
    Assigned,
    Belief,
    Capabilities,
    CommandPart,
    Generated,
    RobotState,
    Task,
    TaskInstance,
    TaskParam,
    register_task,
)

STOP_GOAL_UNSEEN = "stop_goal_unseen"


@register_task
class WatchGoal(Task):
    """Look at the goal; near it, wait until it has been seen."""

    name = "watch_goal"
    ability = Ability.SENSE
    capabilities = Capabilities(letter="W", stops=((STOP_GOAL_UNSEEN, 50),))
    # Not in cotransport's configs/paper.yaml: each takes its default here.
    parameters = (
        TaskParam("priority", "", int, (1, 1000), ">0", default=1),
        TaskParam("C_surp", "", float, (None, 1e6), default=1.0),
        TaskParam("C_lack", "", float, (None, 1e6), default=4.0),
        TaskParam("near", "m", float, (None, 100.0), default=1.0),
        TaskParam("fresh", "s", float, (None, 1e6), default=30.0),
    )

    def goal_age(self, belief: Belief) -> float:
        """Seconds since the goal's cell of the timer grid was last seen (inf: never)."""
        timer = belief.timer
        i = min(timer.nx - 1, int(belief.goal[0] / timer.cell))
        j = min(timer.ny - 1, int(belief.goal[1] / timer.cell))
        return float(timer.age[i, j])

    def urgent(self, belief: Belief) -> bool:
        """Near the goal, and the goal not seen for `watch_goal.fresh` seconds."""
        ox, oy = belief.object_position
        gx, gy = belief.goal
        near = ((ox - gx) ** 2 + (oy - gy) ** 2) ** 0.5 <= float(self.param("near"))
        return near and self.goal_age(belief) > float(self.param("fresh"))

    def generate(self, belief: Belief, free: Sequence[RobotState]) -> Generated:
        if not free:
            return Generated([], 0)
        required = self.urgent(belief)
        instance = TaskInstance(id=f"w{belief.cycle}", task=self.name, ability=self.ability,
                                priority=self.priority, required=required,
                                target=belief.goal, config_task=1.0)
        return Generated([instance], 1 if required else 0)

    def stop_reason(self, belief: Belief, assigned: Sequence[Assigned]) -> str | None:
        self.stop_why = ""
        if self.urgent(belief):
            self.stop_why = "the goal has not been seen lately"
            return STOP_GOAL_UNSEEN
        return None

    def plan(self, belief: Belief, assigned: Sequence[Assigned], moving: bool
             ) -> dict[str, CommandPart]:
        return {a.robot.id: CommandPart(sensor_target=belief.goal) for a in assigned}
