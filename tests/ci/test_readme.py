"""The documentation's quick starts, run as written: docs/python.md (export a Flax
params tree, certify it, use the model on numpy arrays) with `restored` built
the way orbax restores the paper's checkpoint, docs/ci.md's gate command and
docs/commands.md's property-file command; the README's set-up commands; and
every relative link and image of README.md and docs/*.md, anchors included."""

import glob
import os
import re
import sys
import tempfile
import unittest

from ci_support import BINARY, SOURCE_DIR, bash

sys.path.insert(0, os.path.join(SOURCE_DIR, "python", "tests"))

# Pages another branch is writing: a link to one is checked once the page exists.
PENDING = {"docs/own-map.md"}

FENCE = re.compile(r"^(```|~~~)")
HEADING = re.compile(r"^(#{1,6}) +(.*?) *#*$")


def read(relpath):
    with open(os.path.join(SOURCE_DIR, relpath)) as f:
        return f.read()


def headings(text):
    """(line index, level, title) of the Markdown headings, fenced code left out."""
    out, fenced = [], False
    for i, line in enumerate(text.split("\n")):
        if FENCE.match(line):
            fenced = not fenced
        elif not fenced:
            m = HEADING.match(line)
            if m:
                out.append((i, len(m.group(1)), m.group(2)))
    return out


def section(relpath, name):
    """The text under the heading `name` of a page, up to the next heading of its level or above."""
    text = read(relpath)
    lines = text.split("\n")
    hs = headings(text)
    found = [(i, level) for i, level, title in hs if title == name]
    assert len(found) == 1, f"{relpath} has {len(found)} headings '{name}' (want one)"
    start, level = found[0]
    end = next((i for i, lv, _ in hs if i > start and lv <= level), len(lines))
    return "\n".join(lines[start + 1:end]) + "\n"


def blocks(text, lang):
    return re.findall(r"^```" + lang + r"\n(.*?)^```", text, re.S | re.M)


def slug(title):
    """GitHub's anchor for a heading: link targets and code marks dropped, lower case,
    punctuation removed, spaces as hyphens."""
    title = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", title)
    title = title.lower()
    title = re.sub(r"[^\w\- ]", "", title)
    return title.replace(" ", "-")


def anchors(text):
    seen, out = {}, set()
    for _, _, title in headings(text):
        s = slug(title)
        n = seen.get(s, 0)
        seen[s] = n + 1
        out.add(s if n == 0 else f"{s}-{n}")
    return out


def links(text):
    """(line number, target) of every Markdown link and image outside code."""
    out, fenced = [], False
    for no, line in enumerate(text.split("\n"), 1):
        if FENCE.match(line):
            fenced = not fenced
            continue
        if fenced:
            continue
        line = re.sub(r"`[^`]*`", "", line)
        for m in re.finditer(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)", line):
            out.append((no, m.group(1)))
    return out


def broken_links(relpath):
    """The links of one page that do not reach an existing file (and heading), as messages."""
    text = read(relpath)
    base = os.path.dirname(relpath)
    problems = []
    for no, target in links(text):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # https:, mailto:
            continue
        path, _, anchor = target.partition("#")
        dest = os.path.normpath(os.path.join(base, path)) if path else relpath
        full = os.path.join(SOURCE_DIR, dest)
        where = f"{relpath}:{no}: {target}"
        if not os.path.exists(full):
            if dest not in PENDING:
                problems.append(f"{where}: no file {dest}")
            continue
        if anchor:
            if not dest.endswith(".md") or os.path.isdir(full):
                problems.append(f"{where}: an anchor into {dest}, which is not a Markdown page")
            elif anchor not in anchors(read(dest)):
                problems.append(f"{where}: {dest} has no heading with anchor #{anchor}")
    return problems


