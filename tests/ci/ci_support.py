"""Paths for the CI-kit tests (set by CTest), and running shell snippets."""

import os
import subprocess

SOURCE_DIR = os.environ["DIFFEOCERT_SOURCE_DIR"]
BINARY = os.environ["DIFFEOCERT_BINARY"]
BUILD_DIR = os.environ.get("DIFFEOCERT_BUILD_DIR", "")
MODEL = os.path.join(SOURCE_DIR, "models", "corridor.safetensors")
CORRIDOR = os.path.join(SOURCE_DIR, "examples", "corridor.property.yaml")
GATE = os.path.join(SOURCE_DIR, "examples", "ci-gate.sh")


def bash(script, cwd, env=None, timeout=600):
    full = dict(os.environ)
    full.update(env or {})
    return subprocess.run(["bash", "-c", script], cwd=cwd, env=full, capture_output=True, text=True, timeout=timeout)


def fake_checkout(root):
    """A folder laid out like a user's repository with diffeocert as a submodule in ./diffeocert,
    its build tree holding the binary under test; returns (root, diffeocert dir)."""
    dc = os.path.join(root, "diffeocert")
    os.makedirs(os.path.join(dc, "build", "cli"))
    for name in ("examples", "scripts", "models"):
        os.symlink(os.path.join(SOURCE_DIR, name), os.path.join(dc, name))
    os.symlink(BINARY, os.path.join(dc, "build", "cli", "diffeocert"))
    os.makedirs(os.path.join(root, "models"))
    os.symlink(MODEL, os.path.join(root, "models", "planner.safetensors"))
    os.symlink(CORRIDOR, os.path.join(root, "planner.property.yaml"))
    return root, dc
