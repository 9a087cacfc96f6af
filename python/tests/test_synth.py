# synth() against `unislam synth --json`: the same summary and byte-identical files.
import os

import pytest

import unislam
from conftest import cli_error, cli_json


def tree(root):
    out = {}
    for d, _, files in os.walk(root):
        for name in files:
            p = os.path.join(d, name)
            out[os.path.relpath(p, root)] = open(p, "rb").read()
    return out


@pytest.mark.parametrize("variant,fmt", [("clean", "tum"), ("sensor", "replica")])
def test_synth_equals_the_tool(tmp_path, variant, fmt):
    got = unislam.synth("office", tmp_path / "py", frames=4, size=(48, 32), variant=variant, seed=5, format=fmt)
    tool = cli_json("synth", "--scene", "office", "--out", tmp_path / "cli", "--frames", 4, "--size", "48x32",
                    "--variant", variant, "--seed", 5, "--format", fmt)
    assert got.pop("out") == str(tmp_path / "py") and tool.pop("out") == str(tmp_path / "cli")
    assert got == tool
    a, b = tree(tmp_path / "py"), tree(tmp_path / "cli")
    assert sorted(a) == sorted(b) and "unseen.ply" in a
    assert [k for k in a if a[k] != b[k]] == []


def test_synth_refuses_as_the_tool(tmp_path):
    (tmp_path / "mine.txt").write_text("not a sequence")
    with pytest.raises(ValueError) as e:
        unislam.synth("room", tmp_path, frames=2, size="32x24")
    assert str(tmp_path) in str(e.value)
    assert str(e.value) == cli_error("synth", "--scene", "room", "--out", tmp_path, "--frames", 2, "--size", "32x24")
    with pytest.raises(ValueError, match="variant 'blurry'"):
        unislam.synth("room", tmp_path / "x", frames=2, size="32x24", variant="blurry")
    with pytest.raises(ValueError, match="expected WxH"):
        unislam.synth("room", tmp_path / "x", frames=2, size="32")
    assert "room" in unislam.synth_scenes()


def test_the_gil_is_released_while_cpp_works(tmp_path):
    # A Python thread ticks every 2 ms while synth renders. Were the GIL held through the C++ work,
    # the thread could not tick until it ends: one gap of nearly the whole call.
    import threading
    import time

    ticks, stop = [], threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.002)

    t = threading.Thread(target=ticker)
    t.start()
    try:
        time.sleep(0.05)
        t0 = time.monotonic()
        unislam.synth("room", tmp_path / "s", frames=12, size=(96, 72), unseen=False)
        t1 = time.monotonic()
    finally:
        stop.set()
        t.join()
    inside = [x for x in ticks if t0 <= x <= t1]
    longest_gap = max(b - a for a, b in zip([t0] + inside, inside + [t1]))
    assert longest_gap < 0.5 * (t1 - t0), (longest_gap, t1 - t0)
