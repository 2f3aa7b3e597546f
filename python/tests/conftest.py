import json
import os
import pathlib
import shutil
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def mmp_binary():
    """The `mmp` command: $MMP_BIN (CI sets it) or the repository's release build."""
    env = os.environ.get("MMP_BIN")
    if env:
        assert pathlib.Path(env).exists(), f"MMP_BIN={env} does not exist"
        return env
    p = REPO / "target" / "release" / "mmp"
    if p.exists():
        return str(p)
    found = shutil.which("mmp")
    if found:
        return found
    pytest.skip("the mmp binary is not built (cargo build --release)")


@pytest.fixture
def cli():
    binary = mmp_binary()

    def run(*args, ok=True):
        out = subprocess.run([binary, *map(str, args)], capture_output=True, text=True)
        if ok:
            assert out.returncode == 0, out.stderr
        return out

    return run


@pytest.fixture
def repo():
    return REPO


def load_json(p):
    return json.loads(pathlib.Path(p).read_text())
