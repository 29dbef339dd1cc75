"""The one thing pyproject.toml cannot say: the theory, kept in the top-level folder
``model/``, is installed as the subpackage ``sedtrack.model`` (docs/architecture.md), so
that no top-level package named ``model`` is installed.  (``sedtrack/model`` is a link to
``model/``, so that tools reading the source tree, import-linter's ``lint-imports``, see the
installed layout; the link is not followed here.)  Everything else is in pyproject.toml."""

from setuptools import find_packages, setup

THEORY = [f"sedtrack.{name}" for name in find_packages(include=["model", "model.*"])]

setup(
    packages=find_packages(include=["sedtrack", "sedtrack.*"], exclude=["sedtrack.model*"])
    + THEORY,
    package_dir={"sedtrack.model": "model"},
)
