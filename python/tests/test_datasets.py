# open_dataset against `unislam dataset info --json` and against the files themselves (PNG decoded
# by the tests' own reader, poses from the ground-truth file).
import numpy as np
import pytest

import unislam
from conftest import FRAMES, cli_error, cli_json
from pngs import read_png


def test_summary_equals_dataset_info(room, room_tum):
    for folder in (room, room_tum):
        ds = unislam.open_dataset(folder)
        info = cli_json("dataset", "info", "--data", folder)
        assert len(ds) == info["frames"] == FRAMES
        assert ds.type == info["type"]
        assert ds.camera == info["intrinsics"]
        assert ds.depth_scale == info["depth_scale"]
        assert ds.has_ground_truth == info["has_ground_truth"]
        frames = list(ds)
        assert [f.index for f in frames] == list(range(FRAMES))
        assert frames[0].timestamp == info["first_timestamp"] and frames[-1].timestamp == info["last_timestamp"]
        assert frames[-1].camera == info["intrinsics"]
        assert np.array_equal(frames[0].pose[:3, 3], info["first_pose"]["t"])


def test_frames_are_the_files(room_tum):
    ds = unislam.open_dataset(room_tum)  # synth's own folder: poses in the mesh's frame
    assert ds.type == "synthetic"
    gt_poses, gt_stamps = unislam.read_trajectory(room_tum / "groundtruth.txt")
    for i in (0, 5, -1):
        f = ds[i]
        assert f.rgb.dtype == np.uint8 and f.rgb.shape == (48, 64, 3)
        assert np.array_equal(f.rgb, read_png(f.color_path))
        raw = read_png(f.depth_path)
        assert f.depth.dtype == np.float32 and f.depth.shape == raw.shape
        assert np.array_equal(f.depth == 0, raw == 0)
        assert np.allclose(f.depth, raw / ds.depth_scale, rtol=1e-6, atol=0)
        assert np.array_equal(f.pose, gt_poses[i]) and f.timestamp == gt_stamps[i]
    poses, stamps = ds.ground_truth()
    assert np.array_equal(poses, gt_poses) and np.array_equal(stamps, gt_stamps)
    with pytest.raises(IndexError):
        ds[FRAMES]
    # Read as a TUM folder, the poses are relative to the first frame (dataset.tum_first_pose_identity).
    tum = unislam.open_dataset(room_tum, type="tum")
    assert tum.type == "tum"
    first_inv = np.linalg.inv(gt_poses[0])
    for i in (0, 7):
        assert np.allclose(tum[i].pose, first_inv @ gt_poses[i], atol=1e-12)


def test_dataset_options(room):
    ds = unislam.open_dataset(room, options={"dataset.stride": 2})
    assert len(ds) == cli_json("dataset", "info", "--data", room, "--set", "dataset.stride=2")["frames"] == FRAMES // 2
    with pytest.raises(ValueError, match="dataset.bogus"):
        unislam.open_dataset(room, options={"dataset.bogus": 1})


def test_bad_folder_raises_the_tools_message(tmp_path):
    with pytest.raises(ValueError) as e:
        unislam.open_dataset(tmp_path)
    assert str(tmp_path) in str(e.value)
    assert str(e.value) == cli_error("dataset", "info", "--data", tmp_path)
    with pytest.raises(ValueError) as e:
        unislam.open_dataset(tmp_path, type="nonsense")
    assert str(e.value) == cli_error("dataset", "info", "--data", tmp_path, "--dataset", "nonsense")
