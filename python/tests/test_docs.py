"""The documentation runs as written: the README's Python program (from a fresh working
folder that has the repository's examples), every docstring example of the package
(doctest, from the repository's root) and the scripts in python/examples/."""

import doctest
import importlib
import os
import re
import subprocess
import sys

import pytest

from conftest import REPO


def readme_python_blocks():
    text = (REPO / "README.md").read_text()
    section = text[text.index("### From Python"):]
    section = section[: section.index("\n### ", 1)]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


def test_the_readme_python_program_runs_as_written(tmp_path):
    blocks = readme_python_blocks()
    assert blocks, "no ```python block in the README's Python section"
    (tmp_path / "examples").symlink_to(REPO / "examples")
    script = tmp_path / "readme.py"
    script.write_text(blocks[0])
    out = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "planned" in out.stdout and "λ = " in out.stdout
    assert (tmp_path / "model.json").exists()


@pytest.mark.parametrize("module", ["mmp", "mmp.gym", "mmp._convert", "mmp.distributed", "mmp.osm"])
def test_docstring_examples(module, monkeypatch):
    monkeypatch.chdir(REPO)
    m = importlib.import_module(module)
    result = doctest.testmod(m, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, result


def test_examples_run(tmp_path):
    for script in sorted((REPO / "python/examples").glob("*.py")):
        out = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                             text=True, env={**os.environ, "MPLBACKEND": "Agg"})
        assert out.returncode == 0, (script.name, out.stderr)
        if script.name == "osm_routes.py":
            assert "Helsinki:" in out.stdout and "learned (bundle" in out.stdout
            assert "shortest distance:" in out.stdout and "fastest time:" in out.stdout
        if script.name == "taxi_and_nav.py":
            assert "Taxi: expert return" in out.stdout and "navigation:" in out.stdout
            assert "np.float64" not in out.stdout
