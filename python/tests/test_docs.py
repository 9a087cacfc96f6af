# The example of docs/python.md ("Example: a directory of runs"), extracted from the doc and run
# on two 10-frame runs; its table must hold the numbers `unislam eval traj` gives for each run.
import contextlib
import io
import os
import re

import unislam  # noqa: F401  (the example imports it too)
from conftest import SOURCE_DIR, cli_json


def example_code():
    text = open(os.path.join(SOURCE_DIR, "docs", "python.md"), encoding="utf-8").read()
    section = text.split("## Example: a directory of runs", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_docs_example_runs(tmp_path, room, cli_run, py_run, monkeypatch):
    os.makedirs(tmp_path / "data")
    os.makedirs(tmp_path / "runs")
    os.symlink(room, tmp_path / "data" / "room")
    os.symlink(cli_run, tmp_path / "runs" / "fast-seed0")
    os.symlink(py_run[0], tmp_path / "runs" / "python")
    monkeypatch.chdir(tmp_path)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(example_code(), "docs/python.md", "exec"), {"__name__": "__main__"})
    lines = out.getvalue().splitlines()
    assert lines[0].split("|")[0].strip() == "run" and len(lines) == 3
    ate = cli_json("eval", "traj", "--gt", room / "traj.txt", "--est", cli_run / "traj.txt")["result"]["ate_m"]["rmse"]
    row = [c.strip() for c in lines[1].split("|")]
    assert row[0] == "fast-seed0" and row[1] == f"{100 * ate:.3f}"
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert not (tmp_path / "ate.svg").exists()
    else:
        assert (tmp_path / "ate.svg").stat().st_size > 0
