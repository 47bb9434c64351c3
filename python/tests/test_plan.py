"""diffeocert.plan() against `diffeocert plan`: the same JSON (and the same CSV
and SVG bytes) for the same job, with a certificate and without; refusals with
the CLI's exit codes; notes through on_note."""

import os
import subprocess
import tempfile
import unittest

import diffeocert
import support

MODEL = os.path.join(support.SOURCE_DIR, "models", "corridor.safetensors")
CERTIFICATE = os.path.join(support.SOURCE_DIR, "examples", "corridor.certificate.json")


def cli(*args):
    """Runs `diffeocert plan ARGS --reproducible`; returns (exit code, stderr)."""
    r = subprocess.run([support.BINARY, "plan", *args, "--reproducible"], capture_output=True, text=True)
    return r.returncode, r.stderr


class PlanTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="diffeocert-plan-py-")

    def path(self, name, text=None):
        p = os.path.join(self.dir, name)
        if text is not None:
            with open(p, "w") as f:
                f.write(text)
        return p

    def test_certified_plan_equals_the_cli(self):
        code, _ = cli("--certificate", CERTIFICATE, "--model", MODEL, "--start", "-6,6", "--goal", "3,-1",
                      "--closed-loop", "--json", self.path("cli.json"), "--csv", self.path("cli.csv"),
                      "--svg", self.path("cli.svg"))
        self.assertEqual(code, 0)
        py = diffeocert.plan(CERTIFICATE, model=MODEL, start=(-6, 6), goal=(3, -1), closed_loop=True,
                             reproducible=True, csv=self.path("py.csv"), svg=self.path("py.svg"))
        self.assertEqual(py, support.read_json(self.path("cli.json")))
        self.assertEqual(py["safe_by"], "certificate")
        for ext in ("csv", "svg"):
            self.assertEqual(support.read_bytes(self.path("py." + ext)), support.read_bytes(self.path("cli." + ext)))

    def test_speed_limit_equals_the_cli(self):
        code, _ = cli("--certificate", CERTIFICATE, "--model", MODEL, "--start", "-6,6", "--goal", "3,-1",
                      "--speed-limit", "1", "--json", self.path("cli.json"))
        self.assertEqual(code, 0)
        py = diffeocert.plan(CERTIFICATE, model=MODEL, start=(-6, 6), goal=(3, -1), speed_limit=1.0,
                             reproducible=True)
        self.assertEqual(py, support.read_json(self.path("cli.json")))
        self.assertEqual(py["lambda"], 1.0)
        self.assertEqual(py["pairs"][0]["max_speed"], 1.0)
        self.assertGreaterEqual(py["pairs"][0]["arrival_time"], py["pairs"][0]["path_length"] * (1 - 1e-3))
        with self.assertRaisesRegex(ValueError, "speed_limit: must be a finite number > 0"):
            diffeocert.plan(CERTIFICATE, model=MODEL, start=(-6, 6), goal=(3, -1), speed_limit=0.0)

    def test_all_pairs_without_a_certificate_equal_the_cli(self):
        starts = self.path("starts.csv", "x,y\n0.5,0.2\n-0.3,0.1\n")
        goals = self.path("goals.json", '{"points": [[-0.3, 0.4], [0.4, -0.2]]}')
        code, _ = cli("--model", "shear", "--starts", starts, "--goals", goals, "--center", "0,0", "--radius", "1",
                      "--compare-gradient-flow", "--samples", "51", "--json", self.path("cli.json"))
        self.assertEqual(code, 0)
        py = diffeocert.plan(model="shear", starts=starts, goals=goals, center=(0, 0), radius=1.0,
                             compare_gradient_flow=True, samples=51, reproducible=True)
        self.assertEqual(py, support.read_json(self.path("cli.json")))
        self.assertEqual(py["summary"]["pairs"], 4)
        self.assertEqual(py["gradient_flow"]["gradient"]["status"], "violated")  # the paper's Fig. 5(b)

    def test_samples_outside_the_safe_set_as_the_cli(self):
        # (0, -6) is in the T's stem: the path starts outside the corridor (exit 1 in the CLI).
        code, err = cli("--model", MODEL, "--scenario", "corridor", "--start", "0,-6", "--goal", "0,6",
                        "--json", self.path("cli.json"))
        self.assertEqual(code, 1)
        self.assertIn("is outside the safe set corridor", err)
        py = diffeocert.plan(model=MODEL, scenario="corridor", start=(0, -6), goal=(0, 6), reproducible=True)
        self.assertEqual(py, support.read_json(self.path("cli.json")))
        self.assertEqual(py["safe_by"], "violated")

    def test_refusals_raise_with_the_exit_code(self):
        with self.assertRaises(diffeocert.Error) as e:
            diffeocert.plan(CERTIFICATE, model=MODEL, start=(0, -6), goal=(0, 6))
        self.assertEqual(e.exception.exit_code, 1)
        self.assertIn("outside the certified set X'", str(e.exception))
        with self.assertRaises(diffeocert.Error) as e:
            diffeocert.plan(start=(0, 0), goal=(1, 1))
        self.assertEqual(e.exception.exit_code, 64)
        with self.assertRaises(diffeocert.Error) as e:
            diffeocert.plan("/nonexistent/cert.json", start=(0, 0), goal=(1, 1))
        self.assertEqual(e.exception.exit_code, 66)
        # An option out of range: a ValueError naming the field, also an Error with the CLI's exit code 64.
        with self.assertRaisesRegex(ValueError, "plan: t_final must be a positive number, got -1") as e:
            diffeocert.plan(model=MODEL, scenario="corridor", start=(0, 6), goal=(1, 6), t_final=-1.0)
        self.assertIsInstance(e.exception, diffeocert.Error)
        self.assertIsInstance(e.exception, diffeocert.InvalidOptions)
        self.assertEqual(e.exception.exit_code, 64)

    def test_skipped_points_are_noted(self):
        starts = self.path("mixed.csv", "x,y\n-6,6\n0,-6\n")
        notes = []
        py = diffeocert.plan(CERTIFICATE, model=MODEL, starts=starts, goal=(0, 6), skip_outside=True,
                             reproducible=True, on_note=notes.append)
        self.assertEqual(py["summary"]["pairs"], 1)
        self.assertEqual(len(notes), 1)
        self.assertTrue(notes[0].startswith("skipped " + starts + ": point 1 (0, -6)"), notes[0])
        _, err = cli("--certificate", CERTIFICATE, "--model", MODEL, "--starts", starts, "--goal", "0,6",
                     "--skip-outside", "--json", self.path("cli.json"))
        self.assertIn("diffeocert plan: " + notes[0], err)
        self.assertEqual(py, support.read_json(self.path("cli.json")))


if __name__ == "__main__":
    unittest.main()
