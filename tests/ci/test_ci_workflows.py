"""examples/ci/github-actions.yml and gitlab-ci.yml: valid YAML with the steps
docs/ci.md promises (Debian packages or the container, a build cache, the gate,
report.html as an artifact, JUnit published, the Markdown summary), and their
gate steps actually run, in a checkout laid out as the comments describe."""

import os
import re
import tempfile
import unittest

from ci_support import SOURCE_DIR, bash, fake_checkout

try:
    import yaml
except ImportError:  # python3-yaml comes with scripts/install-deps.sh
    yaml = None


def load(name):
    with open(os.path.join(SOURCE_DIR, "examples", "ci", name)) as f:
        return yaml.safe_load(f)


@unittest.skipIf(yaml is None, "python3-yaml is not installed (scripts/install-deps.sh installs it)")
class GithubActionsTest(unittest.TestCase):
    def setUp(self):
        self.wf = load("github-actions.yml")
        self.job = self.wf["jobs"]["certify"]
        self.steps = {s.get("name", s.get("uses")): s for s in self.job["steps"]}

    def test_structure(self):
        self.assertIn("push", self.wf[True] if True in self.wf else self.wf["on"])  # YAML 1.1 reads `on` as True
        self.assertEqual(self.job["container"], "debian:bookworm")
        self.assertIn("install-deps.sh", self.steps["Install diffeocert's dependencies (Debian packages)"]["run"])
        cache = self.steps["Cache the build folder"]
        self.assertTrue(cache["uses"].startswith("actions/cache@"))
        self.assertEqual(cache["with"]["path"], "${{ env.DIFFEOCERT_DIR }}/build")
        upload = self.steps["Upload the report"]
        self.assertTrue(upload["uses"].startswith("actions/upload-artifact@"))
        self.assertEqual(upload["if"], "always()")
        self.assertIn("diffeocert-reports/report.html", upload["with"]["path"])
        junit = self.steps["Publish the JUnit results"]
        self.assertEqual(junit["with"]["report_paths"], "diffeocert-reports/junit.xml")
        self.assertEqual(junit["if"], "always()")
        self.assertIn("ci-gate.sh", self.steps["Certify the model"]["run"])
        # The cached build must not be tuned to one runner's CPU.
        self.assertIn("-DDIFFEOCERT_NATIVE=OFF", self.steps["Build diffeocert"]["run"])

    def test_gate_step_runs(self):
        root, dc = fake_checkout(tempfile.mkdtemp(prefix="diffeocert-gha-"))
        summary = os.path.join(root, "summary.md")
        env = {k: str(v) for k, v in self.wf["env"].items()}
        env.update({"DIFFEOCERT_DIR": dc, "GITHUB_STEP_SUMMARY": summary})
        r = bash(self.steps["Certify the model"]["run"], cwd=root, env=env)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        for f in ("report.html", "junit.xml", "certificate.json", "figures/figure-world.svg"):
            self.assertTrue(os.path.exists(os.path.join(root, "diffeocert-reports", f)), f)
        with open(summary) as f:
            self.assertIn("## diffeocert: CERTIFIED for models/planner.safetensors", f.read())
        # A violated model fails the step.
        env["PROPERTY"] = os.path.join(root, "big.yaml")
        with open(os.path.join(root, "planner.property.yaml")) as f, open(env["PROPERTY"], "w") as g:
            g.write(f.read().replace("radius: max", "radius: 3.0"))
        r = bash(self.steps["Certify the model"]["run"], cwd=root, env=env)
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)


@unittest.skipIf(yaml is None, "python3-yaml is not installed (scripts/install-deps.sh installs it)")
class GitlabCiTest(unittest.TestCase):
    def setUp(self):
        self.ci = load("gitlab-ci.yml")
        self.job = self.ci["diffeocert"]

    def test_structure(self):
        self.assertEqual(self.job["image"], "debian:bookworm")
        self.assertEqual(self.job["cache"]["paths"], ["diffeocert/build/"])
        self.assertEqual(self.job["artifacts"]["when"], "always")
        self.assertIn("diffeocert-reports/report.html", self.job["artifacts"]["paths"])
        self.assertEqual(self.job["artifacts"]["reports"]["junit"], "diffeocert-reports/junit.xml")
        self.assertTrue(any("install-deps.sh" in line for line in self.job["script"]))
        self.assertTrue(any("cat diffeocert-reports/summary.md" in line for line in self.job["script"]))
        self.assertTrue(any(line.startswith("cmake -S") and "-DDIFFEOCERT_NATIVE=OFF" in line for line in self.job["script"]))

    def run_script(self, env):
        root, dc = fake_checkout(tempfile.mkdtemp(prefix="diffeocert-gl-"))
        lines = [l for l in self.job["script"] if not re.match(r"^(bash \"\$DIFFEOCERT_DIR/scripts|cmake )", l)]
        full = {k: str(v) for k, v in self.ci["variables"].items()}
        full.update({"DIFFEOCERT_DIR": dc})
        full.update(env)
        return root, bash("\n".join(lines), cwd=root, env=full)

    def test_gate_lines_run(self):
        root, r = self.run_script({})
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("## diffeocert: CERTIFIED for models/planner.safetensors", r.stdout)  # the summary in the log
        self.assertTrue(os.path.exists(os.path.join(root, "diffeocert-reports", "junit.xml")))
        root, r = self.run_script({"MODEL": "models/missing.safetensors"})
        self.assertEqual(r.returncode, 66, r.stdout + r.stderr)
        self.assertIn("ERROR (exit 66)", r.stdout)


if __name__ == "__main__":
    unittest.main()
