# Every parameter of cotransport, with its source and a one-line reason.
#
# source: "Table I", "Table II", "Sec. ..." where Miyata et al. (2002) fix the number;
# "open" where the paper leaves it open and we chose it (see docs/decisions.md).
# A scenario overrides any of these under `params:`, the CLI with `--set KEY=VALUE`.
# The type of an override must match the type of the default.

# --- the cycle --------------------------------------------------------------------------
cycle_s: {value: 3.0, unit: s, source: "Table II", reason: "sampling time of the host computer"}
physics_hz: {value: 60, unit: Hz, source: open, reason: "pymunk step rate; 0.2 m/s moves 3.3 mm a step, far below the 0.2 m robot radius, so nothing tunnels"}
goal_tolerance: {value: 0.15, unit: m, source: open, reason: "half a cycle's travel at handling speed (0.3 m / 2): the object stops within it"}
deadlock_cycles: {value: 40, unit: cycles, source: open, reason: "two simulated minutes with no motion, no new knowledge and no assignment change ends the run as deadlock"}
unheard_release_cycles: {value: 2, unit: cycles, source: open, reason: "Sec. II-A regards a robot that does not report as not existing; one bound to an indefinite instance (a displacing robot) and not heard for this many consecutive cycles is released from it, so the template can offer the instance to another; a single lost report is not enough"}
trace.motion_hz: {value: 2.0, unit: Hz, source: open, reason: "how often the trace samples the true poses within a cycle (truth.motion), for smooth replay in `cotransport view` and `--animate`; 0 turns it off. Rounded to a whole number of physics steps; at 2 Hz a sim1 cycle (4 robots) gains 0.69 kB, 13 % of its trace (docs/trace.md)"}

# --- the handling object (the truck) -------------------------------------------------
object.size: {value: [1.2, 0.6], unit: m, source: "Table II", reason: "a 1.2 x 0.6 m rectangle"}
object.mass: {value: 30.0, unit: kg, source: open, reason: "truck with its load; only the ratio to robot force matters"}
object.rolling_friction: {value: 20.0, unit: N, source: open, reason: "resistance of the truck's casters; one robot (max_force 60 N) can overcome it but the planner still requires two (Sec. VI-A)"}
object.grasp_positions: {value: [[0.3, 0.5], [-0.3, -0.5], [-0.3, 0.5], [0.3, -0.5]], unit: m, source: open, reason: "holes on the long sides, body frame: robot centre at half-width 0.3 + radius 0.2; four so that group A fills them all; listed so that two robots take diagonal holes"}
object.min_holders: {value: 2, unit: robots, source: "Sec. VI-A", reason: "at least two robots are needed for handling"}

# --- the robots (RIKEN ZEN) -------------------------------------------------------------
robot.radius: {value: 0.2, unit: m, source: "Table II", reason: "circle with a 0.2 m radius"}
robot.speed_alone: {value: 0.2, unit: m/s, source: "Table II", reason: "maximum speed running alone"}
robot.speed_handling: {value: 0.1, unit: m/s, source: "Table II", reason: "maximum speed handling; also the object's speed"}
robot.mass: {value: 20.0, unit: kg, source: open, reason: "ZEN base; only ratios to forces matter"}
robot.max_force: {value: 60.0, unit: N, source: open, reason: "drive force of the omnidirectional base: pushes a box (friction 0.5 x 5 kg x 9.81 = 24.5 N) but not a wall"}
robot.compliance: {value: 0.025, unit: m, source: "Sec. VI-A", reason: "stroke of the compliance unit of the ZEN hand, +-25 mm"}
robot.grasp_reach: {value: 0.06, unit: m, source: open, reason: "the stick slider finds the hole when the base is within this of the grasp position"}
robot.arrive_tolerance: {value: 0.03, unit: m, source: open, reason: "a waypoint counts as reached within 3 cm"}
robot.plan_horizon: {value: 6.0, unit: m, source: open, reason: "other robots are obstacles to a robot's own path within this distance of it: five cycles of two robots closing at robot.speed_alone (5 x 3 s x 2 x 0.2 m/s); one further away will have moved before it gets there, and every path is planned again next cycle (Sec. II-A, real time). The known obstacles and the objects count at any distance"}

# --- the sensor -------------------------------------------------------------------------
sensor.range: {value: 1.5, unit: m, source: "Table II", reason: "sector radius (the experiment's 2.0 m is set in its scenario)"}
sensor.angle_deg: {value: 20.0, unit: deg, source: "Table II", reason: "sector interior angle"}
sensor.shots_per_cycle: {value: 1, unit: shots, source: "Sec. VI-A", reason: "the head turns, then one image is captured and processed per cycle"}
sensor.position_noise: {value: 0.0, unit: m, source: open, reason: "std. dev. of a detection's position error; 0 in the simulations, on in the experiment"}
sensor.detect_fraction: {value: 0.05, unit: "", source: open, reason: "an obstacle is seen when this fraction of its outline (or 0.15 m, whichever is less) lies in the visible region: 0.1 m of a box, enough for the mark to be read"}
odometry.drift: {value: 0.0, unit: m/m, source: open, reason: "dead-reckoning error, a random walk: std. dev. after L metres is drift x sqrt(L x 1 m); 0 in the simulations, on in the experiment"}
sensor.partial_outlines: {value: false, unit: "", source: open, reason: "true: of an unmarked obstacle (a wall) the sensor measures only the part in its field, and the planner pieces its outline together; false: the whole footprint once seen (Sec. IV, robots detect obstacles' shape). Off by default: the planner does not yet cope with it as well (docs/robustness.md)"}
sensor.landmark_noise: {value: 0.0, unit: m, source: open, reason: "std. dev. of the landmark measurement on the object (pose and, over the object's length, heading); 0 in the noise-free simulations, 0.01 in the experiment: a known mark read at close range (Sec. VI-A), far better than an obstacle's shape"}
odometry.max_correction: {value: 0.3, unit: m, source: open, reason: "a landmark fix that would move a robot's estimate further than this is taken for a misreading and ignored"}
odometry.landmark_correction: {value: false, unit: "", source: "Sec. VI-B", reason: "correct the pose by measuring the landmark on the object when it is in view"}

