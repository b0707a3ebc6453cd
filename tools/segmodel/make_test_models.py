#!/usr/bin/env python3
"""Writes the tiny hand-made ONNX models the onnx_segmenter tests run (tests/data/onnx/).

Each is one or two 1x1 convolutions with fixed weights, so what they output is known
exactly: on an 80x60 input (scale 1/255, mean 0, std 1, RGB order) the class scores are
20 * (R, G, B) at half resolution (stride 2), i.e. the class is the dominant colour, and
the optional instance head is round(4 * R). Needs Debian's python3-onnx.
    tools/segmodel/make_test_models.py tests/data/onnx
"""
import pathlib
import sys

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

W, H = 80, 60


def conv(name, inp, out, weights):
    w = numpy_helper.from_array(np.asarray(weights, np.float32).reshape(len(weights), 3, 1, 1), name + "_w")
    node = helper.make_node("Conv", [inp, w.name], [out], name=name, kernel_shape=[1, 1], strides=[2, 2])
    return node, w


def save(path, nodes, inits, outputs):
    graph = helper.make_graph(nodes, path.stem, [helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, H, W])],
                              outputs, inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 11)], producer_name="semesh tests")
    onnx.checker.check_model(model)
    onnx.save(model, str(path))


def main():
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "tests/data/onnx")
    out.mkdir(parents=True, exist_ok=True)
    scores = [[20, 0, 0], [0, 20, 0], [0, 0, 20]]
    logits_out = helper.make_tensor_value_info("class_logits", TensorProto.FLOAT, [1, 3, H // 2, W // 2])
    inst_out = helper.make_tensor_value_info("instances", TensorProto.FLOAT, [1, 1, H // 2, W // 2])

    node, w = conv("scores", "image", "class_logits", scores)
    save(out / "dominant_colour.onnx", [node], [w], [logits_out])

    node, w = conv("scores", "image", "raw", scores)
    soft = helper.make_node("Softmax", ["raw"], ["class_probabilities"], axis=1)
    save(out / "dominant_colour_probabilities.onnx", [node, soft], [w],
         [helper.make_tensor_value_info("class_probabilities", TensorProto.FLOAT, [1, 3, H // 2, W // 2])])

    node, w = conv("scores", "image", "class_logits", scores)
    inode, iw = conv("instance_head", "image", "instance_raw", [[4, 0, 0]])
    # Rounded in the graph would need Round (opset 11); the plugin rounds, so a plain
    # value is what an instance head with float output looks like.
    ident = helper.make_node("Identity", ["instance_raw"], ["instances"])
    save(out / "dominant_colour_instances.onnx", [node, inode, ident], [w, iw], [logits_out, inst_out])
    for p in sorted(out.glob("*.onnx")):
        print(p, p.stat().st_size, "bytes")


if __name__ == "__main__":
    main()