def pages():
    docs = sorted(os.path.relpath(p, SOURCE_DIR) for p in glob.glob(os.path.join(SOURCE_DIR, "docs", "*.md")))
    return ["README.md"] + docs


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
    def test_python_page_runs(self):
        import numpy as np  # noqa: F401
        import support  # python/tests: reads safetensors with numpy only
        code = blocks(section("docs/python.md", "Python"), "python")
        self.assertEqual(len(code), 2, "docs/python.md's two examples")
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
                exec(compile(block, "docs/python.md", "exec"), scope)
        finally:
            os.chdir(cwd)
        cert = scope["cert"]
        self.assertEqual(cert["verdict"], "certified")
        self.assertAlmostEqual(cert["radius"], 2.4415724125931697, delta=1e-9)  # the high-coverage model's proof
        self.assertTrue(os.path.exists(os.path.join(d, "report.html")))
        self.assertEqual(scope["g"].shape, (2, 2))
        self.assertEqual(scope["J"].shape, (2, 2, 2))

    def test_ci_page_runs(self):
        commands = blocks(section("docs/ci.md", "CI"), "sh")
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
        text = section("docs/commands.md", "Property files")
        cmd = [c for c in blocks(text, "sh") if "--property" in c]
        self.assertEqual(len(cmd), 1)
        d = workspace()
        r = bash(cmd[0].replace("diffeocert certify", "build/cli/diffeocert certify"), cwd=d)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(os.path.exists(os.path.join(d, "report.html")))

    def test_readme_gives_the_two_set_up_commands(self):
        code = blocks(section("README.md", "Set-up (fresh Debian machine, as root)"), "sh")
        self.assertEqual(len(code), 1)
        commands = [line.split("#")[0].strip() for line in code[0].splitlines()]
        self.assertEqual(commands, ["bash scripts/run-corridor.sh", "bash scripts/test.sh"])

    def test_sweep_table_markers_are_where_the_sweep_script_writes(self):
        script = read("scripts/sweep-corridor.sh")
        page = re.search(r"^page=(\S+)$", script, re.M).group(1)
        begin = re.search(r"^begin='(.*)'$", script, re.M).group(1)
        end = re.search(r"^end='(.*)'$", script, re.M).group(1)
        lines = read(page).split("\n")
        self.assertEqual(lines.count(begin), 1, page)
        self.assertEqual(lines.count(end), 1, page)
        table = lines[lines.index(begin) + 1:lines.index(end)]
        self.assertTrue(table and all(line.startswith("|") for line in table), table)

    def test_every_link_reaches_a_file_and_heading(self):
        self.assertIn("docs/proofs.md", pages())
        problems = [p for page in pages() for p in broken_links(page)]
        self.assertEqual(problems, [], "\n".join(problems))

    def test_link_checker_catches_a_broken_link(self):
        # The checker itself: a page with a missing file, a missing anchor and a good link.
        d = tempfile.mkdtemp(prefix="diffeocert-links-")
        os.makedirs(os.path.join(d, "docs"))
        with open(os.path.join(d, "docs", "a.md"), "w") as f:
            f.write("# A page\n\n## Exit codes: 0, 1\n\n[ok](#exit-codes-0-1) [ok](../README.md)\n"
                    "[gone](missing.md) [no anchor](#exit-codes) ![img](../x.svg) `[in code](nowhere.md)`\n"
                    "```\n[fenced](nowhere.md)\n```\n")
        with open(os.path.join(d, "README.md"), "w") as f:
            f.write("# R\n")
        global SOURCE_DIR
        saved, SOURCE_DIR = SOURCE_DIR, d
        try:
            problems = broken_links("docs/a.md")
        finally:
            SOURCE_DIR = saved
        self.assertEqual(len(problems), 3, problems)
        self.assertIn("no file docs/missing.md", problems[0])
        self.assertIn("no heading with anchor #exit-codes", problems[1])
        self.assertIn("no file x.svg", problems[2])


if __name__ == "__main__":
    unittest.main()
