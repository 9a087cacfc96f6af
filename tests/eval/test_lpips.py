#!/usr/bin/python3
# `unislam eval render --lpips-model` on a tiny network written here with onnx.helper, against
# an independent numpy computation of the same network (convolutions and pooling as explicit
# sums over the kernel taps, in float64), plus the model-file errors.
# Usage: test_lpips.py UNISLAM_BIN. Needs Debian's python3-onnx and python3-numpy
# (ci/install-deps.sh --onnx). Without them: exit 1 under ci/test.sh (UNISLAM_CI=1), else exit 77
# (ctest reports the test as skipped) with the reason on stderr.
import hashlib
import json
import os
import struct
import subprocess
import sys
import tempfile
import zlib

try:
    import numpy as np
    import onnx
    from onnx import TensorProto, helper, numpy_helper
except ImportError as e:
    msg = f"test_lpips: {e.name} is missing for {sys.executable} (Debian: python3-onnx, python3-numpy; " \
          "ci/install-deps.sh --onnx installs them)"
    print(msg, file=sys.stderr)
    sys.exit(1 if os.environ.get("UNISLAM_CI") else 77)

TOOL = sys.argv[1]
# float32 network in OpenCV against float64 numpy: agreement to ~1e-7 relative is expected.
REL_TOL = 1e-5
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what, file=sys.stderr)


# ---- The tiny network: LPIPS's scaling, conv+relu (stride 2), max pool, conv+relu, heads ----
rng = np.random.default_rng(20240534)
SHIFT = np.array([-0.030, -0.088, -0.188])
SCALE = np.array([0.458, 0.448, 0.450])
W1 = rng.normal(0, 0.5, (4, 3, 3, 3)).astype(np.float32)
B1 = rng.uniform(0.1, 0.5, 4).astype(np.float32)  # positive biases keep most units alive
W2 = rng.normal(0, 0.5, (5, 4, 3, 3)).astype(np.float32)
B2 = rng.uniform(0.1, 0.5, 5).astype(np.float32)
HEADS = [rng.uniform(0.05, 1.0, (1, 4, 1, 1)).astype(np.float32),
         rng.uniform(0.05, 1.0, (1, 5, 1, 1)).astype(np.float32)]


def build_model(path, outputs=("feat1", "lpips_head0", "feat0", "lpips_head1"), head_bias=None,
                head_channels=1, head1_source="feat1", stride1=2):
    """Writes the network; the arguments break the file's contract for the error cases."""
    inits = [numpy_helper.from_array(a, n) for a, n in [
        (SHIFT.astype(np.float32).reshape(3, 1, 1), "shift"), (SCALE.astype(np.float32).reshape(3, 1, 1), "scale"),
        (W1, "w1"), (B1, "b1"), (W2, "w2"), (B2, "b2"),
        (np.repeat(HEADS[0], head_channels, axis=0), "h0"), (np.repeat(HEADS[1], head_channels, axis=0), "h1")]]
    head_inputs = [[], []]
    if head_bias is not None:
        inits.append(numpy_helper.from_array(np.full(head_channels, head_bias, np.float32), "hb"))
        head_inputs = [["hb"], ["hb"]]
    nodes = [
        helper.make_node("Sub", ["image", "shift"], ["shifted"]),
        helper.make_node("Div", ["shifted", "scale"], ["scaled"]),
        helper.make_node("Conv", ["scaled", "w1", "b1"], ["conv1"], kernel_shape=[3, 3], strides=[stride1, stride1],
                         pads=[1, 1, 1, 1]),
        helper.make_node("Relu", ["conv1"], ["feat0"]),
        helper.make_node("MaxPool", ["feat0"], ["pool"], kernel_shape=[2, 2], strides=[2, 2]),
        helper.make_node("Conv", ["pool", "w2", "b2"], ["conv2"], kernel_shape=[3, 3], pads=[1, 1, 1, 1]),
        helper.make_node("Relu", ["conv2"], ["feat1"]),
        helper.make_node("Conv", ["feat0", "h0"] + head_inputs[0], ["lpips_head0"], kernel_shape=[1, 1]),
        helper.make_node("Conv", [head1_source, "h1"] + head_inputs[1], ["lpips_head1"], kernel_shape=[1, 1]),
    ]
    # Output names other than ours: Identity nodes renaming them.
    graph_outputs = []
    for name in outputs:
        if name not in ("feat0", "feat1", "lpips_head0", "lpips_head1"):
            nodes.append(helper.make_node("Identity", ["feat" + name[-1]], [name]))
        graph_outputs.append(helper.make_tensor_value_info(name, TensorProto.FLOAT, [1, None, None, None]))
    graph = helper.make_graph(nodes, "tiny_lpips",
                              [helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, "H", "W"])],
                              graph_outputs, inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 11)])
    model.ir_version = 7
    onnx.checker.check_model(model)
    onnx.save(model, path)


