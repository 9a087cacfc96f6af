# Shared fixtures of the Python module's tests (python/CMakeLists.txt runs them under the ctest
# label `python`): the tool (UNISLAM_BIN) whose --json output every test compares with, and one
# small synthetic sequence with one 10-frame run of the tool on it, made once per session.
import json
import os
import subprocess

import pytest

import unislam

BIN = os.environ.get("UNISLAM_BIN", "unislam")
if os.sep in BIN:  # a path stays valid when a test changes directory
    BIN = os.path.abspath(BIN)
SOURCE_DIR = os.environ.get("UNISLAM_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
# Small enough for seconds: 64x48 pixels, 12 frames (runs use 10 of them), a coarse scene mesh
# (--max-edge 0.2) and short runs (few iterations, a coarse marching-cubes grid).
SIZE = "64x48"
FRAMES = 12
RUN_FRAMES = 10
RUN_OPTIONS = {"mapping.iterations": 4, "mapping.first_frame_iterations": 10, "tracking.iterations": 6,
               "mesh.voxel_m": 0.06}
RUN_SETS = ["--set", "mapping.iterations=4", "--set", "mapping.first_frame_iterations=10",
            "--set", "tracking.iterations=6", "--set", "mesh.voxel_m=0.06"]


def cli(*args):
    return subprocess.run([BIN, *map(str, args)], capture_output=True, text=True)


def cli_json(*args):
    """The tool's --json output, parsed as the module parses its own dicts (json.loads)."""
    r = cli(*args, "--json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def cli_error(*args):
    """The message of the tool's one error line for bad input (exit 1)."""
    r = cli(*args)
    assert r.returncode == 1, (r.returncode, r.stderr)
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("unislam: error: "), last
    return last[len("unislam: error: "):]


@pytest.fixture(scope="session")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("unislam")


@pytest.fixture(scope="session")
def room(work):
    """A clean synthetic room in the Replica layout (tool-made)."""
    out = work / "room"
    cli_json("synth", "--scene", "room", "--out", out, "--frames", FRAMES, "--size", SIZE, "--seed", 3,
             "--max-edge", 0.2)
    return out


@pytest.fixture(scope="session")
def room_tum(work):
    """The same room in the TUM layout (PNG colour, timestamps)."""
    out = work / "room_tum"
    cli_json("synth", "--scene", "room", "--out", out, "--frames", FRAMES, "--size", SIZE, "--seed", 3,
             "--max-edge", 0.2, "--format", "tum")
    return out


@pytest.fixture(scope="session")
def cli_run(work, room):
    """The tool's 10-frame fast run on `room`."""
    out = work / "run_cli"
    r = cli("run", "--data", room, "--out", out, "--preset", "fast", "--frames", RUN_FRAMES, "--seed", 0, *RUN_SETS)
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture(scope="session")
def py_run(work, room):
    """The same run from Python: (its folder, the returned stats, the progress reports)."""
    seen = []
    stats = unislam.run(room, work / "run_py", preset="fast", options=RUN_OPTIONS, frames=RUN_FRAMES, seed=0,
                        progress=seen.append)
    return work / "run_py", stats, seen
