"""Plans through a point cloud (or the built-in 0.5 m slot), verifies the plan, samples it
into numpy arrays and flies it closed loop.

    python3 examples/plan.py [map.pcd]      # with a cloud: start (0, 1, 1.5), goal (0, 7, 1.5)
"""
import sys

import numpy as np

import needle

if len(sys.argv) > 1:
    scene = needle.load_cloud(sys.argv[1], start=[0, 1, 1.5], goal=[0, 7, 1.5], resolution_m=0.1)
else:
    scene = needle.scenario("gap", gap_width_m=0.5)

plan = needle.plan(scene, options={"search": {"time_resolution_s": 0.02}})
if not plan.ok:
    sys.exit(f"{plan.status}: {plan.message}")
check = needle.verify(plan, scene)
s = plan.trajectory.sample(dt=0.01)
tilt = np.degrees(np.arccos(np.clip(1 - 2 * (s["q"][:, 1] ** 2 + s["q"][:, 2] ** 2), -1, 1)))
print(f"{plan.trajectory.duration_s:.2f} s in {plan.timing_ms['total']:.1f} ms; max tilt {tilt.max():.0f} deg, "
      f"max |omega| {np.linalg.norm(s['omega'], axis=1).max():.1f} rad/s; "
      f"verified {'ok' if check.ok else 'FAILED'} (clearance {check.min_clearance_m:.3f} m)")

flight = needle.fly(plan, scene)
error = np.linalg.norm(flight.log["p"] - flight.log["reference_p"], axis=1)
print(f"flown: {flight.status}, max tracking error {error.max():.3f} m, {flight.contact_count} contacts")
sys.exit(0 if check.ok else 3)