# ---- The same network in numpy, float64 ----
def conv(x, w, b, stride=1, pad=0):
    """x: C x H x W; w: O x C x K x K. Sum over the kernel taps of channel contractions."""
    x = np.pad(x, ((0, 0), (pad, pad), (pad, pad)))
    k = w.shape[2]
    ho, wo = (x.shape[1] - k) // stride + 1, (x.shape[2] - k) // stride + 1
    out = np.zeros((w.shape[0], ho, wo))
    for dy in range(k):
        for dx in range(k):
            window = x[:, dy:dy + stride * (ho - 1) + 1:stride, dx:dx + stride * (wo - 1) + 1:stride]
            out += np.einsum("oc,chw->ohw", w[:, :, dy, dx].astype(np.float64), window)
    return out + (0 if b is None else b.astype(np.float64)[:, None, None])


def max_pool_2x2(x):
    ho, wo = x.shape[1] // 2, x.shape[2] // 2
    taps = [x[:, dy:dy + 2 * ho:2, dx:dx + 2 * wo:2] for dy in range(2) for dx in range(2)]
    return np.max(np.stack(taps), axis=0)


def features(rgb8):
    x = rgb8.astype(np.float64).transpose(2, 0, 1) / 255.0 * 2.0 - 1.0  # RGB, [-1, 1]
    x = (x - SHIFT[:, None, None]) / SCALE[:, None, None]
    f0 = np.maximum(conv(x, W1, B1, stride=2, pad=1), 0)
    f1 = np.maximum(conv(max_pool_2x2(f0), W2, B2, pad=1), 0)
    return [f0, f1]


def lpips_reference(a8, b8):
    total = 0.0
    for fa, fb, head in zip(features(a8), features(b8), HEADS):
        na = fa / (np.sqrt((fa ** 2).sum(axis=0, keepdims=True)) + 1e-10)
        nb = fb / (np.sqrt((fb ** 2).sum(axis=0, keepdims=True)) + 1e-10)
        total += (head.astype(np.float64).reshape(-1, 1, 1) * (na - nb) ** 2).sum(axis=0).mean()
    return total


def write_png(path, rgb8):
    h, w, _ = rgb8.shape
    raw = b"".join(b"\x00" + rgb8[y].tobytes() for y in range(h))

    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
                chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def run(*args):
    r = subprocess.run([TOOL, "eval", "render", *args], capture_output=True, text=True)
    return r.returncode, r.stdout, r.stderr


