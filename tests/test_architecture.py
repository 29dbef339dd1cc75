"""The house rules of docs/architecture.md, as checks that can fail."""

import ast
from pathlib import Path

import pytest

from tests.architecture import REPO, installed_layout, lint_imports

pytest.importorskip("importlinter")


def test_the_import_contracts_hold(tmp_path):
    result = lint_imports(installed_layout(REPO, tmp_path))
    assert result.returncode == 0, result.stdout + result.stderr
    assert "broken" not in result.stdout.lower().replace("0 broken", "")


# module: its path inside the installed package (the theory is its subpackage model there)
@pytest.mark.parametrize(
    ("module", "planted", "contract"),
    [
        # a file reader that reaches up into the command line
        ("files/names.py", "import sedtrack.cli\n", "The stages import downwards only"),
        # the theory importing the experiment side
        (
            "model/contact/params.py",
            "import sedtrack.files.units\n",
            "The stages import downwards only",
        ),
        # tracking leaning on the renderer, and on the model it measures
        (
            "tracking/detect.py",
            "import sedtrack.scenes.render\n",
            "A measurement leans neither on the model it tests nor on the renderer",
        ),
        (
            "tracking/detect.py",
            "import sedtrack.model.contact\n",
            "A measurement leans neither on the model it tests nor on the renderer",
        ),
    ],
)
def test_a_planted_reverse_import_breaks_a_contract(tmp_path, module, planted, contract):
    tree = installed_layout(REPO, tmp_path)
    target = tree / "sedtrack" / module
    target.write_text(target.read_text() + "\n" + planted)
    result = lint_imports(tree)
    assert result.returncode != 0
    assert f"{contract} BROKEN" in result.stdout


def _absolute_model_imports(path: Path) -> list[str]:
    """``import model…`` / ``from model… import`` statements (absolute) in one file."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names if a.name.split(".")[0] == "model"]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module.split(".")[0] == "model":
                found.append(node.module)
    return found


def test_nothing_imports_the_theory_under_the_bare_name_model():
    """From the repository root the folder model/ would load a second time as `model`, with
    classes of its own: inside it imports are relative, elsewhere `sedtrack.model`."""
    files = [p for d in ("model", "sedtrack", "tests") for p in (REPO / d).rglob("*.py")]
    assert len(files) > 100
    bad = {str(p.relative_to(REPO)): m for p in files if (m := _absolute_model_imports(p))}
    assert bad == {}


def test_the_check_sees_a_bare_model_import(tmp_path):
    planted = tmp_path / "x.py"
    planted.write_text("import os\nfrom model.contact import simulate\n")
    assert _absolute_model_imports(planted) == ["model.contact"]
