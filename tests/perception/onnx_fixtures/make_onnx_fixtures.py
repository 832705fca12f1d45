#!/usr/bin/python3
"""Writes the onnx perception backend's test fixtures to tests/data/onnx/ (committed; rerun only
to change them): a tiny "YOLOv5" detector, its class names, a tiny "CLIP" image encoder and the
text embeddings of its attribute prompts. Needs Debian's python3-onnx (1.12) and numpy only.

    /usr/bin/python3 tests/perception/onnx_fixtures/make_onnx_fixtures.py

tiny_yolov5.onnx  images 1x3x64x64 -> output 1x6x8 (cx, cy, w, h, objectness, 3 class scores).
  The rows are constants, but the graph still reads the input (GlobalAveragePool -> Flatten ->
  Gemm with zero weights, whose bias holds the rows -> Reshape), so OpenCV cannot fold it away.
  For a 640x480 frame the letterbox scale is 0.1 with 8 px of padding top and bottom, so a row
  (cx, cy, w, h) is the image box ((cx - w/2) / 0.1, (cy - 8 - h/2) / 0.1, w / 0.1, h / 0.1):
    0 cup   0.9 * 0.9  = 0.81   image box x 120-280, y 160-320
    1 cup   0.8 * 0.7  = 0.56   shifted 10 px from row 0 (IoU ~0.78): NMS suppresses it
    2 pen   0.2 * 0.9  = 0.18   below the 0.25 threshold
    3 book  0.95 * 0.8 = 0.76   y -20-140: clipped to the image (y 0-140)
    4 pen   0.7 * 0.6  = 0.42   the same box as row 0 but another class: class-wise NMS keeps it
    5 cup   0.9 * 0.6  = 0.54   image box x 520-600, y 360-440 (the second cup, "cup 2")
tiny_classes.txt  cup, book, pen.
tiny_clip_image.onnx  input 1x3x32x32 -> output 1x4: the channel means of the normalized crop
  (GlobalAveragePool) times a fixed 3x4 matrix, so crops of different colours differ.
tiny_clip_text.json  4-D "text embeddings": each colour word is the encoder's output for a crop
  of that colour (a red crop gives "red" with probability ~1); shape and material words are fixed
  vectors.
tests/perception/onnx_perception_test.cc (OnnxFixtures.*, OnnxPerception.*) checks that OpenCV
loads these and gives what is described here.
"""
import json
import os

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "data", "onnx")
OPSET, IR_VERSION = 11, 7  # what OpenCV 4.6's importer reads without complaint

CLIP_MEAN = np.array([0.48145466, 0.4578275, 0.40821073], np.float32)
CLIP_STD = np.array([0.26862954, 0.26130258, 0.27577711], np.float32)
CLIP_W = np.array([[1, 0, 0, 0.5], [0, 1, 0, 0.5], [0, 0, 1, 0.5]], np.float32)  # 3 channel means -> 4-D

YOLO_ROWS = np.array([
    # cx  cy  w   h   obj   cup  book  pen
    [20, 32, 16, 16, 0.90, 0.9, 0.1, 0.05],
    [21, 33, 16, 16, 0.80, 0.7, 0.2, 0.10],
    [50, 30, 8, 8, 0.20, 0.1, 0.1, 0.90],
    [46, 14, 12, 16, 0.95, 0.2, 0.8, 0.30],
    [20, 32, 16, 16, 0.70, 0.1, 0.1, 0.60],
    [56, 48, 8, 8, 0.90, 0.6, 0.1, 0.10],
], np.float32)


def const_through_input_model(name, input_name, input_hw, out_name, weight, bias, out_shape):
    """input -> GlobalAveragePool -> Flatten -> Gemm(weight (in x out), bias) -> Reshape(out_shape)."""
    nodes = [
        helper.make_node("GlobalAveragePool", [input_name], ["pooled"]),
        helper.make_node("Flatten", ["pooled"], ["flat"], axis=1),
        helper.make_node("Gemm", ["flat", "W", "B"], ["gemm"], transB=1),  # W out x in: OpenCV 4.6 asserts on transB=0 with a bias
        helper.make_node("Reshape", ["gemm", "shape"], [out_name]),
    ]
    inits = [
        numpy_helper.from_array(weight.T.astype(np.float32), "W"),
        numpy_helper.from_array(bias.astype(np.float32), "B"),
        numpy_helper.from_array(np.array(out_shape, np.int64), "shape"),
    ]
    graph = helper.make_graph(
        nodes, name,
        [helper.make_tensor_value_info(input_name, TensorProto.FLOAT, [1, 3, *input_hw])],
        [helper.make_tensor_value_info(out_name, TensorProto.FLOAT, list(out_shape))], inits)
    model = helper.make_model(graph, producer_name="hitf-fixtures", opset_imports=[helper.make_opsetid("", OPSET)])
    model.ir_version = IR_VERSION
    onnx.checker.check_model(model)
    return model


def clip_embedding(rgb):
    """The tiny encoder's output for a crop of one colour (RGB in [0, 1])."""
    return ((np.array(rgb, np.float32) - CLIP_MEAN) / CLIP_STD) @ CLIP_W


def main():
    os.makedirs(OUT, exist_ok=True)
    n, k = YOLO_ROWS.shape
    yolo = const_through_input_model("tiny_yolov5", "images", (64, 64), "output",
                                     np.zeros((3, n * k)), YOLO_ROWS.reshape(-1), (1, n, k))
    onnx.save(yolo, os.path.join(OUT, "tiny_yolov5.onnx"))
    with open(os.path.join(OUT, "tiny_classes.txt"), "w") as f:
        f.write("cup\nbook\npen\n")
    clip = const_through_input_model("tiny_clip_image", "input", (32, 32), "embedding", CLIP_W, np.zeros(4), (1, 4))
    onnx.save(clip, os.path.join(OUT, "tiny_clip_image.onnx"))
    colors = {"red": (1, 0, 0), "green": (0, 1, 0), "blue": (0, 0, 1), "gray": (0.5, 0.5, 0.5)}
    text = {
        "color": {w: [round(float(x), 6) for x in clip_embedding(c)] for w, c in colors.items()},
        "shape": {"box": [1, 0, 0, 0], "cylinder": [0, 0, 1, 0]},
        "material": {"plastic": [1, -1, -1, 0], "paper": [-1, -1, 1, 0]},
    }
    with open(os.path.join(OUT, "tiny_clip_text.json"), "w") as f:  # one word a line
        heads = [f' "{h}": {{\n' + ",\n".join(f'  "{w}": {json.dumps(v)}' for w, v in words.items()) + "\n }"
                 for h, words in text.items()]
        f.write("{\n" + ",\n".join(heads) + "\n}\n")
    for name in sorted(os.listdir(OUT)):
        print(f"{name}: {os.path.getsize(os.path.join(OUT, name))} bytes")


if __name__ == "__main__":
    main()