with tempfile.TemporaryDirectory() as tmp:
    gt_dir, est_dir = os.path.join(tmp, "gt"), os.path.join(tmp, "est")
    os.makedirs(gt_dir)
    os.makedirs(est_dir)
    H, W = 19, 23  # odd sizes: the stride-2 conv and the pooling drop and pad edges
    expected = {}
    for frame in range(3):
        gt = rng.integers(0, 256, (H, W, 3), dtype=np.uint8)
        est = np.clip(gt.astype(int) + rng.integers(-60, 61, gt.shape), 0, 255).astype(np.uint8)
        if frame == 2:
            est = gt.copy()  # identical images: LPIPS 0
        write_png(os.path.join(gt_dir, f"frame{frame:06d}.png"), gt)
        write_png(os.path.join(est_dir, f"render_{frame:04d}.png"), est)
        expected[frame] = lpips_reference(gt, est)
    expected_mean = sum(expected.values()) / len(expected)
    check(expected[0] > 1e-3 and expected[1] > 1e-3, f"the reference distances are not trivially small: {expected}")

    model = os.path.join(tmp, "tiny_lpips.onnx")
    build_model(model)
    sha = hashlib.sha256(open(model, "rb").read()).hexdigest()

    # JSON: mean and per frame against numpy; the model's path and sha256 recorded.
    rc, out, err = run("--gt", gt_dir, "--est", est_dir, "--lpips-model", model, "--json")
    check(rc == 0, f"eval render with the model exits 0 (rc {rc}, stderr: {err.strip()})")
    if rc == 0:
        j = json.loads(out)
        got = j["result"]["lpips"]
        print(f"LPIPS mean: unislam {got!r}, numpy {expected_mean!r}, relative difference "
              f"{abs(got - expected_mean) / expected_mean:.2e} (tolerance {REL_TOL:g})")
        check(abs(got - expected_mean) <= REL_TOL * expected_mean, f"mean LPIPS {got} vs numpy {expected_mean}")
        for f in j["result"]["per_frame"]:
            want = expected[f["frame"]]
            check(abs(f["lpips"] - want) <= REL_TOL * want + 1e-12, f"frame {f['frame']}: {f['lpips']} vs numpy {want}")
        same = j["result"]["per_frame"][2]
        check(same["frame"] == 2 and abs(same["lpips"]) < 1e-12, f"identical images give LPIPS 0: {same}")
        opts = j["options"]["lpips"]
        check(opts["model"] == model and opts["sha256"] == sha, f"options.lpips records the model and sha256: {opts}")
        check(opts["layers"] == 2 and opts["channels"] == [4, 5], f"options.lpips has the layers' channels: {opts}")
        inputs = [i for i in j["inputs"] if i["role"] == "lpips_model"]
        check(len(inputs) == 1 and inputs[0]["sha256"] == sha, f"inputs list the model with its sha256: {inputs}")
        check(sha in j["result"]["lpips_status"], f"lpips_status names the model: {j['result']['lpips_status']}")

    # Text: an LPIPS row with the mean, and the model's hash under the table.
    rc, out, err = run("--gt", gt_dir, "--est", est_dir, "--lpips-model", model)
    row = [line for line in out.splitlines() if line.startswith("LPIPS ")]
    check(rc == 0 and len(row) == 1 and row[0].split()[1:] == [f"{expected_mean:.4f}", "3"],
          f"text row 'LPIPS {expected_mean:.4f} 3': {row}")
    check(sha in out, "the text output names the model's sha256")

    # Without the flag: unchanged (null, unavailable, no per-frame key).
    rc, out, err = run("--gt", gt_dir, "--est", est_dir, "--json")
    j = json.loads(out) if rc == 0 else {}
    check(rc == 0 and j["result"]["lpips"] is None and j["result"]["lpips_status"].startswith("unavailable") and
          "lpips" not in j["result"]["per_frame"][0] and "lpips" not in j["options"],
          "without --lpips-model LPIPS is null and unavailable")
    rc, out, err = run("--gt", gt_dir, "--est", est_dir)
    check(any(line.split() == ["LPIPS", "n/a"] for line in out.splitlines()), "without the flag the text says n/a")

    # Bad model files: exit 1, the message names the file and what was wrong.
    def expect_error(path, needle, what, gt=gt_dir, est=est_dir):
        rc, out, err = run("--gt", gt, "--est", est, "--lpips-model", path)
        ok = rc == 1 and path in err and needle in err
        check(ok, f"{what}: exit 1 naming {os.path.basename(path)} and '{needle}' (rc {rc}, stderr: {err.strip()})")

    expect_error(os.path.join(tmp, "missing.onnx"), "no such file", "missing model")
    corrupt = os.path.join(tmp, "corrupt.onnx")
    with open(corrupt, "wb") as f:
        f.write(open(model, "rb").read()[:200])  # truncated protobuf
    expect_error(corrupt, "cannot import it as an ONNX model", "truncated model")
    variants = [
        ("renamed.onnx", dict(outputs=("out0", "out1", "lpips_head0", "lpips_head1")), "no output named feat0"),
        ("no_head.onnx", dict(outputs=("feat0", "feat1", "lpips_head0")), "feat1 has no head"),
        ("gap.onnx", dict(outputs=("feat0", "lpips_head0", "lpips_head1")), "'lpips_head1' but no output feat1"),
        ("extra.onnx", dict(outputs=("feat0", "feat1", "lpips_head0", "lpips_head1", "logits1")),
         "unexpected output 'logits1'"),
        ("bias.onnx", dict(head_bias=0.5), "lpips_head0 has a non-zero bias"),
        ("two_channels.onnx", dict(head_channels=2), "lpips_head0 has weights of shape 2x4x1x1"),
        ("wrong_tensor.onnx", dict(head1_source="conv2"), "lpips_head1 is not the 1x1 convolution of feat1"),
    ]
    for name, kwargs, needle in variants:
        path = os.path.join(tmp, name)
        build_model(path, **kwargs)
        expect_error(path, needle, name)

    # An image too small for the network is an error, not a number: 11x11 (SSIM's window) through a
    # stride-16 convolution gives a 1x1 map, which the 2x2 pooling cannot take.
    small_gt, small_est = os.path.join(tmp, "small_gt"), os.path.join(tmp, "small_est")
    os.makedirs(small_gt)
    os.makedirs(small_est)
    write_png(os.path.join(small_gt, "frame0.png"), np.zeros((11, 11, 3), np.uint8))
    write_png(os.path.join(small_est, "frame0.png"), np.zeros((11, 11, 3), np.uint8))
    strided = os.path.join(tmp, "stride16.onnx")
    build_model(strided, stride1=16)
    expect_error(strided, "cannot run on a 11x11 image", "11x11 image", gt=small_gt, est=small_est)

if failures:
    print(f"test_lpips: {len(failures)} check(s) failed", file=sys.stderr)
    sys.exit(1)
print("test_lpips: all checks passed")
