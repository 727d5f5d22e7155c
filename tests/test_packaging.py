"""The package metadata: an SPDX license with its file (PEP 639, no setuptools deprecation
warning on install), the Python it needs, as the README says."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text("utf-8"))


def test_license_is_an_spdx_string_with_its_file() -> None:
    project = PYPROJECT["project"]
    assert project["license"] == "MIT"  # a string, not the deprecated {text = ...} table
    assert not any(c.startswith("License ::") for c in project.get("classifiers", []))
    for name in project["license-files"]:
        assert "MIT License" in (ROOT / name).read_text("utf-8")
    # setuptools reads PEP 639 metadata from 77.0 on
    (req,) = [r for r in PYPROJECT["build-system"]["requires"] if r.startswith("setuptools")]
    major = int(re.search(r">=\s*(\d+)", req).group(1))
    assert major >= 77


def test_the_readme_names_the_python_it_needs() -> None:
    need = PYPROJECT["project"]["requires-python"]
    assert need == ">=3.11"
    assert "Python 3.11 or newer" in (ROOT / "README.md").read_text("utf-8")