# --- the world --------------------------------------------------------------------------
box.size: {value: [0.6, 0.4], unit: m, source: "Table II", reason: "the movable object, 0.6 (w) x 0.4 (d) m"}
box.mass: {value: 5.0, unit: kg, source: open, reason: "a light box one robot can push"}
box.friction: {value: 0.5, unit: "", source: open, reason: "floor friction coefficient of a box"}

# --- the group's knowledge --------------------------------------------------------------
grid.cell: {value: 0.2, unit: m, source: "Table II", reason: "division of work space for sensing, 0.2 x 0.2 m"}
merge_radius: {value: 0.35, unit: m, source: "Sec. VI-B", reason: "a detection whose centre lies within this of a known obstacle's centre is that obstacle (the area set around a detected object); under the 0.4 m box depth, so two boxes side by side stay two"}
removable_tolerance: {value: 0.1, unit: m, source: "Sec. V-A", reason: "an obstacle is removable when its whole outline fits in the box size plus this and is a rectangle (classed by size and shape)"}

# --- the assignment (Sec. III-C) -------------------------------------------------------
C0: {value: 100.0, unit: "", source: "Sec. III-C", reason: "weight of the task's dynamic priority"}
C1: {value: 1.0, unit: 1/m, source: "Sec. III-C", reason: "weight of the robot-instance distance"}
alpha_occluded: {value: 10.0, unit: "", source: "Table I", reason: "alpha when the way from the robot to the instance is occluded (1 otherwise)"}
solver_time_limit: {value: 10.0, unit: s, source: open, reason: "a safety net on the wall clock; the solver's work is bounded by iterations and nodes (planner.assignment.LP_ITERATIONS), so one seed gives one trace on any machine; past it the documented greedy fallback is used"}

# --- search around (Table I, Sec. IV-A) -------------------------------------------------
search.priority: {value: 1, unit: "", source: "Table I(d)", reason: "P = 1, the highest level"}
search.C_surp: {value: 1.0, unit: "", source: "Table I(e)", reason: "C_surp"}
search.C_lack: {value: 8.0, unit: "", source: "Table I(e)", reason: "C_lack"}
search.T_old: {value: 90.0, unit: s, source: open, reason: "30 cycles: a shot covers only 2-9 cells of the disc near its robot, so two robots need some 15 cycles to refresh the whole disc; shorter and the gray area regrows faster than it is searched (the bankruptcy of Sec. I-A.2)"}
search.R_s: {value: 1.6, unit: m, source: open, reason: "the limited area around the object: its half-diagonal 0.67 m plus a 0.9 m margin that a 0.3 m/cycle motion cannot outrun"}
search.bin_deg: {value: 15.0, unit: deg, source: open, reason: "radial histogram bin; 24 bins around the object"}
search.closing_bins: {value: 1, unit: bins, source: open, reason: "a one-bin gap between gray bins is closed (Fig. 4(b))"}
search.lookahead: {value: true, unit: "", source: "Table I(b)", reason: "N_max = N_min + N_freerob: optional look-ahead instances keep idle sensors useful"}
search.unit_cycles: {value: true, unit: "", source: open, reason: "C_config-task counts the timer in cycles (s / 3) to keep it on the scale of the other weights"}

# --- displace movable objects (Table I, Sec. IV-B) -------------------------------------
displace.priority: {value: 2, unit: "", source: "Table I(d)", reason: "P = 2"}
displace.C_surp: {value: 1.0, unit: "", source: "Table I(e)", reason: "C_surp"}
displace.C_lack: {value: 8.0, unit: "", source: "Table I(e)", reason: "C_lack"}
displace.R_c: {value: 2.5, unit: m, source: open, reason: "circle to consider around the object centre: a box found ahead is displaced while it is still 1.5 m or more clear of the formation, so the holders can keep moving"}
displace.stall_cycles: {value: 8, unit: cycles, source: "Sec. VI-B", reason: "the progress monitor the paper asks for: a robot no nearer the end of its push for this many cycles (24 s, longer than any approach here) gives the instance up"}
displace.clearance: {value: 0.15, unit: m, source: open, reason: "a box must end this far outside the object's swept area"}

# --- handle an object (Table I, Sec. IV-C) ---------------------------------------------
handle.priority: {value: 3, unit: "", source: "Table I(d)", reason: "P = 3, the lowest level"}
handle.C_surp: {value: 4.0, unit: "", source: "Table I(e)", reason: "C_surp"}
handle.C_lack: {value: 1.0, unit: "", source: "Table I(e)", reason: "C_lack"}
handle.n_min: {value: 2, unit: "", source: "Table I(b)", reason: "N_min = 2"}
handle.subgoal_clearance: {value: 0.3, unit: m, source: open, reason: "a subgoal keeps the object this far from the unremovable obstacle beside it"}
