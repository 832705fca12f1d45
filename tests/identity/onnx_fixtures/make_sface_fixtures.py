#!/usr/bin/python3
"""Writes the sface identity backend's test fixtures to tests/data/identity/ (committed; rerun only
to change them): a tiny "YuNet" face detector and a tiny "SFace" recognizer that OpenCV 4.6's
cv::FaceDetectorYN and cv::FaceRecognizerSF accept. Needs Debian's python3-onnx (1.12) and numpy.

    /usr/bin/python3 tests/identity/onnx_fixtures/make_sface_fixtures.py

tiny_yunet.onnx  input 1x3xHxW (any H, W >= 64; the BGR pixels 0..255, as FaceDetectorYN feeds them)
  -> loc Nx14, conf Nx2, iou Nx1: the outputs OpenCV 4.5.4-4.7's FaceDetectorYN reads by name
  (YuNet 2021dec/2022mar; 4.8 switched to YuNet 2023mar's cls_8 ... kps_32). FaceDetectorYN decodes
  them with its own priors: four levels of steps 8, 16, 32, 64 on feature maps of
  fm2 = floor(ceil(W/2)/2) halved once per level (W/8, W/16, ... for W a multiple of 64), with
  min_sizes [10, 16, 24], [32, 48], [64, 96], [128, 192, 256] per cell; N is their count
  (4385 at 320x240). Row i of each output belongs to prior i (levels in order, then cell rows, cell
  columns, min_sizes). Score = sqrt(conf[i][1] * clamp(iou[i], 0, 1)); box centre =
  prior centre + loc[0:2] * 0.1 * prior size, w = prior w * exp(loc[2] * 0.1), h = prior h *
  exp(loc[3] * 0.2) (sic), landmark k = prior centre + loc[4+2k : 6+2k] * 0.1 * prior size.
  Like YuNet, this graph follows the input's size: average pooling builds the same pyramid
  (pad-end 2x2 pooling, then 2x2 poolings) and a 1x1 convolution per level and output makes the
  rows, so the output always has one row per prior, for any input size.
  What it detects: on the step-32 level, min_size 96 only, conf[.][1] = relu(k * (s - 600)) with
  s = B + G + R of the 32x32 cell's mean colour and k = 0.9025 / 165, iou = 1; every other prior
  scores 0. So a white 32x32 square on the step-32 grid (x0 = 32c, y0 = 32r) is a face of score
  0.95 (sqrt(0.9025)); a (252, 252, 252) one scores ~0.924, a (240, 240, 240) one ~0.81 (under
  FaceDetectorYN's default 0.9 threshold), and a cell whose colour sums to 600 or less scores 0.
  loc is the same for every prior: a box of exactly the prior (the 96x96 square centred on the
  cell: for the cell at x 128-160, y 96-128, the box x 96-192, y 64-160) and five landmarks where
  SFace's alignment template puts them in a 112x112 crop, scaled to the box, so alignCrop's crop is
  that box resized to 112x112.
tiny_sface.onnx  input 1x3x112x112 (the aligned crop, RGB 0..255: FaceRecognizerSF swaps B and R)
  -> output 1x128 = (m - 127.5) W + b: m the crop's channel means (GlobalAveragePool -> Flatten),
  centred as SFace centres its input, through Gemm with a fixed 3x128 matrix W (seeded normal,
  0.05 scale) and b (0.01 scale; the Gemm's bias holds b - 127.5 * column sums of W). So crops of
  different colours give different, unnormalized features: on a 320x240 frame with the white
  square at x 128-160, y 96-128 (the crop: the box x 96-192, y 64-160, 1/9 of it white), a red
  (200, 40, 40) and a blue (40, 40, 200) background give features ~116 apart (far past the
  paper's euclidean tau 10.734) with a cosine similarity of ~-0.5 (under OpenCV's 0.363).
tests/identity/sface_test.cc (SfaceFixtures.*, SfaceIdentifier.*) checks that OpenCV loads these and
gives what is described here.
"""
import os

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "data", "identity")
OPSET, IR_VERSION = 11, 7  # what OpenCV 4.6's importer reads without complaint

# FaceDetectorYN's (OpenCV 4.5.4-4.7) fixed prior layout
STEPS = [8, 16, 32, 64]
MIN_SIZES = [[10, 16, 24], [32, 48], [64, 96], [128, 192, 256]]
FACE_LEVEL, FACE_PRIOR = 2, 1  # the step-32 level's 96 px prior is the only one that scores
SUM_FLOOR, FACE_CLS = 600.0, 0.9025  # cls = FACE_CLS * (s - SUM_FLOOR) / (765 - SUM_FLOOR), s = B + G + R
# SFace's alignment template (OpenCV's FaceRecognizerSF::alignCrop), in the 112x112 crop:
# right eye, left eye, nose tip, right and left mouth corners
SFACE_TEMPLATE = np.array([[38.2946, 51.6963], [73.5318, 51.5014], [56.0252, 71.7366],
                           [41.5493, 92.3655], [70.7299, 92.2041]], np.float32)

