"""The README's quick starts, run as written: the Python section (export a Flax
params tree, certify it, use the model on numpy arrays) with `restored` built
the way orbax restores the paper's checkpoint, and the CI section's command."""

import os
import re
import sys
import tempfile
import unittest

from ci_support import BINARY, SOURCE_DIR, bash

sys.path.insert(0, os.path.join(SOURCE_DIR, "python", "tests"))


def section(name):
    with open(os.path.join(SOURCE_DIR, "README.md")) as f:
        text = f.read()
    m = re.search(r"^## " + re.escape(name) + r"\n(.*?)(?=^## )", text, re.S | re.M)
    assert m, f"README has no section '## {name}'"
    return m.group(1)


def blocks(text, lang):
    return re.findall(r"^```" + lang + r"\n(.*?)^```", text, re.S | re.M)


def workspace():
    """A temporary folder with the repository's examples and models, and the binary at build/cli."""
    d = tempfile.mkdtemp(prefix="diffeocert-readme-")
    for name in ("examples", "models"):
        os.symlink(os.path.join(SOURCE_DIR, name), os.path.join(d, name))
    os.makedirs(os.path.join(d, "build", "cli"))
    os.symlink(BINARY, os.path.join(d, "build", "cli", "diffeocert"))
    return d


try:
    import diffeocert  # noqa: F401  (the build tree's module, PYTHONPATH=build/python)
    HAVE_MODULE = True
except ImportError:
    HAVE_MODULE = False


class ReadmeTest(unittest.TestCase):
    @unittest.skipUnless(HAVE_MODULE, "the Python module was not built (pybind11-dev / python3-dev missing)")
    def test_python_section_runs(self):
        import numpy as np
        import support  # python/tests: reads safetensors with numpy only
        code = blocks(section("Python"), "python")
        self.assertEqual(len(code), 2, "the Python section's two examples")
        self.assertIn("export_flax(restored", code[0])
        # `restored`: the high-coverage corridor model's weights (its proof is pinned below) as the nested dict orbax restores.
        tensors, _ = support.read_safetensors(os.path.join(SOURCE_DIR, "models", "corridor-high-coverage.safetensors"))
        restored = support.nest(tensors)
        d = workspace()
        cwd = os.getcwd()
        os.chdir(d)
        try:
            scope = {"restored": restored}
            for block in code:
                exec(compile(block, "README.md", "exec"), scope)
        finally:
            os.chdir(cwd)
        cert = scope["cert"]
        self.assertEqual(cert["verdict"], "certified")
        self.assertAlmostEqual(cert["radius"], 2.4583233305480423, delta=1e-9)  # the high-coverage model's proof
        self.assertTrue(os.path.exists(os.path.join(d, "report.html")))
        self.assertEqual(scope["g"].shape, (2, 2))
        self.assertEqual(scope["J"].shape, (2, 2, 2))

    def test_ci_section_runs(self):
        commands = blocks(section("CI"), "sh")
        self.assertEqual(len(commands), 1)
        d = workspace()
        summary = os.path.join(d, "summary.md")
        r = bash(commands[0], cwd=d, env={"GITHUB_STEP_SUMMARY": summary})
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        for f in ("certificate.json", "report.html", "junit.xml", "summary.md", "figures/figure-world.svg"):
            self.assertTrue(os.path.exists(os.path.join(d, "diffeocert-reports", f)), f)
        with open(summary) as f:
            self.assertIn("CERTIFIED", f.read())

    def test_property_file_command_runs(self):
        text = section("Commands")
        cmd = [c for c in blocks(text, "sh") if "--property" in c]
        self.assertEqual(len(cmd), 1)
        d = workspace()
        r = bash(cmd[0].replace("diffeocert certify", "build/cli/diffeocert certify"), cwd=d)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(os.path.exists(os.path.join(d, "report.html")))


if __name__ == "__main__":
    unittest.main()
