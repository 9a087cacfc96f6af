# run() against `unislam run`: a 10-frame run from Python writes the tool's traj.txt byte for byte.
import json

import pytest

import unislam
from conftest import RUN_FRAMES, RUN_OPTIONS, cli_error


def test_run_equals_the_tool(py_run, cli_run):
    out, stats, seen = py_run
    for name in ("traj.txt", "traj_tum.txt", "traj_kitti.txt", "config.resolved.yaml"):
        assert (out / name).read_bytes() == (cli_run / name).read_bytes(), name
    assert stats == json.loads((out / "stats.json").read_text())
    tool_stats = json.loads((cli_run / "stats.json").read_text())
    assert len(stats["frames"]) == len(tool_stats["frames"]) == RUN_FRAMES
    assert [f["frame"] for f in seen] == list(range(RUN_FRAMES))
    assert all(s["frames_total"] == RUN_FRAMES for s in seen)


def test_run_errors(work, room, tmp_path):
    with pytest.raises(ValueError) as e:
        unislam.run(room, tmp_path / "a", options={"tracking.iterationz": 3}, frames=2)
    tool = cli_error("run", "--data", room, "--out", tmp_path / "b", "--preset", "fast", "--frames", 2,
                     "--set", "tracking.iterationz=3")
    assert "tracking.iterationz" in str(e.value)
    assert str(e.value) == tool.replace("--set", "options")  # the assignment's origin is named as given
    with pytest.raises(ValueError) as e:
        unislam.run(tmp_path / "nowhere", tmp_path / "c")
    assert str(e.value) == cli_error("run", "--data", tmp_path / "nowhere", "--out", tmp_path / "d")
    with pytest.raises(ValueError, match="frames must be >= 0"):
        unislam.run(room, tmp_path / "e", frames=-1)

    def stop(report):
        raise KeyboardInterrupt("stopped by the callback")

    with pytest.raises(KeyboardInterrupt, match="stopped by the callback"):
        unislam.run(room, tmp_path / "f", frames=3, options=RUN_OPTIONS, progress=stop)
