import json
import os
import tempfile
import unittest
from collections import Counter

import _support
import numpy as np
import onnx
import torch
from onnx import numpy_helper

from omniadapt.checkpoint import save_checkpoint
from omniadapt.dabn import dabn_modules
from omniadapt.export import METADATA_KEYS, export_onnx, main as export_main
from omniadapt.golden import reference_model
from omniadapt.onnx_numpy import OnnxNumpy

# Op types the runtime's graph/ops knows, plus our DABN.
RUNTIME_OPS = {"Add", "Sub", "Mul", "Div", "Relu", "Sigmoid", "Cast", "Concat", "Constant",
               "Conv", "MaxPool", "Gemm", "MatMul", "LayerNormalization", "Softmax",
               "ReduceMean", "ReduceMax", "Reshape", "Transpose", "Slice", "BatchNormalization"}


def tolerance(ref):
    return 1e-4 * max(1.0, float(np.abs(ref).max()))


class ExportTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.models, cls.paths = {}, {}
        for variant in ("act", "hit"):
            cls.models[variant] = reference_model(variant)
            cls.paths[variant] = os.path.join(cls.tmp.name, f"{variant}.onnx")
            export_onnx(cls.models[variant], cls.paths[variant], spatial_attention=True)
        cls.plain_path = os.path.join(cls.tmp.name, "act_plain1.onnx")
        export_onnx(cls.models["act"], cls.plain_path, plain_bn_task=1)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_valid_onnx_with_custom_dabn(self):
        for variant, path in self.paths.items():
            with self.subTest(variant=variant):
                onnx.checker.check_model(path)
                m = onnx.load(path)
                opsets = {o.domain: o.version for o in m.opset_import}
                self.assertEqual(opsets[""], 17)
                self.assertEqual(opsets["omniadapt"], 1)
                ops = Counter((n.domain, n.op_type) for n in m.graph.node)
                self.assertEqual(ops[("omniadapt", "DABN")], 20)
                self.assertNotIn(("", "BatchNormalization"), ops)
                std = {op for dom, op in ops if dom == ""}
                self.assertLessEqual(std, RUNTIME_OPS, f"ops outside the runtime set: {std - RUNTIME_OPS}")
                self.assertEqual(ops[("", "Conv")], 22)  # 20 backbone + CBAM spatial + projection

    def test_dabn_node_contract(self):
        model = self.models["act"]
        m = onnx.load(self.paths["act"])
        inits = {t.name: numpy_helper.to_array(t) for t in m.graph.initializer}
        nodes = [n for n in m.graph.node if n.op_type == "DABN"]
        emb = model.backbone.task_embeddings.detach()
        for node, mod in zip(nodes, dabn_modules(model)):
            self.assertEqual(len(node.input), 10)
            self.assertEqual(node.input[1], "task")
            attrs = {a.name: onnx.helper.get_attribute_value(a) for a in node.attribute}
            self.assertEqual(set(attrs), {"epsilon", "momentum", "num_tasks"})
            self.assertEqual(attrs["num_tasks"], 2)
            self.assertAlmostEqual(attrs["epsilon"], 1e-5)
            self.assertAlmostEqual(attrs["momentum"], 0.1, places=6)
            rm, rv, gt, bt, w1, b1, w2, b2 = (inits[i] for i in node.input[2:])
            c = mod.num_features
            self.assertEqual([a.shape for a in (rm, rv, gt, bt)], [(2, c)] * 4)
            self.assertEqual((w1.shape, b1.shape, w2.shape, b2.shape),
                             ((16, 64), (16,), (2 * c, 16), (2 * c,)))
            np.testing.assert_array_equal(rm, mod.running_mean.numpy())
            np.testing.assert_array_equal(rv, mod.running_var.numpy())
            # the routing MLP weights reproduce the tables (what set_task_embedding runs)
            gb = w2 @ np.maximum(w1 @ emb.numpy().T + b1[:, None], 0) + b2[:, None]
            np.testing.assert_allclose(gb[:c].T, gt, atol=1e-5)
            np.testing.assert_allclose(gb[c:].T, bt, atol=1e-5)

    def test_io_and_metadata(self):
        model = self.models["hit"]
        m = onnx.load(self.paths["hit"])
        cfg = model.cfg

        def io(v):
            t = v.type.tensor_type
            return v.name, t.elem_type, [d.dim_value for d in t.shape.dim]
        self.assertEqual([io(v) for v in m.graph.input], [
            ("images", onnx.TensorProto.UINT8, [1, 2, 3, 32, 40]),
            ("qpos", onnx.TensorProto.FLOAT, [1, 13]),
            ("task", onnx.TensorProto.INT64, [1])])
        self.assertEqual([io(v) for v in m.graph.output], [
            ("actions", onnx.TensorProto.FLOAT, [1, 4, 13]),
            ("spatial_attention", onnx.TensorProto.FLOAT, [1, 2, 1, 2])])
        meta = {p.key: p.value for p in m.metadata_props}
        for key in METADATA_KEYS:
            self.assertIn(key, meta)
        self.assertEqual(json.loads(meta["task_names"]), ["task_a", "task_b"])
        self.assertEqual(json.loads(meta["camera_names"]), cfg.camera_names)
        self.assertEqual(json.loads(meta["image_size"]), [32, 40])
        self.assertEqual((meta["variant"], meta["chunk_size"], meta["d_model"]), ("hit", "4", "32"))
        np.testing.assert_allclose(json.loads(meta["task_embeddings"]),
                                   model.backbone.task_embeddings.detach().numpy(), rtol=1e-6)
        for key in ("state_mean", "state_std", "action_mean", "action_std"):
            np.testing.assert_allclose(json.loads(meta[key]), getattr(model, key).numpy(), rtol=1e-6)
        self.assertEqual(json.loads(meta["config"])["variant"], "hit")

    def test_onnx_matches_torch_per_task(self):
        images, qpos = _support.random_inputs(self.models["act"].cfg, seed=5)
        for variant, path in self.paths.items():
            ev = OnnxNumpy(path)
            for k in range(2):
                with self.subTest(variant=variant, task=k), torch.no_grad():
                    ref, att = self.models[variant](images, qpos, task=k, return_attention=True)
                    out = ev.run({"images": images.numpy(), "qpos": qpos.numpy(),
                                  "task": np.array([k], dtype=np.int64)})
                    self.assertLess(np.abs(out["actions"] - ref.numpy()).max(), tolerance(ref))
                    self.assertLess(np.abs(out["spatial_attention"] - att.numpy()).max(), 1e-4)

    def test_plain_bn_export_matches_dabn_task(self):
        m = onnx.load(self.plain_path)
        onnx.checker.check_model(m)
        self.assertNotIn("DABN", {n.op_type for n in m.graph.node})
        self.assertEqual([v.name for v in m.graph.input], ["images", "qpos"])
        images, qpos = _support.random_inputs(self.models["act"].cfg, seed=6)
        with torch.no_grad():
            ref = self.models["act"](images, qpos, task=1)
        out = OnnxNumpy(m).run({"images": images.numpy(), "qpos": qpos.numpy()})
        self.assertLess(np.abs(out["actions"] - ref.numpy()).max(), tolerance(ref))
        dabn = OnnxNumpy(self.paths["act"]).run({"images": images.numpy(), "qpos": qpos.numpy(),
                                                 "task": np.array([1])})
        self.assertLess(np.abs(out["actions"] - dabn["actions"]).max(), tolerance(ref))

    def test_adapt_mode_matches_torch(self):
        model = reference_model("act")
        ev = OnnxNumpy(self.paths["act"], dabn_mode="adapt")
        model.set_dabn_mode("adapt")
        for s in range(2):
            images, qpos = _support.random_inputs(model.cfg, seed=10 + s)
            with torch.no_grad():
                ref = model(images, qpos, task=1)
            out = ev.run({"images": images.numpy(), "qpos": qpos.numpy(), "task": np.array([1])})
            self.assertLess(np.abs(out["actions"] - ref.numpy()).max(), tolerance(ref))
        node = next(n for n in ev.model.graph.node if n.op_type == "DABN")
        np.testing.assert_allclose(ev.init[node.input[3]], model.backbone.bn1.running_var.numpy(),
                                   rtol=1e-5, atol=1e-6)

    def test_cli_from_checkpoint(self):
        ckpt = os.path.join(self.tmp.name, "c.pt")
        save_checkpoint(self.models["hit"], ckpt)
        out = os.path.join(self.tmp.name, "cli.onnx")
        self.assertEqual(export_main([ckpt, out]), 0)
        m = onnx.load(out)
        self.assertEqual([o.name for o in m.graph.output], ["actions"])


if __name__ == "__main__":
    unittest.main()
