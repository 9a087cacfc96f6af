# psnr / ssim / ms_ssim on numpy images against `unislam eval render --json` on the same images
# written as PNG files; eval.render against the tool.
import numpy as np
import pytest

import unislam
from conftest import cli_error, cli_json
from pngs import write_png

SIDE = 176  # MS-SSIM needs both sides above 160


@pytest.fixture(scope="module")
def image_dirs(tmp_path_factory):
    root = tmp_path_factory.mktemp("renders")
    gt, est = root / "gt", root / "est"
    gt.mkdir()
    est.mkdir()
    rng = np.random.default_rng(7)
    images = []
    for k in range(2):
        yy, xx = np.mgrid[0:SIDE, 0:SIDE]
        a = np.stack([(xx * 3 + k * 40) % 256, (yy * 2) % 256, (xx + yy) % 256], axis=-1).astype(np.uint8)
        b = np.clip(a.astype(int) + rng.integers(-20, 21, a.shape), 0, 255).astype(np.uint8)
        depth = np.where(xx < SIDE // 2, 1000, 0).astype(np.uint16)  # valid depth on the left half
        write_png(gt / f"frame{k:06d}.png", a)
        write_png(gt / f"depth{k:06d}.png", depth)
        write_png(est / f"frame{k:06d}.png", b)
        images.append((a, b, depth > 0))
    return gt, est, images


def test_render_equals_the_tool(image_dirs):
    gt, est, _ = image_dirs
    assert unislam.eval.render(gt, est) == cli_json("eval", "render", "--gt", gt, "--est", est)
    assert unislam.eval.render(gt, est, every=2) == cli_json("eval", "render", "--gt", gt, "--est", est,
                                                             "--every", 2)


def test_image_metrics_equal_the_tools_per_frame_scores(image_dirs):
    gt, est, images = image_dirs
    frames = cli_json("eval", "render", "--gt", gt, "--est", est)["result"]["per_frame"]
    assert len(frames) == len(images)
    for f, (a, b, valid) in zip(frames, images):
        assert unislam.psnr(a, b) == f["psnr_db"]
        assert unislam.psnr(a, b, mask=valid) == f["psnr_valid_depth_db"]
        assert unislam.ssim(a, b) == f["ssim"]
        assert unislam.ms_ssim(a, b) == f["ms_ssim"]
        # float images in [0, 1] are taken as they are: uint8 / 255 in float32 is what the tool reads.
        assert unislam.psnr(a.astype(np.float32) / np.float32(255), b.astype(np.float32) / np.float32(255)) == f["psnr_db"]
    a = images[0][0]
    assert unislam.psnr(a, a) == 100.0  # the cap
    assert unislam.psnr(a, images[0][1]) != unislam.psnr(images[0][1], images[1][0])


def test_image_errors(image_dirs, tmp_path):
    a = image_dirs[2][0][0]
    with pytest.raises(ValueError):
        unislam.psnr(a, a[:100])
    with pytest.raises(ValueError, match="160"):
        unislam.ms_ssim(a[:100, :100], a[:100, :100])
    with pytest.raises(ValueError, match="uint8 or float"):
        unislam.ssim(a.astype(np.int32), a.astype(np.int32))
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ValueError) as e:
        unislam.eval.render(empty, image_dirs[1])
    assert str(e.value) == cli_error("eval", "render", "--gt", empty, "--est", image_dirs[1])
