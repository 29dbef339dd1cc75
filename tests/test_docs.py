"""The documentation: generated pages match the code, the tutorial runs, every file the
code and the docs cite exists."""

import glob
import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "docs"))

import make_files_md  # noqa: E402  (docs/ is not a package)


def test_files_page_is_what_the_code_declares():
    committed = (REPO / "docs" / "files.md").read_text(encoding="utf-8")
    assert committed == make_files_md.page(), "docs/files.md is stale: run `make docs`"


def test_files_page_lists_every_declared_key_and_column():
    from sedtrack.files import schema
    from sedtrack.files.toml_schema import declared
    from sedtrack.scenes import scene

    page = make_files_md.page()
    for cls in (scene.Scene, scene.CameraSpec, *scene.EFFECTS.values()):
        for name, _, spec in declared(cls):
            if name == "name":  # a camera's name is its table's: [cameras.side]
                continue
            assert f"`{name}`" in page and spec.doc.split("`")[0][:20] in page
    from sedtrack.files.columns import ON_DISK

    for table in schema.TABLES.values():
        for col in table.columns:  # as written on disk, with its unit
            name = ON_DISK[col.name].disk if col.name in ON_DISK else col.name
            assert f"| `{name}` |" in page


def test_the_tutorial_runs(tmp_path):
    """From a scene to a fitted roughness, outside the repository (it writes its own scene)."""
    out = subprocess.run(
        [sys.executable, str(REPO / "docs" / "tutorial.py")],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    assert "exact" in out.stdout and "µm" in out.stdout


#: Paths a docstring, comment or page may cite, relative to the repository root.
CITED = re.compile(
    r"(?<![\w./-])((?:docs|reports|tests|model|sedtrack|data_samples)/[\w.*/-]*[\w*])"
)


def _cited_paths() -> dict[str, list[str]]:
    files = [
        p
        for d in ("sedtrack", "model", "tests", "docs")
        for p in (REPO / d).rglob("*")
        if p.suffix in (".py", ".md") and "_build" not in p.parts
    ]
    files += [REPO / "README.md", REPO / "data_samples" / "README.md", REPO / "Makefile"]
    cited: dict[str, list[str]] = {}
    for f in files:
        for m in CITED.finditer(f.read_text(encoding="utf-8", errors="replace")):
            ref = m.group(1).rstrip(".").replace("NN", "??")
            cited.setdefault(ref, []).append(str(f.relative_to(REPO)))
    return cited


#: Folders a make target writes and git ignores: cited as where to look after the build.
BUILT = ("docs/_build",)


def test_every_cited_file_exists():
    cited = _cited_paths()
    assert len(cited) > 50
    missing = {
        ref: where
        for ref, where in cited.items()
        if not ref.startswith(BUILT) and not glob.glob(str(REPO / ref) + "*")
    }
    assert missing == {}


def test_nothing_cites_a_design_note_outside_the_repository():
    """The first wave's docstrings cited two design notes that were not in the repository;
    the repository's own pages are docs/architecture.md and docs/model.md."""
    pattern = re.compile(r"(?<![\w/])(architecture|model)\.md")
    bad = []
    for d in ("sedtrack", "model", "tests"):
        for p in (REPO / d).rglob("*.py"):
            for n, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1):
                if pattern.search(line):
                    bad.append(f"{p.relative_to(REPO)}:{n}")
    assert bad == []
