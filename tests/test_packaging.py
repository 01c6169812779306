"""The wheel ships the bundled URDFs and scenarios, and the installed package finds them."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_wheel_contains_bundled_data_and_finds_it(tmp_path):
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(REPO)],
        check=True,
        capture_output=True,
    )
    wheel = next(tmp_path.glob("sfc_verify-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    for f in (
        "sfc_verify/urdf/cicese_2dof.urdf",
        "sfc_verify/urdf/ur5_6dof.urdf",
        "sfc_verify/sim/paper_cicese.toml",
    ):
        assert f in names
    # unpack and import from there, outside the checkout
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    code = (
        "import sfc_verify.pipeline, sfc_verify.cli; "  # every sub-package ships (bounds.poly, ...)
        "import sfc_verify.resources as r; print(r.sim_dir()); print(r.urdf_dir()); "
        "print(r.resolve_scenario(None).is_file())"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        env={"PYTHONPATH": str(site)},
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert out[0].startswith(str(site)) and out[1].startswith(str(site)) and out[2] == "True"


def test_every_package_directory_is_listed_for_the_wheel():
    """pyproject's explicit package list names every directory of sfc_verify/ with an
    __init__.py: a sub-package left out imports from the checkout (the tests run there) but is
    missing from an installed wheel (bounds/ sub-packages: `sfc-verify --report` failed with
    ModuleNotFoundError after `pip install .`)."""
    import tomllib

    listed = set(
        tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    )
    found = {
        ".".join(p.parent.relative_to(REPO).parts)
        for p in (REPO / "sfc_verify").rglob("__init__.py")
        if "__pycache__" not in p.parts
    }
    assert found <= listed, sorted(found - listed)
