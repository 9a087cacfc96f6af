# read_trajectory / write_trajectory against numpy's own reading of the files and the tool's
# eval traj; the errors against the tool's messages.
import numpy as np
import pytest

import unislam
from conftest import cli_error, cli_json


def quat_to_matrix(q):
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def test_version_is_the_tools():
    from conftest import cli
    assert cli("--version").stdout.strip() == "unislam " + unislam.__version__


def nearest_rotations(m):
    """Each 3x3 block projected onto SO(3) (U V^T of its SVD), as the readers of 4x4 rows do."""
    out = m.copy()
    for k in range(len(m)):
        u, _, vt = np.linalg.svd(m[k, :3, :3])
        if np.linalg.det(u @ vt) < 0:
            u[:, 2] *= -1
        out[k, :3, :3] = u @ vt
    return out


def test_replica_file_reads_as_numpy_reads_it(cli_run):
    poses, stamps = unislam.read_trajectory(cli_run / "traj.txt")
    rows = np.loadtxt(cli_run / "traj.txt").reshape(-1, 4, 4)
    assert poses.dtype == np.float64 and poses.shape == rows.shape == (10, 4, 4)
    assert np.array_equal(poses[:, :, 3], rows[:, :, 3])  # translations and last row: the decimals as parsed
    assert np.allclose(poses, nearest_rotations(rows), rtol=0, atol=1e-14)
    assert np.array_equal(stamps, np.arange(10.0))  # no timestamps in the format: frame indices


def test_tum_file_reads_as_numpy_reads_it(room_tum):
    poses, stamps = unislam.read_trajectory(room_tum / "groundtruth.txt")
    rows = np.loadtxt(room_tum / "groundtruth.txt")
    assert np.array_equal(stamps, rows[:, 0])
    assert np.array_equal(poses[:, :3, 3], rows[:, 1:4])
    for p, r in zip(poses, rows):
        q = r[4:8] / np.linalg.norm(r[4:8])
        assert np.allclose(p[:3, :3], quat_to_matrix(q), rtol=0, atol=1e-14)
        assert np.array_equal(p[3], [0, 0, 0, 1])


def test_numpy_round_trip(tmp_path, cli_run):
    poses, _ = unislam.read_trajectory(cli_run / "traj.txt")
    stamps = 1403636579.5 + np.arange(len(poses)) / 30
    for fmt in ["replica", "kitti", "tum"]:
        path = tmp_path / f"t.{fmt}"
        unislam.write_trajectory(path, poses, stamps, format=fmt)
        back, back_stamps = unislam.read_trajectory(path, format=fmt)
        assert np.array_equal(back[:, :3, 3], poses[:, :3, 3])  # shortest round-trip decimals
        assert np.allclose(back, poses, rtol=0, atol=1e-14)   # rotations re-projected / via quaternions
        expected_stamps = stamps if fmt == "tum" else np.arange(len(poses))
        assert np.array_equal(back_stamps, expected_stamps)
    # A file Python wrote reads in the tool as Python wrote it: the same ATE as the arrays give.
    unislam.write_trajectory(tmp_path / "copy.txt", poses, format="replica")
    tool = cli_json("eval", "traj", "--gt", cli_run / "traj.txt", "--est", tmp_path / "copy.txt")
    assert tool["result"]["ate_m"]["rmse"] < 1e-12
    assert unislam.eval.traj(cli_run / "traj.txt", tmp_path / "copy.txt") == tool


def test_bad_file_raises_the_tools_message(tmp_path, cli_run):
    bad = tmp_path / "bad.txt"
    bad.write_text("1 2 3\n")
    with pytest.raises(ValueError) as e:
        unislam.read_trajectory(bad)
    assert str(bad) in str(e.value)
    assert str(e.value) == cli_error("eval", "traj", "--gt", bad, "--est", cli_run / "traj.txt")
    missing = tmp_path / "missing.txt"
    with pytest.raises(ValueError, match="missing.txt"):
        unislam.read_trajectory(missing, format="tum")


def test_write_checks_shapes(tmp_path):
    with pytest.raises(ValueError, match=r"\(N, 4, 4\)"):
        unislam.write_trajectory(tmp_path / "x.txt", np.zeros((3, 3, 4)))
    with pytest.raises(ValueError, match="timestamps"):
        unislam.write_trajectory(tmp_path / "x.txt", np.tile(np.eye(4), (3, 1, 1)), np.zeros(2))
    with pytest.raises(ValueError, match="format"):
        unislam.write_trajectory(tmp_path / "x.txt", np.tile(np.eye(4), (3, 1, 1)), format="csv")
