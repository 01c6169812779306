"""Output folders (sfc_verify/outdir.py): a bad --out / --plot / --plots is exit 2 before any work,
and nothing is created."""

from __future__ import annotations

import pytest

from sfc_verify.cli import main
from sfc_verify.errors import InputError
from sfc_verify.outdir import check_output_dir


def test_creatable_folder_is_accepted_and_not_created(tmp_path):
    out = tmp_path / "a" / "b"
    assert check_output_dir(out, "--out") == out
    assert not (tmp_path / "a").exists()
    assert list(tmp_path.iterdir()) == []  # the write probe is removed


@pytest.mark.parametrize("rel", ["afile", "afile/sub"])
def test_a_file_in_the_way(tmp_path, rel):
    (tmp_path / "afile").write_text("x")
    with pytest.raises(InputError, match="is a file"):
        check_output_dir(tmp_path / rel, "--out")


def test_unwritable_place():
    with pytest.raises(InputError, match="cannot be written"):
        check_output_dir("/proc/sfc-verify-test", "--out")


@pytest.mark.parametrize(
    "argv",
    [
        ["report", "--no-simulate", "--out", "{file}"],
        ["report", "--no-simulate", "--out", "{file}/sub"],
        ["sfc", "--plot", "{file}"],
        ["simulate", "--plots", "{file}/sub"],
    ],
)
def test_commands_check_the_folder_first(tmp_path, capsys, argv):
    f = tmp_path / "afile"
    f.write_text("x")
    argv = [a.format(file=f) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "is a file" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]
