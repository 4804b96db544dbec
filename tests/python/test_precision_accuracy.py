"""bench/peers/precision_accuracy.py on the tiny golden policy: it runs, reports every output,
and its numbers are the sessions' own (bf16 against fp32 on the same random inputs)."""

import contextlib
import io
import json
import os
import sys
import unittest

import numpy as np

from _support import ROOT, golden_model, omni

sys.path.insert(0, os.path.join(ROOT, "bench", "peers"))
import precision_accuracy  # noqa: E402


class PrecisionAccuracy(unittest.TestCase):
    def report(self, *args):
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            self.assertEqual(precision_accuracy.main([golden_model("act"), "--json", *args]), 0)
        return json.loads(out.getvalue())

    def test_reports_the_error_of_bf16_against_fp32(self):
        result = self.report("--inputs", "3", "--seed", "5")
        self.assertEqual(result["trials"], 3)
        self.assertEqual(set(result["outputs"]), {o.name for o in omni.Session(golden_model("act")).outputs})
        # The same largest error, measured here on the same draws.
        fp32 = omni.Session(golden_model("act"), precision="fp32")
        bf16 = omni.Session(golden_model("act"), precision="bf16")
        rng = np.random.default_rng(5)
        largest = 0.0
        float_inputs = [i for i in fp32.inputs if np.issubdtype(np.dtype(i.dtype), np.floating)]
        for _ in range(3):
            feeds = {i.name: rng.standard_normal(i.shape).astype(i.dtype) for i in float_inputs}
            largest = max(largest, float(np.abs(fp32.run(feeds)["actions"].astype(np.float64) -
                                                bf16.run(feeds)["actions"]).max()))
        self.assertEqual(result["outputs"]["actions"]["max_abs_error"], largest)
        if os.uname().machine == "x86_64":
            self.assertGreater(largest, 0.0)  # bf16 kernels ran
        self.assertIsNone(result["outputs"]["actions"]["top1_changed"])  # [1, T, 13]: not one row of scores

    def test_fp32_against_itself_is_exact(self):
        result = self.report("--inputs", "2", "--precision", "fp32")
        self.assertEqual(result["outputs"]["actions"]["max_abs_error"], 0.0)


if __name__ == "__main__":
    unittest.main()
