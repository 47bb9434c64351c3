"""The Dockerfile, linted without a container engine (hadolint is not in
Debian): the checks that matter for this image, and `docker build` where an
engine exists."""

import os
import re
import shutil
import subprocess
import unittest

from ci_support import SOURCE_DIR

KNOWN = {"FROM", "RUN", "CMD", "LABEL", "EXPOSE", "ENV", "ADD", "COPY", "ENTRYPOINT", "VOLUME", "USER", "WORKDIR",
         "ARG", "ONBUILD", "STOPSIGNAL", "HEALTHCHECK", "SHELL"}


def instructions(text):
    """(instruction, arguments, line) with continuation lines joined and comments dropped."""
    out, buf, start = [], "", 0
    for n, line in enumerate(text.splitlines(), 1):
        if not buf and (not line.strip() or line.lstrip().startswith("#")):
            continue
        if not buf:
            start = n
        buf += line.rstrip("\\").rstrip() + " " if line.rstrip().endswith("\\") else line
        if not line.rstrip().endswith("\\"):
            word, _, rest = buf.strip().partition(" ")
            out.append((word.upper(), rest.strip(), start))
            buf = ""
    return out


class DockerfileTest(unittest.TestCase):
    def setUp(self):
        with open(os.path.join(SOURCE_DIR, "Dockerfile")) as f:
            self.text = f.read()
        self.ins = instructions(self.text)

    def test_lint(self):
        for word, args, line in self.ins:
            self.assertIn(word, KNOWN, f"Dockerfile:{line}: unknown instruction {word}")
            self.assertNotEqual(word, "ADD", f"Dockerfile:{line}: use COPY (ADD fetches URLs and unpacks archives)")
            if word == "RUN":
                self.assertNotRegex(args, r"curl[^|]*\|\s*(ba)?sh", f"Dockerfile:{line}: piping a download into a shell")
                if "apt-get install" in args:
                    self.assertIn("--no-install-recommends", args, f"Dockerfile:{line}")
                    self.assertIn("rm -rf /var/lib/apt/lists", args, f"Dockerfile:{line}")
                self.assertNotRegex(args, r"(^|\s)cd\s", f"Dockerfile:{line}: use WORKDIR instead of cd")
            if word == "WORKDIR":
                self.assertTrue(args.startswith("/"), f"Dockerfile:{line}: WORKDIR must be absolute")
            if word in ("ENTRYPOINT", "CMD"):
                self.assertTrue(args.startswith("["), f"Dockerfile:{line}: {word} in exec form")
        froms = [a for w, a, _ in self.ins if w == "FROM"]
        self.assertEqual(froms, ["debian:bookworm"])  # pinned to the release the packages come from
        self.assertEqual(self.ins[-1][0] in ("CMD", "ENTRYPOINT"), True)
        users = [a for w, a, _ in self.ins if w == "USER"]
        self.assertTrue(users and users[-1] != "root", "the image should not run as root by default")

    def test_same_packages_as_install_deps(self):
        runs = [a for w, a, _ in self.ins if w == "RUN"]
        self.assertTrue(any("bash /tmp/install-deps.sh" in r for r in runs))
        copies = [a for w, a, _ in self.ins if w == "COPY"]
        self.assertIn("scripts/install-deps.sh /tmp/install-deps.sh", copies)
        # The dependencies come before the sources: editing a .cpp keeps the package layer cached.
        order = [w + " " + a for w, a, _ in self.ins]
        self.assertLess(order.index("COPY scripts/install-deps.sh /tmp/install-deps.sh"), order.index("COPY . ."))

    def test_portable_release_build_and_install(self):
        build = " ".join(a for w, a, _ in self.ins if w == "RUN" and "cmake" in a)
        self.assertIn("-DCMAKE_BUILD_TYPE=Release", build)
        self.assertIn("-DDIFFEOCERT_NATIVE=OFF", build)
        self.assertIn("cmake --install", build)
        with open(os.path.join(SOURCE_DIR, ".dockerignore")) as f:
            ignored = f.read().split()
        self.assertIn("build/", ignored)

    def test_build_where_an_engine_exists(self):
        docker = shutil.which("docker") or shutil.which("podman")
        if not docker or subprocess.run([docker, "info"], capture_output=True).returncode != 0:
            self.skipTest("no container engine here: the Dockerfile was linted, not built")
        subprocess.run([docker, "build", "-t", "diffeocert:test", SOURCE_DIR], check=True)
        r = subprocess.run([docker, "run", "--rm", "diffeocert:test", "--version"], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0)


if __name__ == "__main__":
    unittest.main()
