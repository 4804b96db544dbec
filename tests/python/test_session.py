"""omni.Session against the goldens and against omni-run: outputs, tasks, DABN, copies, errors."""

import json
import os
import subprocess
import threading
import unittest

import numpy as np

from _support import BIN, GOLDEN, golden_model, omni, scratch_dir


def golden(name):
    return np.load(os.path.join(GOLDEN, name))


def within_bound(ours, expected):
    """The parity bound of tests/parity/policy_parity.h: 1e-4 * max(1, max |expected|)."""
    return float(np.max(np.abs(ours - expected))) <= 1e-4 * max(1.0, float(np.max(np.abs(expected))))


class SessionTest(unittest.TestCase):
    def setUp(self):
        self.session = omni.Session(golden_model("act"))
        self.feeds = {"images": golden("images.npy"), "qpos": golden("qpos.npy")}

    def test_describes_inputs_outputs_and_metadata(self):
        inputs = {i.name: i for i in self.session.inputs}
        self.assertEqual(inputs["images"].dtype, np.uint8)
        self.assertEqual(inputs["images"].shape, (1, 2, 3, 32, 40))
        self.assertEqual(inputs["qpos"].dtype, np.float32)
        self.assertEqual([o.name for o in self.session.outputs], ["actions", "spatial_attention"])
        meta = self.session.metadata
        self.assertEqual(meta["task_names"], ["task_a", "task_b"])
        self.assertEqual(meta["chunk_size"], 4)
        self.assertIsInstance(meta["image_mean"][0], float)
        self.assertGreater(self.session.arena_bytes, 0)
        self.assertTrue(any(node.startswith("DABN ") for node, _ in self.session.steps))

    def test_every_task_matches_pytorch(self):
        for k, task in enumerate(self.session.metadata["task_names"]):
            self.session.set_task(task)
            out = self.session.run(self.feeds)
            self.assertTrue(within_bound(out["actions"], golden(f"act_task{k}_actions.npy")), task)
            self.assertTrue(within_bound(out["spatial_attention"], golden(f"act_task{k}_spatial_attention.npy")), task)

    def test_unseen_embedding_and_adapt_mode_match_pytorch(self):
        self.session.set_task("task_a")
        self.session.set_task_embedding(golden("unseen_embedding.npy").astype(np.float32).ravel())
        self.assertTrue(within_bound(self.session.run(self.feeds)["actions"], golden("act_unseen_actions.npy")))

        fresh = omni.Session(golden_model("act"))
        fresh.set_task("task_a")
        fresh.set_dabn_mode("adapt")
        self.assertEqual(fresh.dabn_mode, "adapt")
        adapt_images, expected = golden("adapt_images.npy"), golden("act_adapt_actions.npy")
        for step in range(adapt_images.shape[0]):
            out = fresh.run({"images": adapt_images[step], "qpos": self.feeds["qpos"]})
            self.assertTrue(within_bound(out["actions"], expected[step]), f"adapt run {step}")
        fresh.set_dabn_mode("freeze")
        after = fresh.run(self.feeds)["actions"]
        self.assertTrue(within_bound(after, golden("act_after_adapt_actions.npy")))
        fresh.reset_dabn()
        self.assertTrue(within_bound(fresh.run(self.feeds)["actions"], golden("act_task0_actions.npy")))

    def test_matches_omni_run_bitwise(self):
        work = scratch_dir(self)
        files = []
        for name, array in self.feeds.items():
            path = os.path.join(work, name + ".npy")
            np.save(path, array)
            files += ["--input", f"{name}={path}"]
        for threads in (1, 3):
            cli = subprocess.run([os.path.join(BIN, "omni-run"), golden_model("act"), *files, "--task", "task_b",
                                  "--threads", str(threads), "--runs", "1", "--json", "--output-dir", work],
                                 check=True, capture_output=True, text=True)
            result = json.loads(cli.stdout.strip().splitlines()[-1])
            session = omni.Session(golden_model("act"), threads=threads)
            session.set_task("task_b")
            out = session.run(self.feeds)
            for o in result["outputs"]:
                written = np.load(o["file"])
                self.assertEqual(written.dtype, out[o["name"]].dtype)
                self.assertEqual(written.tobytes(), out[o["name"]].tobytes(), f"{o['name']} at {threads} threads")

    def test_outputs_are_copies_and_input_buffer_is_zero_copy(self):
        first = self.session.run(self.feeds)["actions"]
        kept = first.copy()
        self.session.run({"images": np.zeros_like(self.feeds["images"])})
        np.testing.assert_array_equal(first, kept)  # the next run did not touch it

        buffer = self.session.input_buffer("images")
        self.assertTrue(buffer.flags.writeable)
        buffer[...] = self.feeds["images"]  # written in place, no copy at run
        np.testing.assert_array_equal(self.session.run()["actions"], kept)
        del self.session  # the buffer keeps its session alive
        self.assertEqual(int(buffer.sum()), int(self.feeds["images"].astype(np.int64).sum()))

    def test_non_contiguous_inputs_are_read_in_order(self):
        images = np.ascontiguousarray(self.feeds["images"][..., ::-1])[..., ::-1]  # a reversed view
        self.assertFalse(images.flags.c_contiguous)
        np.testing.assert_array_equal(self.session.run({"images": images, "qpos": self.feeds["qpos"]})["actions"],
                                      self.session.run(self.feeds)["actions"])

    def test_wrong_inputs_are_value_errors_naming_the_input(self):
        cases = [({"images": self.feeds["images"].astype(np.float32)}, "images"),
                 ({"images": self.feeds["images"][:, :1]}, "images"),
                 ({"qpos": [0.0] * 13}, "qpos"),
                 ({"velocity": self.feeds["qpos"]}, "velocity")]
        for feeds, name in cases:
            with self.assertRaises(ValueError) as caught:
                self.session.run(feeds)
            self.assertIn(f"'{name}'", str(caught.exception))
        with self.assertRaisesRegex(ValueError, "1-D float32"):
            self.session.set_task_embedding(np.zeros((2, 32), np.float32))
        with self.assertRaisesRegex(ValueError, "'freeze' or 'adapt'"):
            self.session.set_dabn_mode("learn")

    def test_isa_caps_this_sessions_kernels(self):
        plain = omni.Session(golden_model("act"), isa="reference")
        self.assertTrue(all("avx" not in kernel and "neon" not in kernel for _, kernel in plain.steps))
        self.assertTrue(within_bound(plain.run(self.feeds)["actions"], self.session.run(self.feeds)["actions"]))
        with self.assertRaisesRegex(ValueError, "isa must be"):
            omni.Session(golden_model("act"), isa="sse")

    def test_bf16_stays_within_the_accuracy_bound(self):
        bf16 = omni.Session(golden_model("act"), precision="bf16")
        kernels = [kernel for _, kernel in bf16.steps]
        if os.uname().machine == "x86_64":
            self.assertTrue(any("bf16" in kernel for kernel in kernels), kernels)
        reference = self.session.run(self.feeds)["actions"]
        actions = bf16.run(self.feeds)["actions"]
        # The bound for reduced precision: 1e-2 x max(1, max |reference|).
        bound = 1e-2 * max(1.0, float(np.abs(reference).max()))
        self.assertLessEqual(float(np.abs(actions - reference).max()), bound)

    def test_a_model_converted_to_bf16_runs_so_unless_told_otherwise(self):
        work = scratch_dir(self)
        path = os.path.join(work, "act_bf16.omni")
        converted = subprocess.run(
            [os.path.join(BIN, "omni-convert"), os.path.join(GOLDEN, "act.onnx"), "-o", path, "--precision", "bf16",
             "--calibrate", "images=" + os.path.join(GOLDEN, "images.npy"),
             "--calibrate", "qpos=" + os.path.join(GOLDEN, "qpos.npy")],
            capture_output=True, text=True, check=True)
        self.assertIn("on 1 calibration inputs (--calibrate)", converted.stdout)
        self.assertIn("output actions: max |error| ", converted.stdout)
        x86 = os.uname().machine == "x86_64"
        as_converted = omni.Session(path)
        self.assertEqual(any("bf16" in kernel for _, kernel in as_converted.steps), x86)
        self.assertFalse(any("bf16" in kernel for _, kernel in omni.Session(path, precision="fp32").steps))
        reference = self.session.run(self.feeds)["actions"]
        actions = as_converted.run(self.feeds)["actions"]
        self.assertLessEqual(float(np.abs(actions - reference).max()), 1e-2 * max(1.0, float(np.abs(reference).max())))
        run = subprocess.run([os.path.join(BIN, "omni-run"), path, "--random-inputs", "--runs", "1", "--json"],
                             capture_output=True, text=True, check=True)
        result = json.loads(run.stdout.strip().splitlines()[-1])
        self.assertEqual(result["precision"], "mixed" if x86 else "fp32")
        self.assertEqual(result["bf16_steps"] > 0, x86)

    def test_runtime_errors_carry_the_runtime_message(self):
        with self.assertRaisesRegex(omni.Error, "task_a"):
            self.session.set_task("task_c")
        self.assertTrue(issubclass(omni.Error, RuntimeError))
        work = scratch_dir(self)
        bad = os.path.join(work, "bad.omni")
        with open(bad, "wb") as f:
            f.write(b"not a model file at all")
        with self.assertRaises(omni.Error) as caught:
            omni.Session(bad)
        self.assertIn("bad.omni", str(caught.exception))
        with self.assertRaises(omni.Error):
            omni.Session(os.path.join(work, "missing.omni"))
        with self.assertRaisesRegex(ValueError, "precision must be 'fp32', 'bf16' or 'int8'"):
            omni.Session(golden_model("act"), precision="fp16")
        with self.assertRaisesRegex(ValueError, "threads"):
            omni.Session(golden_model("act"), threads=0)

    def test_sessions_run_from_several_python_threads(self):
        expected = self.session.run(self.feeds)["actions"]
        results, errors = [], []

        def worker():
            try:
                for _ in range(20):
                    results.append(self.session.run(self.feeds)["actions"])
            except Exception as e:  # reported below
                errors.append(e)
        threads = [threading.Thread(target=worker) for _ in range(3)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        self.assertEqual(errors, [])
        self.assertEqual(len(results), 60)
        for r in results:
            np.testing.assert_array_equal(r, expected)


if __name__ == "__main__":
    unittest.main()
