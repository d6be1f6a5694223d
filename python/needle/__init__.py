"""needle: whole-body quadrotor planning through gaps narrower than the vehicle.

    import needle
    scene = needle.scenario("gap", gap_width_m=0.5)
    plan = needle.plan(scene, options={"search": {"time_resolution_s": 0.02}})
    s = plan.trajectory.sample(dt=0.01)      # dict of numpy arrays, one row per sample
    check = needle.verify(plan, scene)       # check.ok, check.min_clearance_m
    flight = needle.fly(plan, scene)         # flight.log: dict of numpy arrays

Arrays (float64, SI units, world frame unless said):
    Trajectory.sample / sample_at:
        t (n,) s; p, v, a, j (n, 3) m, m/s, m/s^2 (gravity not included), m/s^3;
        yaw (n,) rad, yaw_rate (n,) rad/s; q (n, 4) attitude, world from body, as w, x, y, z;
        omega (n, 3) body rates in the body frame, rad/s; thrust (n,) mass-normalised
        collective thrust |a + g e3|, m/s^2; singular (n,) bool, where flatness has no
        attitude (q is then the identity, omega and thrust 0).
    Flight.log (one row per control step):
        t (n,) s; reference_p, reference_v, reference_a (n, 3); reference_yaw (n,);
        p, v, a (n, 3) the true state; q (n, 4) w, x, y, z; omega (n, 3) rad/s;
        thrust_command (n,) m/s^2; rate_command (n, 3) rad/s; solve_us (n,) MPC solve time.

Errors: invalid input (an unknown option, a value out of range, a malformed file) raises
ValueError with the library's message, which names the field; a plan that finds no
trajectory is not an error: Plan.status says why ("no_path", "timeout", ...).
Planning, verification and flight release the GIL, and calls share no state, so threads
can plan at once.
"""

import json as _json

from . import _needle
from ._needle import BodyShape, Flight, Plan, Scenario, Segment, Trajectory, Verification, VehicleLimits

__all__ = [
    "BodyShape", "Flight", "Plan", "Scenario", "Segment", "Trajectory", "Verification", "VehicleLimits",
    "scenario", "scenario_names", "load_scenario", "load_cloud", "load_trajectory", "plan", "verify", "fly",
]


def scenario_names():
    """The built-in scenarios: forest, office, gap, window, aggressive."""
    return _needle.names()


def scenario(name, **parameters):
    """A built-in scenario; parameters as ScenarioParameters: seed, resolution_m,
    forest_obstacles, gap_width_m, window_angle_deg."""
    return _needle.generate(name, **parameters)


def load_scenario(path):
    """A scenario .yaml file: the world, and the body, limits and planner section it gives."""
    return _needle.load_scenario(str(path))


def load_cloud(path, start, goal, resolution_m=0.1, bounds=None):
    """A .pcd or .ply point cloud with start and goal (m); bounds [[xmin, ymin, zmin],
    [xmax, ymax, zmax]], default the cloud's box grown to hold start and goal."""
    return _needle.load_cloud(str(path), start, goal, resolution_m, bounds)


def load_trajectory(path):
    """A needle trajectory file (Trajectory.save, `needle plan --trajectory-out`):
    (Trajectory, start_yaw_rad)."""
    return _needle.load_trajectory(str(path))


def _limits(value, default):
    if value is None:
        return default
    if isinstance(value, VehicleLimits):
        return value
    limits = VehicleLimits()
    for key, number in dict(value).items():
        if key.startswith("_") or not hasattr(limits, key) or callable(getattr(limits, key)):
            raise ValueError(f"limits.{key}: unknown key")
        try:
            setattr(limits, key, number)
        except TypeError:
            raise ValueError(f"limits.{key}: must be a number") from None
    return limits


def _body(value, default):
    if value is None:
        return default
    if isinstance(value, BodyShape):
        return value
    rows = [list(row) for row in value] if hasattr(value[0], "__len__") else [list(value)]
    return BodyShape.from_array(rows)


def _options_yaml(options):
    if options is None:
        return ""
    if isinstance(options, str):
        return options
    return _json.dumps(options)  # JSON is YAML: the library's loader reads both


def plan(scene, options=None, method="needle", body=None, limits=None):
    """Plans from scene.start to scene.goal, both at rest.

    options: the planner options by name, as the `planner` section of a scenario file: a dict
    ({"search": {"time_resolution_s": 0.02}, "refine": False}) or YAML text; applied on top
    of the method's defaults and of the scenario file's own planner section.
    body: None (the scenario's), cuboid half-lengths (dx, dy, dz) in m, an (n, 3) array of
    convex-hull vertices, or a BodyShape. limits: None (the scenario's), a dict of
    VehicleLimits fields by name, or a VehicleLimits.
    """
    return _needle.plan(scene, method, _options_yaml(options), _body(body, scene.body), _limits(limits, scene.limits))


def verify(trajectory, scene, body=None, limits=None, start_yaw_rad=None):
    """The independent verifier on a Plan or a Trajectory against the scenario's ground
    truth (a bare cloud: its voxels). Body, limits and start yaw default to the plan's."""
    if isinstance(trajectory, Plan):
        body = trajectory.body if body is None else body
        limits = trajectory.limits if limits is None else limits
        start_yaw_rad = trajectory.start_yaw_rad if start_yaw_rad is None else start_yaw_rad
        trajectory = trajectory.trajectory
    return _needle.verify(trajectory, scene, _body(body, scene.body), _limits(limits, scene.limits),
                          0.0 if start_yaw_rad is None else start_yaw_rad)


def fly(trajectory, scene, start_yaw_rad=None, body=None, **options):
    """Flies a Plan or a Trajectory with the DF-MPC on the MuJoCo quadrotor (the default
    vehicle, its hull the body's box) in the scenario's world; options: control_rate_hz,
    settle_s, random_seed, disturbance_observer. Body and start yaw default to the plan's."""
    if isinstance(trajectory, Plan):
        body = trajectory.body if body is None else body
        start_yaw_rad = trajectory.start_yaw_rad if start_yaw_rad is None else start_yaw_rad
        trajectory = trajectory.trajectory
    return _needle.fly(scene, trajectory, 0.0 if start_yaw_rad is None else start_yaw_rad,
                       _body(body, scene.body), **options)