SFACE_DIM = 128
_rng = np.random.default_rng(20240611)
SFACE_W = (_rng.standard_normal((3, SFACE_DIM)) * 0.05).astype(np.float32)  # channel means (RGB) -> 128-D
SFACE_B = (_rng.standard_normal(SFACE_DIM) * 0.01).astype(np.float32)


def loc_row():
    """The 14 loc values every prior gets: the prior's own box and the template's landmarks.
    A landmark offset of loc * 0.1 * size from the centre is (t - 56) / 112 * size, so loc = (t - 56) / 11.2."""
    return np.concatenate([np.zeros(4, np.float32), ((SFACE_TEMPLATE - 56.0) / 11.2).reshape(-1)])


def init(name, array, dtype=np.float32):
    return numpy_helper.from_array(np.asarray(array, dtype), name)


def yunet_model():
    nodes, inits = [], []
    # the pyramid: fm2 = floor(ceil(W/2) / 2), then one 2x2 pooling per level
    nodes.append(helper.make_node("AveragePool", ["input"], ["p1"], kernel_shape=[2, 2], strides=[2, 2], pads=[0, 0, 1, 1]))
    nodes.append(helper.make_node("AveragePool", ["p1"], ["p2"], kernel_shape=[2, 2], strides=[2, 2]))
    prev = "p2"
    outs = {"loc": [], "conf": [], "iou": []}
    widths = {"loc": 14, "conf": 2, "iou": 1}
    for level, sizes in enumerate(MIN_SIZES):
        feat = f"f{level}"
        nodes.append(helper.make_node("AveragePool", [prev], [feat], kernel_shape=[2, 2], strides=[2, 2]))
        prev = feat
        k = len(sizes)
        for head, width in widths.items():
            weight = np.zeros((k * width, 3, 1, 1), np.float32)
            bias = np.zeros(k * width, np.float32)
            if head == "loc":
                bias[:] = np.tile(loc_row(), k)
            elif head == "iou":
                bias[:] = 1.0
            elif level == FACE_LEVEL:  # conf: [background, face] per prior; only the face column matters
                slope = FACE_CLS / (765.0 - SUM_FLOOR)
                weight[FACE_PRIOR * 2 + 1, :, 0, 0] = slope
                bias[FACE_PRIOR * 2 + 1] = -slope * SUM_FLOOR
            w_name, b_name, conv = f"{head}{level}_w", f"{head}{level}_b", f"{head}{level}_conv"
            inits += [init(w_name, weight), init(b_name, bias)]
            nodes.append(helper.make_node("Conv", [feat, w_name, b_name], [conv], kernel_shape=[1, 1]))
            if head == "conf":
                nodes.append(helper.make_node("Relu", [conv], [conv + "_relu"]))
                conv += "_relu"
            # N C H W -> N H W C -> 1 x (H W k) x width: rows in the priors' order (row, column, min_size)
            nodes.append(helper.make_node("Transpose", [conv], [conv + "_t"], perm=[0, 2, 3, 1]))
            nodes.append(helper.make_node("Reshape", [conv + "_t", f"{head}_shape3"], [f"{head}{level}"]))
            outs[head].append(f"{head}{level}")
    for head, width in widths.items():
        inits += [init(f"{head}_shape3", [1, -1, width], np.int64), init(f"{head}_shape2", [-1, width], np.int64)]
        nodes.append(helper.make_node("Concat", outs[head], [f"{head}_cat"], axis=1))
        nodes.append(helper.make_node("Reshape", [f"{head}_cat", f"{head}_shape2"], [head]))
    graph = helper.make_graph(
        nodes, "tiny_yunet",
        [helper.make_tensor_value_info("input", TensorProto.FLOAT, [1, 3, 240, 320])],
        [helper.make_tensor_value_info(h, TensorProto.FLOAT, ["N", w]) for h, w in widths.items()], inits)
    return finish(graph)


def sface_model():
    nodes = [
        helper.make_node("GlobalAveragePool", ["data"], ["pooled"]),
        helper.make_node("Flatten", ["pooled"], ["flat"], axis=1),
        helper.make_node("Gemm", ["flat", "W", "B"], ["fc1"], transB=1),  # W out x in: OpenCV 4.6 asserts on transB=0 with a bias
    ]
    graph = helper.make_graph(
        nodes, "tiny_sface",
        [helper.make_tensor_value_info("data", TensorProto.FLOAT, [1, 3, 112, 112])],
        [helper.make_tensor_value_info("fc1", TensorProto.FLOAT, [1, SFACE_DIM])],
        [init("W", SFACE_W.T), init("B", SFACE_B - 127.5 * SFACE_W.sum(axis=0))])
    return finish(graph)


def finish(graph):
    model = helper.make_model(graph, producer_name="hitf-fixtures", opset_imports=[helper.make_opsetid("", OPSET)])
    model.ir_version = IR_VERSION
    onnx.checker.check_model(model)
    return model


def main():
    os.makedirs(OUT, exist_ok=True)
    onnx.save(yunet_model(), os.path.join(OUT, "tiny_yunet.onnx"))
    onnx.save(sface_model(), os.path.join(OUT, "tiny_sface.onnx"))
    for name in sorted(os.listdir(OUT)):
        print(f"{name}: {os.path.getsize(os.path.join(OUT, name))} bytes")


if __name__ == "__main__":
    main()
