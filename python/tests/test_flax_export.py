"""export_flax: a Flax params tree (nested dicts, as orbax restores it) to the
users' safetensors layout, read back by load_model and checked against the
test vectors' expected outputs and an independent numpy forward pass."""

import json
import os
import tempfile
import unittest

import numpy as np

import diffeocert
import support


class FlaxExportTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="diffeocert-flax-")

    def path(self, name):
        return os.path.join(self.dir, name)

    def check_test_vector(self, name, tau_from_metadata=False):
        tensors, meta = support.read_safetensors(support.test_vector(name + ".safetensors"))
        tree = support.nest(tensors)  # {"params": {"BiLipBlock": {...}}}: what orbax restores
        self.assertIn("BiLipBlock", tree["params"])
        tau = float(meta["tau"]) if tau_from_metadata else None
        out = diffeocert.export_flax(tree, self.path(name + ".safetensors"), tau=tau)
        self.assertEqual(out, self.path(name + ".safetensors"))
        model = diffeocert.load_model(out)
        expected = support.read_json(support.test_vector(name + ".json"))
        points = np.array(expected["points"])
        g, J = model.eval(points)
        np.testing.assert_allclose(g, np.array(expected["g"]), rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(J, np.array(expected["jacobian"]), rtol=1e-9, atol=1e-12)
        arch = model.architecture
        self.assertEqual(arch["depth"], expected["depth"])
        self.assertEqual(arch["units"], expected["units"])
        self.assertAlmostEqual(arch["structural_mu"], expected["structural_mu"], delta=1e-12 * expected["structural_mu"])
        # The exported tensors are the input's float32 values, bit for bit.
        written, written_meta = support.read_safetensors(out)
        self.assertEqual(sorted(written), sorted(tensors))
        for k, v in tensors.items():
            self.assertEqual(written[k].dtype, np.float32)
            np.testing.assert_array_equal(written[k], v)
        self.assertEqual(written_meta["format"], "bilipnet")
        return model

    def test_small_test_vector_round_trips(self):
        self.check_test_vector("tv_small")

    def test_uneven_units_round_trip(self):
        self.check_test_vector("tv_uneven")

    def test_lognu_variant_needs_tau(self):
        tensors, _ = support.read_safetensors(support.test_vector("tv_lognu.safetensors"))
        with self.assertRaisesRegex(ValueError, "pass tau="):
            diffeocert.export_flax(support.nest(tensors), self.path("x.safetensors"))
        self.check_test_vector("tv_lognu", tau_from_metadata=True)

    def test_random_tree_matches_an_independent_forward_pass(self):
        rng = np.random.default_rng(7)
        for variant, tau in (("logmu-logtau", None), ("lognu-tau", 40.0)):
            block = support.random_block(rng, depth=3, units=(5, 7, 3), variant=variant)
            tree = {"params": {"BiLipBlock": block}}
            path = diffeocert.export_flax(tree, self.path(variant + ".safetensors"), tau=tau)
            model = diffeocert.load_model(path)
            x = rng.uniform(-1, 1, size=(50, 2))
            g, _ = model.eval(x, jacobian=False)
            np.testing.assert_allclose(g, support.reference_forward(block, x, tau=tau), rtol=1e-10, atol=1e-12)
            np.testing.assert_allclose(model.inverse(g), x, atol=1e-10)

    def test_levels_above_the_layers_do_not_matter(self):
        rng = np.random.default_rng(1)
        block = support.random_block(rng)
        x = rng.uniform(0, 1, size=(8, 2))
        outputs = []
        for i, tree in enumerate([{"params": {"BiLipBlock": block}}, {"BiLipBlock": block}, block,
                                  {"params": {"BiLipBlock": block}, "opt_state": {"count": 3}}]):
            if i == 3:  # a restored TrainState: only the BiLipNet is exported (one in the tree)
                tree = {"params": tree["params"], "step": np.array(10)}
            model = diffeocert.load_model(diffeocert.export_flax(tree, self.path(f"t{i}.safetensors")))
            outputs.append(model.eval(x, jacobian=False)[0])
            names = sorted(support.read_safetensors(self.path(f"t{i}.safetensors"))[0])
            self.assertTrue(all(n.startswith("params.BiLipBlock.") for n in names), names)
        for o in outputs[1:]:
            np.testing.assert_array_equal(o, outputs[0])

    def test_metadata_normalisation_and_goal_are_what_certify_uses(self):
        tensors, _ = support.read_safetensors(os.path.join(support.SOURCE_DIR, "models", "corridor-high-coverage.safetensors"))
        tree = support.nest(tensors)
        norm = diffeocert.normalization_from_range([-8, 8], [0, 1])
        self.assertEqual(norm, {"scale": 0.0625, "offset": 0.5})
        path = diffeocert.export_flax(tree, self.path("planner.safetensors"), normalization=norm, goal=(0, 6))
        meta = diffeocert.load_model(path).metadata
        self.assertEqual(json.loads(meta["normalization"]), {"scale": [0.0625], "offset": [0.5]})
        self.assertEqual(json.loads(meta["goal_world"]), [0.0, 6.0])
        wkt = "POLYGON ((-8 -8, -2 -8, -2 0, -4 0, -4 -4, -6 -4, -6 4, 6 4, 6 -4, 4 -4, 4 0, 2 0, 2 -8, 8 -8, 8 8, -8 8, -8 -8))"
        cert = diffeocert.certify(path, safe_set=wkt, search=False, coverage=False, local_bounds=False, figures=False)
        self.assertEqual(cert["normalization"]["source"], "model metadata")
        self.assertEqual(cert["center_point"], [0.0, 6.0])
        self.assertEqual(cert["verdict"], "certified")
        # The same float32 weights give the same proof as models/corridor-high-coverage.safetensors.
        self.assertAlmostEqual(cert["properties"]["boundary_clearance"]["lower_bound"], 2.4415724125931697, delta=1e-9)

    def test_bad_trees_are_errors_naming_the_path(self):
        block = support.random_block(np.random.default_rng(2))
        with self.assertRaisesRegex(ValueError, "no BiLipNet layers"):
            diffeocert.export_flax({"params": {"Dense_0": {"kernel": np.ones((2, 2))}}}, self.path("a.safetensors"))
        with self.assertRaisesRegex(ValueError, "several BiLipNets"):
            diffeocert.export_flax({"a": block, "b": block}, self.path("a.safetensors"))
        bad = {k: dict(v) for k, v in block.items()}
        bad["mon_0"]["kernel"] = np.ones(2)
        with self.assertRaisesRegex(ValueError, "BiLipBlock/mon_0/kernel: not a parameter of a mon layer|mon_0/kernel"):
            diffeocert.export_flax(bad, self.path("a.safetensors"))
        nan = {k: dict(v) for k, v in block.items()}
        nan["uni_1"]["W"] = np.array([[np.nan, 0], [0, 1]], dtype=np.float32)
        with self.assertRaisesRegex(ValueError, "uni_1/W: contains NaN or Inf"):
            diffeocert.export_flax(nan, self.path("a.safetensors"))
        with self.assertRaisesRegex(ValueError, "normalization"):
            diffeocert.export_flax(block, self.path("a.safetensors"), normalization={"scale": 0, "offset": 0})
        self.assertFalse(os.path.exists(self.path("a.safetensors")))  # nothing written

    def test_file_layout(self):
        path = diffeocert.write_safetensors(self.path("l.safetensors"),
                                            {"b": np.arange(3, dtype=np.float64), "a": np.ones((2, 2), np.float32)},
                                            {"k": "v"})
        raw = support.read_bytes(path)
        n = int.from_bytes(raw[:8], "little")
        self.assertEqual((8 + n) % 8, 0)  # data 8-byte aligned
        header = json.loads(raw[8:8 + n])
        self.assertEqual(header["a"], {"dtype": "F32", "shape": [2, 2], "data_offsets": [0, 16]})
        self.assertEqual(header["b"], {"dtype": "F64", "shape": [3], "data_offsets": [16, 40]})
        self.assertEqual(header["__metadata__"], {"k": "v"})
        self.assertEqual(len(raw), 8 + n + 40)
        self.assertEqual(np.frombuffer(raw[8 + n + 16:], "<f8").tolist(), [0.0, 1.0, 2.0])


if __name__ == "__main__":
    unittest.main()
