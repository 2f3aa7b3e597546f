import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def mmp_binary():
    """The `mmp` command of this repository: $MMP_BIN (CI sets it) or its release build —
    never one found on PATH, which may be another version. Missing, the tests that need it
    fail: they are not skipped."""
    env = os.environ.get("MMP_BIN")
    if env:
        assert pathlib.Path(env).exists(), f"MMP_BIN={env} does not exist"
        return env
    p = REPO / "target" / "release" / "mmp"
    assert p.exists(), f"{p} is not built: run `cargo build --release` (or set MMP_BIN)"
    return str(p)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """With MMP_NO_SKIPS=1 (CI sets it) a skipped test is a failure: a suite that passes
    while tests did not run is not a pass."""
    outcome = yield
    report = outcome.get_result()
    if os.environ.get("MMP_NO_SKIPS") == "1" and report.skipped:
        report.outcome = "failed"
        report.longrepr = f"skipped, and MMP_NO_SKIPS=1 forbids skips: {report.longrepr}"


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
