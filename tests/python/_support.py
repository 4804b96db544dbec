"""What the Python package's tests share: the build's tools (OMNI_BIN, else build/bin), the
package on sys.path (OMNI_PYTHON, else build/python), the tiny golden policy converted once
per test process, and a scratch folder per test."""

import atexit
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
BIN = os.environ.get("OMNI_BIN", os.path.join(ROOT, "build", "bin"))
sys.path.insert(0, os.environ.get("OMNI_PYTHON", os.path.join(ROOT, "build", "python")))
GOLDEN = os.path.join(ROOT, "tests", "golden", "omniadapt_tiny")

import omni  # noqa: E402  (after the path above)

_converted = {}


def scratch_dir(test):
    """A fresh folder for one test (removed when the test ends)."""
    path = tempfile.mkdtemp(prefix=f"omni-python-{os.getpid()}-{test.id().rsplit('.', 1)[-1]}-")
    test.addCleanup(shutil.rmtree, path, True)
    return path


def golden_model(variant="act"):
    """tests/golden/omniadapt_tiny/{variant}.onnx through omni-convert (once per process)."""
    if variant not in _converted:
        folder = tempfile.mkdtemp(prefix=f"omni-python-{os.getpid()}-golden-")
        atexit.register(shutil.rmtree, folder, True)
        path = os.path.join(folder, f"{variant}.omni")
        subprocess.run([os.path.join(BIN, "omni-convert"), os.path.join(GOLDEN, f"{variant}.onnx"), "-o", path],
                       check=True, stdout=subprocess.DEVNULL)
        _converted[variant] = path
    return _converted[variant]
