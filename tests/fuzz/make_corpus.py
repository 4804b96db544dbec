#!/usr/bin/python3
"""Writes the fuzz targets' seed corpora (tests/fuzz/corpus/NAME/): small valid inputs of
every kind each target reads, so fuzzing starts from the formats' real structure. The
committed corpus came from this script; rerun it after a format changes:

  tests/fuzz/make_corpus.py --bin build/bin
"""
import argparse
import io
import os
import struct
import subprocess
import tempfile

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))


def put(target, name, data):
    d = os.path.join(HERE, "corpus", target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def npy_bytes(array, version=None):
    buf = io.BytesIO()
    if version:
        np.lib.format.write_array(buf, array, version=version)
    else:
        np.save(buf, array)
    return buf.getvalue()


def onnx_model(nodes, inputs, outputs, initializers=(), opset=13):
    graph = helper.make_graph(nodes, "seed", inputs, outputs, list(initializers))
    return helper.make_model(graph, opset_imports=[helper.make_opsetid("", opset)]).SerializeToString()


def onnx_seeds():
    f = TensorProto.FLOAT
    rng = np.random.default_rng(0)
    w = numpy_helper.from_array(rng.standard_normal((4, 3, 3, 3)).astype(np.float32), "w")
    b = numpy_helper.from_array(np.zeros(4, np.float32), "b")
    yield "relu.onnx", onnx_model([helper.make_node("Relu", ["x"], ["y"])],
                                  [helper.make_tensor_value_info("x", f, [1, 3, 4, 4])],
                                  [helper.make_tensor_value_info("y", f, [1, 3, 4, 4])])
    yield "conv_relu.onnx", onnx_model(
        [helper.make_node("Conv", ["x", "w", "b"], ["c"], pads=[1, 1, 1, 1]), helper.make_node("Relu", ["c"], ["y"])],
        [helper.make_tensor_value_info("x", f, [1, 3, 6, 6])], [helper.make_tensor_value_info("y", f, [1, 4, 6, 6])],
        [w, b])
    g = numpy_helper.from_array(rng.standard_normal((5, 8)).astype(np.float32), "g")
    shape = numpy_helper.from_array(np.array([1, 8], np.int64), "shape")
    yield "reshape_gemm_softmax.onnx", onnx_model(
        [helper.make_node("Reshape", ["x", "shape"], ["r"]), helper.make_node("Gemm", ["r", "g"], ["m"], transB=1),
         helper.make_node("Softmax", ["m"], ["y"], axis=-1)],
        [helper.make_tensor_value_info("x", f, [1, 2, 4])], [helper.make_tensor_value_info("y", f, [1, 5])], [g, shape])
    yield "shape_fold.onnx", onnx_model(
        [helper.make_node("Shape", ["x"], ["s"]), helper.make_node("Reshape", ["x", "s"], ["r"]),
         helper.make_node("Transpose", ["r"], ["t"], perm=[0, 2, 1]), helper.make_node("Add", ["t", "t"], ["y"])],
        [helper.make_tensor_value_info("x", f, [1, 2, 3])], [helper.make_tensor_value_info("y", f, [1, 3, 2])])


def inspire_frame(id_, command, address, data):
    body = bytes([id_, len(data) + 3, command, address & 0xFF, address >> 8]) + bytes(data)
    return b"\x90\xeb" + body + bytes([sum(body) & 0xFF])


def can_frame(can_id, data):
    return struct.pack("<IB3x", can_id, len(data)) + bytes(data).ljust(8, b"\0")


def episode_seed(bin_dir):
    """One tiny episode (16x16 views, a few steps) recorded by omni-robot itself."""
    with tempfile.TemporaryDirectory() as tmp:
        config = os.path.join(tmp, "tiny.yaml")
        with open(config, "w") as f:
            f.write(f"extends: {os.path.join(ROOT, 'apps/robot/configs/sim.yaml')}\n"
                    "cameras:\n"
                    "  - {name: cam_high, source: synthetic, viewpoint: head, width: 16, height: 16}\n"
                    "  - {name: cam_wrist, source: synthetic, viewpoint: wrist, width: 16, height: 16}\n")
        subprocess.run([os.path.join(bin_dir, "omni-robot"), "record", "--config", config, "--set", "loop.clock=simulated",
                        "--set", "record.episodes=1", "--set", "record.episode_s=0.1", "--set", "masking.mode=none",
                        "--set", "masking.consistency.masks=none", "--output-dir", tmp, "--quiet"], check=True)
        name = next(n for n in os.listdir(tmp) if n.endswith(".hdf5"))
        with open(os.path.join(tmp, name), "rb") as f:
            return f.read()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "bin"), help="omni-demo-model, omni-convert, omni-robot")
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        model = os.path.join(tmp, "demo.omni")
        subprocess.run([os.path.join(args.bin, "omni-demo-model"), "-o", model, "--size", "8"], check=True,
                       stdout=subprocess.DEVNULL)
        put("model_file", "demo_cnn.omni", open(model, "rb").read())
        for name, data in onnx_seeds():
            put("onnx_import", name, data)
            path = os.path.join(tmp, name)
            open(path, "wb").write(data)
            subprocess.run([os.path.join(args.bin, "omni-convert"), path, "-o", path + ".omni"], check=True,
                           stdout=subprocess.DEVNULL)
            put("model_file", name.replace(".onnx", ".omni"), open(path + ".omni", "rb").read())

    put("npy", "f32_2x3.npy", npy_bytes(np.arange(6, dtype=np.float32).reshape(2, 3)))
    put("npy", "i64_scalar.npy", npy_bytes(np.array(7, np.int64)))
    put("npy", "u8_5.npy", npy_bytes(np.arange(5, dtype=np.uint8)))
    put("npy", "bool_2x2_v2.npy", npy_bytes(np.eye(2, dtype=bool), version=(2, 0)))
    put("npy", "i32_fortran.npy", npy_bytes(np.asfortranarray(np.arange(6, dtype=np.int32).reshape(2, 3))))

    for name in ("sim.yaml", "sim_obstruction.yaml", "realman_inspire_fake.yaml"):
        put("config", name, open(os.path.join(ROOT, "apps", "robot", "configs", name), "rb").read())

    # The first byte of a stream seed picks the read (piece) size.
    put("realman_reply", "arm_state", b"\x07" + b'{"state":"current_arm_state","arm_state":{"joint":[1000,-2000,3000,'
        b'4000,5000,6000,7000],"pose":[0,0,0,0,0,0],"arm_err":0,"sys_err":0}}\r\n')
    put("realman_reply", "push_and_commands", b"\x10" + b'{"joint_status":{"joint_position":[10,20,30,40,50,60,70]},'
        b'"arm_err":0,"sys_err":0}\n{"command":"set_realtime_push","set_state":true}\r\n'
        b'{"receive_state":true,"command":"movej_canfd"}\r\n{"state":"current_trajectory_state","trajectory_state":false}\r\n')
    put("inspire_frame", "angle_reply", b"\x05" + b"\x00\x11" + inspire_frame(1, 0x11, 1546, bytes(range(12))))
    put("inspire_frame", "write_ack", b"\x20" + inspire_frame(1, 0x12, 1486, [1]) + inspire_frame(2, 0x11, 1606, [0] * 6))
    put("linkerhand_can", "state", can_frame(0x27, [0x01, 255, 200, 150, 100, 50, 0]) + can_frame(0x27, [0x04, 1, 2, 3, 4])
        + can_frame(0x27, [0x35, 0, 0, 0, 0, 0]) + can_frame(0x27, [0x36, 0, 0, 0, 0, 0]))
    put("linkerhand_can", "fault_and_error", can_frame(0x27, [0x35, 0, 4, 0, 0, 0]) + can_frame(0x20000004, [0] * 8))
    put("episode_file", "tiny.hdf5", episode_seed(args.bin))


if __name__ == "__main__":
    main()
