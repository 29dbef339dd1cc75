"""sedtrack.tracking imports neither the model nor the renderer (docs/architecture.md)."""

import subprocess
import sys


def test_tracking_imports_neither_model_nor_renderer():
    code = (
        "import sys, pkgutil, importlib, sedtrack.tracking as t\n"
        "for m in pkgutil.iter_modules(t.__path__):\n"
        "    importlib.import_module('sedtrack.tracking.' + m.name)\n"
        "import sedtrack.cli.track\n"
        "bad = [m for m in sys.modules if m == 'model' or m.startswith('model.')\n"
        "       or m == 'sedtrack.scenes.render']\n"
        "print(bad)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
