"""The committed golden vectors: small, consistent with their ONNX files, reproducible."""

import json
import os
import tempfile
import unittest

import _support
import numpy as np
import onnx
from onnx import numpy_helper

from omniadapt.onnx_numpy import OnnxNumpy

GOLDEN = _support.GOLDEN_DIR


def load(name):
    return np.load(os.path.join(GOLDEN, name))


def assert_within(test, got, expected, what):
    err = float(np.abs(got - expected).max())
    test.assertLessEqual(err, 1e-4 * max(1.0, float(np.abs(expected).max())), what)


class GoldenTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        with open(os.path.join(GOLDEN, "manifest.json")) as f:
            cls.manifest = json.load(f)

    def test_files_small_and_as_listed(self):
        total = sum(os.path.getsize(os.path.join(GOLDEN, f)) for f in os.listdir(GOLDEN))
        self.assertLess(total, 2 * 1024 * 1024)
        for name, info in self.manifest["files"].items():
            a = load(name)
            self.assertEqual((str(a.dtype), list(a.shape)), (info["dtype"], info["shape"]), name)
        for v in self.manifest["variants"].values():
            onnx.checker.check_model(os.path.join(GOLDEN, v["onnx"]))

    def test_onnx_reproduces_outputs(self):
        images, qpos = load("images.npy"), load("qpos.npy")
        for variant in ("act", "hit"):
            path = os.path.join(GOLDEN, f"{variant}.onnx")
            ev = OnnxNumpy(path)
            for k in range(2):
                out = ev.run({"images": images, "qpos": qpos, "task": load(f"task_{k}.npy")})
                assert_within(self, out["actions"], load(f"{variant}_task{k}_actions.npy"), f"{variant} task {k}")
                assert_within(self, out["spatial_attention"],
                              load(f"{variant}_task{k}_spatial_attention.npy"), f"{variant} attention {k}")
            out = OnnxNumpy(path, task_embedding=load("unseen_embedding.npy")).run(
                {"images": images, "qpos": qpos, "task": load("task_0.npy")})
            assert_within(self, out["actions"], load(f"{variant}_unseen_actions.npy"), f"{variant} unseen")
            adapt = OnnxNumpy(path, dabn_mode="adapt")
            expected = load(f"{variant}_adapt_actions.npy")
            for s, frame in enumerate(load("adapt_images.npy")):
                out = adapt.run({"images": frame, "qpos": qpos, "task": load("task_0.npy")})
                assert_within(self, out["actions"], expected[s], f"{variant} adapt run {s}")
            adapt.dabn_mode = "freeze"
            out = adapt.run({"images": images, "qpos": qpos, "task": load("task_0.npy")})
            assert_within(self, out["actions"], load(f"{variant}_after_adapt_actions.npy"), f"{variant} after adapt")

    def test_regeneration_is_deterministic(self):
        from omniadapt.golden import generate
        with tempfile.TemporaryDirectory() as d:
            manifest = generate(d)
            self.assertEqual(sorted(manifest["files"]), sorted(self.manifest["files"]))
            for name in manifest["files"]:
                a, b = np.load(os.path.join(d, name)), load(name)
                if a.dtype.kind in "iub":
                    np.testing.assert_array_equal(a, b, err_msg=name)
                else:
                    np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6, err_msg=name)
            for variant in ("act", "hit"):
                new = onnx.load(os.path.join(d, f"{variant}.onnx"))
                old = onnx.load(os.path.join(GOLDEN, f"{variant}.onnx"))
                self.assertEqual([n.op_type for n in new.graph.node], [n.op_type for n in old.graph.node])
                old_init = {t.name: numpy_helper.to_array(t) for t in old.graph.initializer}
                for t in new.graph.initializer:
                    np.testing.assert_allclose(numpy_helper.to_array(t), old_init[t.name],
                                               rtol=1e-5, atol=1e-6, err_msg=t.name)


if __name__ == "__main__":
    unittest.main()
