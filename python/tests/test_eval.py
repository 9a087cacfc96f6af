# unislam.eval.* against `unislam eval ... --json` on the same input: the same dict, every
# number to the last digit; bad input raises ValueError with the tool's message.
import numpy as np
import pytest

import unislam
from unislam import eval as ev
from conftest import cli_error, cli_json


def test_traj_equals_the_tool(room, cli_run):
    gt, est = room / "traj.txt", cli_run / "traj.txt"
    assert ev.traj(gt, est) == cli_json("eval", "traj", "--gt", gt, "--est", est)
    got = ev.traj(str(gt), str(est), align="sim3", rpe_delta=2, t_offset=0.0, assoc="index")
    assert got == cli_json("eval", "traj", "--gt", gt, "--est", est, "--align", "sim3", "--rpe-delta", 2,
                           "--assoc", "index")
    assert got["options"]["alignment"] == "sim3" and got["options"]["rpe_delta"] == 2


def test_traj_on_arrays_equals_the_tool_on_files(room_tum, cli_run, tmp_path):
    gt = room_tum / "groundtruth.txt"
    poses, stamps = unislam.read_trajectory(gt)
    est_poses, _ = unislam.read_trajectory(cli_run / "traj.txt")
    # The estimate with the ground truth's timestamps, as a TUM file for the tool.
    unislam.write_trajectory(tmp_path / "est_tum.txt", est_poses, stamps[:10], format="tum")
    est_back = unislam.read_trajectory(tmp_path / "est_tum.txt")
    tool = cli_json("eval", "traj", "--gt", gt, "--est", tmp_path / "est_tum.txt", "--rpe-delta", 0.05,
                    "--rpe-delta-unit", "m")
    got = ev.traj((poses, stamps), est_back, rpe_delta=0.05, rpe_delta_unit="m")
    assert got["options"] == tool["options"] and got["options"]["association"] == "tum"
    assert got["result"] == tool["result"]
    assert got["inputs"] == []  # arrays have no file to record
    mixed = ev.traj(gt, est_back, rpe_delta=0.05, rpe_delta_unit="m")
    assert mixed["result"] == tool["result"] and mixed["inputs"] == tool["inputs"][:1]


def test_traj_bad_values(room, cli_run):
    with pytest.raises(ValueError, match="align: expected se3|sim3|none, got affine"):
        ev.traj(room / "traj.txt", cli_run / "traj.txt", align="affine")
    with pytest.raises(ValueError, match="rpe_delta_unit"):
        ev.traj(room / "traj.txt", cli_run / "traj.txt", rpe_delta_unit="s")
    with pytest.raises(ValueError, match=r"\(N, 4, 4\)"):
        ev.traj(np.zeros((2, 3)), cli_run / "traj.txt")


def test_mesh_equals_the_tool(room, cli_run):
    gt, rec = room / "mesh.ply", cli_run / "mesh.ply"
    got = ev.mesh(gt, rec, data=room, samples=4000, seed=1)
    assert got == cli_json("eval", "mesh", "--gt", gt, "--est", rec, "--data", room, "--samples", 4000,
                           "--seed", 1)
    got = ev.mesh(gt, rec, protocol="co-slam", samples=3000, icp=False, overrides={"fscore_threshold_m": 0.04})
    assert got == cli_json("eval", "mesh", "--gt", gt, "--est", rec, "--protocol", "co-slam", "--samples", 3000,
                           "--no-icp", "--set", "fscore_threshold_m=0.04")


def test_mesh_bad_file_raises_the_tools_message(room, tmp_path):
    bad = tmp_path / "bad.ply"
    bad.write_text("ply\nformat ascii 1.0\nelement vertex 1\n")
    with pytest.raises(ValueError) as e:
        ev.mesh(room / "mesh.ply", bad, samples=1000)
    assert "bad.ply" in str(e.value)
    assert str(e.value) == cli_error("eval", "mesh", "--gt", room / "mesh.ply", "--est", bad, "--samples", 1000)


def test_depth_l1_equals_the_tool(room, cli_run, tmp_path):
    gt, rec = room / "mesh.ply", cli_run / "mesh.ply"
    got = ev.depth_l1(gt, rec, views=4, seed=2, use_unseen=False, poses_out=tmp_path / "views_py.txt")
    tool = cli_json("eval", "depth-l1", "--gt", gt, "--est", rec, "--views", 4, "--seed", 2, "--no-unseen",
                    "--poses-out", tmp_path / "views_cli.txt")
    assert got == tool
    assert (tmp_path / "views_py.txt").read_bytes() == (tmp_path / "views_cli.txt").read_bytes()
    got = ev.depth_l1(gt, rec, poses_in=tmp_path / "views_cli.txt", icp=False, variant="gt-valid")
    assert got == cli_json("eval", "depth-l1", "--gt", gt, "--est", rec, "--poses-in", tmp_path / "views_cli.txt",
                           "--no-icp", "--variant", "gt-valid")
    with pytest.raises(ValueError, match="views must be > 0"):
        ev.depth_l1(gt, rec, views=0)
    # 12 frames of the room leave most of it unseen: no view avoids the unseen points.
    with pytest.raises(ValueError) as e:
        ev.depth_l1(gt, rec, views=4, data=room, overrides=["depth_l1.max_rejections=20"])
    assert "unseen.ply" in str(e.value)
    assert str(e.value) == cli_error("eval", "depth-l1", "--gt", gt, "--est", rec, "--views", 4, "--data", room,
                                     "--set", "depth_l1.max_rejections=20")
