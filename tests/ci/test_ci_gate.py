"""examples/ci-gate.sh: exit codes for a certified and a violated model, a fresh
output folder every run (no stale summary survives), the job summary, and a
summary that says why when the gate could not run."""

import json
import os
import tempfile
import unittest

from ci_support import BINARY, CORRIDOR, GATE, MODEL, bash


class CiGateTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="diffeocert-gate-")
        self.out = os.path.join(self.dir, "reports")
        self.summary = os.path.join(self.dir, "step-summary.md")
        # A property that asks for more than the model can give: r = 3 > r* = 2.458.
        self.violated = os.path.join(self.dir, "too-big.property.yaml")
        with open(CORRIDOR) as f:
            text = f.read().replace("radius: max", "radius: 3.0")
        with open(self.violated, "w") as f:
            f.write(text)

    def gate(self, model, prop, *flags, binary=BINARY):
        args = " ".join(["bash", GATE, "--out", self.out, *flags, model, prop, binary, "--", "--no-search"])
        return bash(args, cwd=self.dir, env={"GITHUB_STEP_SUMMARY": self.summary})

    def read(self, name):
        with open(os.path.join(self.out, name)) as f:
            return f.read()

    def test_violated_then_certified_then_broken(self):
        r = self.gate(MODEL, self.violated)
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertIn("ci-gate: VIOLATED", r.stdout)
        self.assertIn("VIOLATED", self.read("summary.md"))
        self.assertIn("<failure", self.read("junit.xml"))
        self.assertTrue(os.path.exists(os.path.join(self.out, "figures", "figure-leak.svg")))
        self.assertEqual(json.loads(self.read("certificate.json"))["verdict"], "violated")

        r = self.gate(MODEL, CORRIDOR)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("ci-gate: CERTIFIED", r.stdout)
        summary = self.read("summary.md")
        self.assertIn("CERTIFIED", summary)
        self.assertNotIn("VIOLATED", summary)  # nothing of the violated run survives
        self.assertNotIn("<failure", self.read("junit.xml"))
        self.assertFalse(os.path.exists(os.path.join(self.out, "figures", "figure-leak.svg")))
        for f in ("certificate.json", "report.html", "junit.xml", "summary.md", "certify.log",
                  "figures/figure-world.svg", "figures/figure-zspace.svg", "figures/figure-clearance.svg"):
            self.assertTrue(os.path.exists(os.path.join(self.out, f)), f)

        r = self.gate(os.path.join(self.dir, "missing.safetensors"), CORRIDOR)
        self.assertEqual(r.returncode, 66, r.stderr)
        summary = self.read("summary.md")
        self.assertIn("ERROR (exit 66)", summary)
        self.assertIn("missing.safetensors", summary)
        self.assertNotIn("CERTIFIED", summary)  # the certified run's summary is gone too
        self.assertFalse(os.path.exists(os.path.join(self.out, "junit.xml")))
        self.assertFalse(os.path.exists(os.path.join(self.out, "report.html")))

        # Every run appended its summary to the job summary, in order.
        with open(self.summary) as f:
            steps = f.read()
        self.assertLess(steps.index("VIOLATED"), steps.index("CERTIFIED"))
        self.assertLess(steps.index("CERTIFIED"), steps.index("ERROR (exit 66)"))

    def test_inconclusive_fails_unless_allowed(self):
        # --method search only falsifies: a radius it cannot refute is inconclusive.
        small = os.path.join(self.dir, "small.property.yaml")
        with open(CORRIDOR) as f:
            text = f.read().replace("radius: max", "radius: 0.5")
        with open(small, "w") as f:
            f.write(text + "method: search\n")
        r = self.gate(MODEL, small)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("INCONCLUSIVE", r.stdout)
        r = self.gate(MODEL, small, "--allow-inconclusive")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("allowed by --allow-inconclusive", r.stdout)

    def test_usage_and_missing_binary(self):
        r = bash(f"bash {GATE} only-one-argument", cwd=self.dir)
        self.assertEqual(r.returncode, 64)
        r = self.gate(MODEL, CORRIDOR, binary=os.path.join(self.dir, "no-such-binary"))
        self.assertEqual(r.returncode, 66)
        self.assertIn("not found", self.read("summary.md"))
        r = bash(f"bash {GATE} --out / {MODEL} {CORRIDOR} {BINARY}", cwd=self.dir)
        self.assertEqual(r.returncode, 64)  # refuses to empty /

    def test_default_output_folder_is_per_model(self):
        r = bash(f"bash {GATE} {MODEL} {CORRIDOR} {BINARY} -- --no-search --no-local-bounds", cwd=self.dir)
        self.assertEqual(r.returncode, 0, r.stderr)
        name = os.path.basename(MODEL)[: -len(".safetensors")]
        self.assertTrue(os.path.exists(os.path.join(self.dir, "diffeocert-reports", name, "junit.xml")))


if __name__ == "__main__":
    unittest.main()
