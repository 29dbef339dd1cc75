"""Installed outside the repository, the theory is sedtrack.model and nothing named `model`
is installed; the tutorial runs against the installed package.  Each case installs the
project (without its dependencies, which come from this environment) into a fresh virtual
environment, once as a wheel and once editable."""

import site
import subprocess
import sys
import venv
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

CHECK = """
import importlib.util, sedtrack, sedtrack.model
from sedtrack.model import ContactParams
assert importlib.util.find_spec("model") is None, "a top-level `model` is importable"
print(sedtrack.model.__file__)
"""


@pytest.mark.slow
@pytest.mark.parametrize("editable", [False, True], ids=["wheel", "editable"])
def test_installed_package_has_no_top_level_model(tmp_path, editable):
    env = tmp_path / "venv"
    venv.create(env, with_pip=False)
    python = env / "bin" / "python"
    libs = next(env.glob("lib/python*/site-packages"))
    (libs / "deps.pth").write_text("\n".join(site.getsitepackages()) + "\n")  # numpy & co.
    install = [
        sys.executable,
        "-m",
        "pip",
        "--python",
        str(python),
        "install",
        "-q",
        "--no-deps",
        "-e" if editable else "",
        str(REPO),
    ]
    subprocess.run([a for a in install if a], check=True, capture_output=True, text=True)
    away = tmp_path / "elsewhere"
    away.mkdir()
    out = subprocess.run([str(python), "-c", CHECK], cwd=away, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    where = Path(out.stdout.strip())
    if editable:  # the repository's folder model/ (or its link sedtrack/model), installed name
        assert where.resolve() == (REPO / "model" / "__init__.py").resolve()
    else:
        assert where == libs / "sedtrack" / "model" / "__init__.py"
    tutorial = subprocess.run(
        [str(python), str(REPO / "docs" / "tutorial.py")], cwd=away, capture_output=True, text=True
    )
    assert tutorial.returncode == 0, tutorial.stderr
