"""The Python module against the C++ library on the same inputs, its arrays, its errors and
its threads.

The C++ side is the needle command line (NEEDLE_CLI, default `needle` in PATH) and, when
scripts/test_package.sh ran the examples, the trajectory plan_from_cloud wrote
(NEEDLE_EXAMPLE_CLOUD, NEEDLE_EXAMPLE_TRAJECTORY). Trajectory files print every double
exactly (shortest round trip), so equal plans compare equal to the bit.
"""

import json
import os
import shutil
import subprocess
import tempfile
import threading
import time
import unittest

import numpy as np

import needle

GAP = {"gap_width_m": 0.5}
CLOUD_START = [0.0, 1.0, 1.5]
CLOUD_GOAL = [0.0, 7.0, 1.5]


def cli():
    path = os.environ.get("NEEDLE_CLI") or shutil.which("needle")
    if not path:
        raise unittest.SkipTest("no needle command line (set NEEDLE_CLI)")
    return path


def run_cli(*args):
    done = subprocess.run([cli(), *args], capture_output=True, text=True, check=False)
    return done.returncode, done.stdout


def cli_plan(*args):
    """needle plan ... --json with the trajectory file it writes: (summary, trajectory)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "t.json")
        code, stdout = run_cli("plan", *args, "--trajectory-out", out, "--json")
        if code != 0:
            raise AssertionError(f"needle plan {' '.join(args)} exited {code}: {stdout}")
        with open(out) as f:
            return json.loads(stdout), json.load(f)


def assert_same_trajectory(test, trajectory, start_yaw_rad, file):
    test.assertEqual(start_yaw_rad, file["start_yaw_rad"])
    test.assertEqual(len(trajectory), len(file["segments"]))
    for i, (ours, theirs) in enumerate(zip(trajectory.segments, file["segments"])):
        test.assertEqual(ours.duration_s, theirs["duration_s"], f"segment {i}")
        test.assertEqual(ours.type, theirs["type"], f"segment {i}")
        np.testing.assert_array_equal(ours.coefficients, np.array(theirs["coefficients"]), f"segment {i}")
        np.testing.assert_array_equal(ours.yaw_coefficients, np.array(theirs["yaw_coefficients"]), f"segment {i}")


class MatchesCpp(unittest.TestCase):
    def test_plan_equals_the_command_lines(self):
        summary, file = cli_plan("gap", "--gap-width", "0.5")
        plan = needle.plan(needle.scenario("gap", **GAP))
        self.assertEqual(plan.status, summary["status"])
        assert_same_trajectory(self, plan.trajectory, plan.start_yaw_rad, file)

    def test_options_by_name_equal_the_command_lines_flags(self):
        _, file = cli_plan("gap", "--gap-width", "0.5", "--no-refine", "--res", "0.02")
        scene = needle.scenario("gap", **GAP)
        for options in ({"refine": False, "search": {"time_resolution_s": 0.02}},
                        "refine: false\nsearch: {time_resolution_s: 0.02}\n"):
            plan = needle.plan(scene, options=options)
            assert_same_trajectory(self, plan.trajectory, plan.start_yaw_rad, file)

    def test_a_saved_trajectory_loads_as_the_command_line_reads_it(self):
        scene = needle.scenario("gap", **GAP)
        plan = needle.plan(scene)
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "t.json")
            plan.trajectory.save(path, plan.start_yaw_rad)
            code, stdout = run_cli("verify", "gap", "--gap-width", "0.5", "-t", path, "--json")
            self.assertEqual(code, 0, stdout)
            self.assertEqual(json.loads(stdout)["verdict"], "safe")
            trajectory, start_yaw_rad = needle.load_trajectory(path)
            with open(path) as f:
                assert_same_trajectory(self, trajectory, start_yaw_rad, json.load(f))
            assert_same_trajectory(self, plan.trajectory, plan.start_yaw_rad, {
                "start_yaw_rad": start_yaw_rad,
                "segments": [{"duration_s": s.duration_s, "type": s.type, "coefficients": s.coefficients.tolist(),
                              "yaw_coefficients": s.yaw_coefficients.tolist()} for s in trajectory.segments]})

    def test_verification_equals_the_command_lines(self):
        summary, _ = cli_plan("gap", "--gap-width", "0.5")
        scene = needle.scenario("gap", **GAP)
        check = needle.verify(needle.plan(scene), scene)
        self.assertTrue(check.ok)
        self.assertEqual(check.ok, summary["verify"]["ok"])
        self.assertEqual(check.flyable, summary["verify"]["flyable"])
        self.assertAlmostEqual(check.min_clearance_m, summary["verify"]["min_clearance_m"], delta=1e-12)
        self.assertAlmostEqual(check.max_speed_mps, summary["max_speed_mps"], delta=1e-12)
        self.assertAlmostEqual(check.max_body_rate_radps, summary["max_body_rate_radps"], delta=1e-12)

    def test_plan_equals_plan_from_cloud(self):
        cloud = os.environ.get("NEEDLE_EXAMPLE_CLOUD")
        trajectory = os.environ.get("NEEDLE_EXAMPLE_TRAJECTORY")
        if not (cloud and trajectory):
            self.skipTest("set by scripts/test_package.sh after running examples/plan_from_cloud")
        with open(trajectory) as f:
            file = json.load(f)
        plan = needle.plan(needle.load_cloud(cloud, CLOUD_START, CLOUD_GOAL))
        self.assertTrue(plan.ok, plan.message)
        assert_same_trajectory(self, plan.trajectory, plan.start_yaw_rad, file)

    def test_flight_equals_the_command_lines(self):
        code, stdout = run_cli("fly", "gap", "--gap-width", "0.8", "--json")
        self.assertEqual(code, 0, stdout)
        summary = json.loads(stdout)
        scene = needle.scenario("gap", gap_width_m=0.8)
        flight = needle.fly(needle.plan(scene), scene)
        self.assertEqual(flight.status, summary["flight"]["status"])
        self.assertEqual(flight.contact_count, summary["contacts"]["count"])
        self.assertAlmostEqual(flight.position_rmse_m, summary["tracking"]["position_rmse_m"], delta=1e-12)
        self.assertAlmostEqual(flight.position_max_m, summary["tracking"]["position_max_m"], delta=1e-12)
        self.assertEqual(len(flight.log["t"]), summary["mpc"]["steps"])


class Arrays(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.scene = needle.scenario("gap", **GAP)
        cls.plan = needle.plan(cls.scene)

    def test_samples_have_the_documented_shapes(self):
        s = self.plan.trajectory.sample(dt=0.01)
        n = len(s["t"])
        self.assertEqual(s["t"][-1], self.plan.trajectory.duration_s)
        self.assertGreater(n, 100)
        shapes = {"t": (n,), "p": (n, 3), "v": (n, 3), "a": (n, 3), "j": (n, 3), "yaw": (n,), "yaw_rate": (n,),
                  "q": (n, 4), "omega": (n, 3), "thrust": (n,), "singular": (n,)}
        for key, shape in shapes.items():
            self.assertEqual(s[key].shape, shape, key)
        self.assertEqual(s["p"].dtype, np.float64)
        self.assertTrue(np.all(np.diff(s["t"]) > 0))

    def test_samples_are_the_flat_outputs_and_their_attitude(self):
        s = self.plan.trajectory.sample(dt=0.01)
        np.testing.assert_allclose(s["p"][0], self.scene.start, atol=1e-9)
        np.testing.assert_allclose(s["p"][-1], self.scene.goal, atol=1e-9)
        self.assertFalse(s["singular"].any())
        np.testing.assert_allclose(np.linalg.norm(s["q"], axis=1), 1.0, atol=1e-12)
        # Body z (the third column of R(q)) is the thrust direction a + g e3 (paper Eq. 3).
        w, x, y, z = s["q"].T
        body_z = np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], axis=1)
        thrust = s["a"] + np.array([0.0, 0.0, 9.81])
        np.testing.assert_allclose(body_z * s["thrust"][:, None], thrust, atol=1e-2)
        # v is the derivative of p (central differences on the 10 ms grid).
        t = s["t"][:-1]
        v_numeric = np.gradient(s["p"][:-1], t, axis=0)
        np.testing.assert_allclose(v_numeric[1:-1], s["v"][1:-2], atol=0.05)

    def test_sample_at_given_times(self):
        times = np.array([0.0, 0.5, self.plan.trajectory.duration_s])
        s = self.plan.trajectory.sample_at(times)
        np.testing.assert_array_equal(s["t"], times)
        self.assertEqual(s["p"].shape, (3, 3))

    def test_the_flight_log_has_the_documented_shapes(self):
        scene = needle.scenario("gap", gap_width_m=0.8)
        flight = needle.fly(needle.plan(scene), scene, settle_s=0.5)
        self.assertEqual(flight.status, "success")
        log = flight.log
        n = len(log["t"])
        self.assertGreater(n, 100)
        for key, columns in {"t": 0, "reference_p": 3, "reference_v": 3, "reference_a": 3, "reference_yaw": 0,
                             "p": 3, "v": 3, "a": 3, "q": 4, "omega": 3, "thrust_command": 0, "rate_command": 3,
                             "solve_us": 0}.items():
            self.assertEqual(log[key].shape, (n, columns) if columns else (n,), key)
        self.assertLess(np.abs(log["p"] - log["reference_p"]).max(), 0.2)


class InvalidInput(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.scene = needle.scenario("gap", **GAP)

    def assert_value_error(self, names, call, *args, **kwargs):
        with self.assertRaises(ValueError) as raised:
            call(*args, **kwargs)
        for name in names:
            self.assertIn(name, str(raised.exception))

    def test_an_unknown_option_names_it(self):
        self.assert_value_error(["planner.search.bogus", "unknown key"], needle.plan, self.scene,
                                options={"search": {"bogus": 1}})
        self.assert_value_error(["planner.meadow"], needle.plan, self.scene, options="meadow: 1")

    def test_an_option_out_of_range_names_it(self):
        self.assert_value_error(["search.time_resolution_s"], needle.plan, self.scene,
                                options={"search": {"time_resolution_s": -1}})
        self.assert_value_error(["planner.corridor.max_seed_length_m", "expected a number"], needle.plan, self.scene,
                                options={"corridor": {"max_seed_length_m": "long"}})

    def test_an_option_the_planner_derives_is_refused(self):
        self.assert_value_error(["search.pos_safe_distance_m", "set by the planner"], needle.plan, self.scene,
                                options={"search": {"pos_safe_distance_m": 0.3}})

    def test_a_limit_out_of_range_names_it(self):
        self.assert_value_error(["limits.max_velocity_mps"], needle.plan, self.scene, limits={"max_velocity_mps": -1})

    def test_an_unknown_limit_names_it(self):
        self.assert_value_error(["limits.max_speed"], needle.plan, self.scene, limits={"max_speed": 3})

    def test_a_bad_body_names_it(self):
        self.assert_value_error(["body"], needle.plan, self.scene, body=(0.3, -0.1, 0.1))

    def test_an_unknown_method_names_it(self):
        self.assert_value_error(["method", "base-c"], needle.plan, self.scene, method="base-c")

    def test_a_scenario_parameter_out_of_range_names_it(self):
        self.assert_value_error(["gap_width_m"], needle.scenario, "gap", gap_width_m=100.0)

    def test_an_unknown_scenario_names_it(self):
        self.assert_value_error(["meadow"], needle.scenario, "meadow")

    def test_a_missing_file_names_it(self):
        self.assert_value_error(["/nonexistent/scene.yaml"], needle.load_scenario, "/nonexistent/scene.yaml")
        self.assert_value_error(["/nonexistent/map.pcd"], needle.load_cloud, "/nonexistent/map.pcd", CLOUD_START,
                                CLOUD_GOAL)

    def test_a_bad_sampling_step_names_it(self):
        plan = needle.plan(self.scene)
        self.assert_value_error(["dt"], plan.trajectory.sample, dt=0.0)

    def test_a_start_outside_the_map_is_invalid(self):
        scene = needle.scenario("gap", **GAP)
        scene.start = [0.0, -5.0, 1.5]
        self.assert_value_error(["start"], needle.plan, scene)

    def test_no_path_is_a_status_not_an_error(self):
        plan = needle.plan(needle.scenario("gap", gap_width_m=0.3))
        self.assertFalse(plan.ok)
        self.assertNotEqual(plan.status, "success")
        self.assertTrue(plan.message)


class Threads(unittest.TestCase):
    def test_two_threads_plan_at_once_and_agree_with_one(self):
        # Plans of a few hundred ms, far inside every stage's time budget on a loaded machine.
        scenes = [needle.scenario("gap", gap_width_m=width) for width in (0.5, 0.65)]
        alone = [needle.plan(scene) for scene in scenes]
        spans, plans = [None, None], [None, None]

        def run(k):
            begin = time.monotonic()
            plans[k] = needle.plan(scenes[k])
            spans[k] = (begin, time.monotonic())

        threads = [threading.Thread(target=run, args=(k,)) for k in (0, 1)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        # The calls overlapped in time: neither held the GIL while it planned.
        self.assertLess(spans[1][0], spans[0][1])
        self.assertLess(spans[0][0], spans[1][1])
        for k in (0, 1):
            self.assertEqual(plans[k].status, alone[k].status)
            self.assertEqual(len(plans[k].trajectory), len(alone[k].trajectory))
            for ours, theirs in zip(plans[k].trajectory.segments, alone[k].trajectory.segments):
                np.testing.assert_array_equal(ours.coefficients, theirs.coefficients)


if __name__ == "__main__":
    unittest.main()
