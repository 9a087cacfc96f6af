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
