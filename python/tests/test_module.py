"""The Python module on the same models as the CLI: eval / inverse on numpy
arrays against the test vectors, certify() against `diffeocert certify --json`,
errors with the CLI's exit codes, the GIL released in long calls, train()."""

import json
import os
import subprocess
import tempfile
import threading
import time
import unittest

import numpy as np

import diffeocert
import support

MODEL = os.path.join(support.SOURCE_DIR, "models", "corridor-high-coverage.safetensors")
CORRIDOR = os.path.join(support.SOURCE_DIR, "examples", "corridor.property.yaml")


def strip_timings(j):
    """The certificate without wall times (they differ between two runs)."""
    if isinstance(j, dict):
        return {k: strip_timings(v) for k, v in j.items() if k not in ("seconds", "created_utc")}
    if isinstance(j, list):
        return [strip_timings(v) for v in j]
    return j


class ModelTest(unittest.TestCase):
    def test_eval_matches_the_test_vector(self):
        expected = support.read_json(support.test_vector("tv_paper_size.json"))
        model = diffeocert.load_model(support.test_vector("tv_paper_size.safetensors"))
        self.assertEqual(model.dim, 2)
        self.assertEqual(model.kind, "bilipnet")
        self.assertEqual(model.architecture["units"], [128, 128, 128, 128])
        g, J = model.eval(np.array(expected["points"]))
        self.assertEqual(g.shape, (len(expected["points"]), 2))
        self.assertEqual(J.shape, (len(expected["points"]), 2, 2))
        np.testing.assert_allclose(g, expected["g"], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(J, expected["jacobian"], rtol=1e-9, atol=1e-12)
        g1, none = model.eval(np.array(expected["points"][0]), jacobian=False)  # one point, shape (2,)
        self.assertIsNone(none)
        np.testing.assert_allclose(g1[0], expected["g"][0], rtol=1e-9)

    def test_inverse_round_trip_and_stats(self):
        model = diffeocert.load_model(support.test_vector("tv_small.safetensors"))
        x = np.random.default_rng(0).uniform(0, 1, size=(200, 2))
        g, _ = model.eval(x, jacobian=False)
        back, stats = model.inverse(g, return_stats=True)
        np.testing.assert_allclose(back, x, atol=1e-11)
        self.assertEqual(stats["points"], 200)
        self.assertEqual(stats["unconverged"], 0)
        self.assertLess(stats["max_relative_residual"], 1e-12)

    def test_shear_map_has_its_exact_inverse(self):
        shear = diffeocert.load_model("shear")
        x = np.array([[0.3, -0.2], [1.1, 0.4]])
        g, J = shear.eval(x)
        h = 2 * np.sin(x[:, 0]) + np.cos(5 * x[:, 0]) - 3 * x[:, 0]
        np.testing.assert_allclose(g, np.c_[x[:, 0], h * x[:, 0] + x[:, 1]], rtol=1e-15)
        np.testing.assert_allclose(J[:, 0, 0], 1)
        np.testing.assert_allclose(J[:, 0, 1], 0)
        np.testing.assert_allclose(shear.inverse(g), x, atol=1e-12)

    def test_bad_input_raises_with_the_exit_code(self):
        with self.assertRaises(diffeocert.Error) as e:
            diffeocert.load_model("/nonexistent/m.safetensors")
        self.assertEqual(e.exception.exit_code, 66)
        self.assertIn("/nonexistent/m.safetensors", str(e.exception))
        with tempfile.NamedTemporaryFile(suffix=".safetensors", delete=False) as f:
            f.write(support.read_bytes(support.test_vector("tv_small.safetensors"))[:100])
        with self.assertRaises(diffeocert.Error) as e:
            diffeocert.load_model(f.name)
        self.assertEqual(e.exception.exit_code, 65)
        model = diffeocert.load_model(support.test_vector("tv_small.safetensors"))
        with self.assertRaisesRegex(ValueError, r"shape \(N, 2\)"):
            model.eval(np.zeros((3, 3)))
        with self.assertRaisesRegex(ValueError, "finite"):
            model.eval(np.array([[np.nan, 0.0]]))
        with self.assertRaises(diffeocert.Error) as e:
            diffeocert.certify(model)  # no safe set
        self.assertEqual(e.exception.exit_code, 64)


class CertifyTest(unittest.TestCase):
    def test_same_certificate_as_the_cli(self):
        d = tempfile.mkdtemp(prefix="diffeocert-py-")
        cli = os.path.join(d, "cli.json")
        subprocess.run([support.BINARY, "certify", "--model", MODEL, "--property", CORRIDOR, "--no-search",
                        "--json", cli, "--html", os.path.join(d, "cli.html")], check=True, stderr=subprocess.DEVNULL)
        py = diffeocert.certify(MODEL, property=CORRIDOR, search=False, html=os.path.join(d, "r.html"))
        self.assertEqual(strip_timings(py), strip_timings(support.read_json(cli)))
        self.assertEqual(py["schema"], "diffeocert.certificate/1")
        self.assertEqual(py["verdict"], "certified")
        self.assertIn("CERTIFIED", support.read_bytes(os.path.join(d, "r.html")).decode())

    def test_keywords_override_the_property_and_accept_geojson(self):
        model = diffeocert.load_model(MODEL)
        cert = diffeocert.certify(model, property=CORRIDOR, radius=3.0, search=False, coverage=False,
                                  local_bounds=False, figures=False)
        self.assertEqual(cert["verdict"], "violated")
        self.assertEqual(cert["radius"], 3.0)
        room = support.read_json(os.path.join(support.SOURCE_DIR, "examples", "room_with_pillar.geojson"))
        cert = diffeocert.certify(model, safe_set=room, center_point=(0, 6),
                                  normalization={"scale": 0.0625, "offset": 0.5}, search=False,
                                  local_bounds=False, figures=False, min_coverage=0.5)
        self.assertEqual(cert["safe_set"]["source"], "inline GeoJSON")
        self.assertEqual(cert["safe_set"]["area"], 252.0)
        self.assertIn("gate_min_coverage", cert["properties"])
        with self.assertRaisesRegex(ValueError, "radius"):
            diffeocert.certify(model, property=CORRIDOR, radius="huge")

    def test_certify_releases_the_gil(self):
        model = diffeocert.load_model(MODEL)
        result = {}
        def run():
            t0 = time.monotonic()
            result["cert"] = diffeocert.certify(model, property=CORRIDOR, search=False)
            result["seconds"] = time.monotonic() - t0
        worker = threading.Thread(target=run)
        ticks = 0
        worker.start()
        time.sleep(0.05)
        t0 = time.monotonic()
        while worker.is_alive():
            ticks += 1
        busy = time.monotonic() - t0
        worker.join()
        self.assertEqual(result["cert"]["verdict"], "certified")
        # With the GIL held through the proof this thread could not run at all meanwhile.
        self.assertGreater(busy, 0.1)
        self.assertGreater(ticks / busy, 10000, f"{ticks} loop iterations in {busy:.2f} s while certify ran")


    def test_certify_reports_progress_and_raises_what_the_callback_raised(self):
        updates = []
        cert = diffeocert.certify(MODEL, property=CORRIDOR, search=False, progress=updates.append)
        self.assertEqual(cert["verdict"], "certified")
        stages = {u["stage"] for u in updates}
        self.assertTrue(stages, "no progress update")
        # Every bound a stage reported of r* brackets the radius the certificate proved.
        r = cert["radius"]
        rstar = [u for u in updates if u.get("bound_name") == "r*"]
        self.assertTrue(rstar, stages)
        uppers = [u["upper_bound"] for u in rstar if "upper_bound" in u]
        for u in rstar:
            if "upper_bound" in u:  # r* is at least the proved radius
                self.assertGreaterEqual(u["upper_bound"], r * (1 - 1e-12), u)
            if "lower_bound" in u and uppers:  # and at most every upper bound
                self.assertLessEqual(u["lower_bound"], min(uppers) * (1 + 1e-12), u)
            if u["total"]:
                self.assertLessEqual(u["done"], u["total"], u)

        d = tempfile.mkdtemp(prefix="diffeocert-py-")
        out = os.path.join(d, "c.json")
        def fail(update):
            raise KeyError("stop " + update["stage"])
        with self.assertRaisesRegex(KeyError, "stop"):
            diffeocert.certify(MODEL, property=CORRIDOR, search=False, coverage=False, local_bounds=False,
                               progress=fail, json=out)
        self.assertFalse(os.path.exists(out), "a report written although the callback raised")


class TrainTest(unittest.TestCase):
    def test_train_writes_a_model_certify_reads(self):
        d = tempfile.mkdtemp(prefix="diffeocert-train-")
        config = support.read_json(os.path.join(support.SOURCE_DIR, "models", "corridor.train.json"))
        config.update({"depth": 2, "units": [8], "epochs": 3, "batch_size": 64, "coverage_every": 0, "threads": 1,
                       "log_every": 1})
        config["data"].update({"safe_samples": 200, "boundary_samples": 200, "outside_samples": 50,
                               "near_boundary_samples": 50})
        seen = []
        out = diffeocert.train(config, os.path.join(d, "m.safetensors"), progress=seen.append)
        self.assertEqual(out, os.path.join(d, "m.safetensors"))
        self.assertTrue(os.path.exists(out + ".log.jsonl"))
        self.assertEqual([e["epoch"] for e in seen], [1, 2, 3])
        self.assertTrue(all(np.isfinite(e["loss"]) for e in seen))
        model = diffeocert.load_model(out)
        self.assertEqual(model.architecture["depth"], 2)
        self.assertEqual(model.architecture["units"], [8])
        self.assertEqual(json.loads(model.metadata["diffeocert_train_config"])["epochs"], 3)
        cert = diffeocert.certify(model, safe_set="corridor", search=False, coverage=False, local_bounds=False,
                                  figures=False)
        self.assertIn(cert["verdict"], ("certified", "violated", "inconclusive"))
        self.assertGreater(cert["properties"]["boundary_clearance"]["lower_bound"], 0)
        with self.assertRaises(diffeocert.Error) as e:
            diffeocert.train(config, "/nonexistent/dir/m.safetensors")
        self.assertEqual(e.exception.exit_code, 64)  # the CLI's: train --out /nonexistent/dir/m.safetensors
        self.assertIn("directory /nonexistent/dir does not exist", str(e.exception))

    def test_own_map_gives_the_clis_model(self):
        # An L room with a pillar, no configuration: the own-map recipe, as
        # `diffeocert train --safe-set MAP --goal X,Y`; the same tensors and the
        # same recorded configuration as the CLI's for the same arguments.
        d = tempfile.mkdtemp(prefix="diffeocert-train-own-")
        room = os.path.join(d, "lroom.wkt")
        with open(room, "w") as f:
            f.write("POLYGON((0 0, 12 0, 12 5, 5 5, 5 12, 0 12, 0 0), (2 2, 3 2, 3 3, 2 3, 2 2))\n")
        py_out, cli_out = os.path.join(d, "py.safetensors"), os.path.join(d, "cli.safetensors")
        diffeocert.train(safe_set=room, goal=(1.5, 10.5), robot_radius=0.1, out=py_out, epochs=2, threads=1)
        r = subprocess.run([support.BINARY, "train", "--safe-set", room, "--goal", "1.5,10.5", "--robot-radius", "0.1",
                            "--epochs", "2", "--threads", "1", "--no-report", "--quiet", "--out", cli_out],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        (a, meta_a), (b, meta_b) = support.read_safetensors(py_out), support.read_safetensors(cli_out)
        self.assertEqual(sorted(a), sorted(b))
        for name in a:
            self.assertEqual(a[name].tobytes(), b[name].tobytes(), name)
        ca, cb = (json.loads(m["diffeocert_train_config"]) for m in (meta_a, meta_b))
        self.assertEqual(ca, cb)
        self.assertEqual(ca["label_power"], 0.5)  # the own-map recipe, not the corridor's defaults
        self.assertEqual(ca["robot_radius"], 0.1)
        self.assertEqual(ca["goal_world"], [1.5, 10.5])
        # Without a goal the map's extent is named, as by the CLI (exit 64).
        with self.assertRaises(diffeocert.Error) as e:
            diffeocert.train(safe_set=room, out=os.path.join(d, "x.safetensors"), epochs=1)
        self.assertEqual(e.exception.exit_code, 64)
        self.assertIn("needs --goal X,Y", str(e.exception))
        self.assertFalse(os.path.exists(os.path.join(d, "x.safetensors")))


if __name__ == "__main__":
    unittest.main()
