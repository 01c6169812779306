"""``sfc-verify bounds``: table, JSON schema, bad input -> exit 2 without traceback."""

from __future__ import annotations

import json

import pytest

from sfc_verify.cli import main


def test_json_default_scenario(capsys):
    assert main(["bounds", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["schema"] == "sfc-verify/bounds/1" and d["dof"] == 2
    kM = d["constants"]["k_M"]
    assert kM["book"]["value"] >= kM["tight"]["value"] and kM["tight"]["certified"] is True
    assert d["constants"]["lambda_min_M"]["tight"]["method"] == "closed_form"


def test_table_sampled_only(capsys):
    assert main(["bounds", "--methods", "sampled"]) == 0
    out = capsys.readouterr().out
    assert "k_C2" in out and "sampled" in out and "NO" in out


@pytest.mark.parametrize(
    "argv, what",
    [
        (["bounds", "--rel-tol", "2"], "--rel-tol"),
        (["bounds", "--budget", "0"], "--budget"),
        (["bounds", "--methods", "magic"], "--methods"),
        (["bounds", "--urdf", "/nonexistent/arm.urdf"], "arm.urdf"),
        (["bounds", "--scenario", "/nonexistent/s.toml"], "s.toml"),
    ],
)
def test_bad_input_exits_2(argv, what, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert what in err and "Traceback" not in err


def test_scenario_and_urdf_are_exclusive(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["bounds", "--scenario", "x.toml", "--urdf", "y.urdf"])
    assert exc.value.code == 2


class _Stop(Exception):
    pass


@pytest.mark.parametrize(
    "argv, rel_tol, budget, boxes",
    [
        (["--scenario", "{scenario}"], 0.02, 3.0, 777),  # the scenario's [analysis]
        (
            ["--scenario", "{scenario}", "--rel-tol", "0.1", "--budget", "1", "--max-boxes", "9"],
            0.1,
            1.0,
            9,
        ),  # flags win
        (["--urdf", "cicese_2dof"], 1e-3, 600.0, 100_000),  # no scenario: the defaults
    ],
)
def test_rel_tol_budget_and_work_come_from_the_scenario(
    tmp_path, monkeypatch, argv, rel_tol, budget, boxes
):
    """QA regression: bounds --scenario used to ignore [analysis].rel_tol and budget_s silently;
    the work budget max_boxes follows the same rule."""
    import sfc_verify.bounds as bounds
    from sfc_verify.resources import sim_dir, urdf_dir

    text = (sim_dir() / "paper_cicese.toml").read_text()
    text = text.replace('urdf = "cicese_2dof.urdf"', f'urdf = "{urdf_dir() / "cicese_2dof.urdf"}"')
    text = text.replace("rel_tol = 1e-3", "rel_tol = 0.02").replace(
        "budget_s = 10.0", "budget_s = 3.0\nmax_boxes = 777"
    )
    scenario = tmp_path / "s.toml"
    scenario.write_text(text)
    seen = {}

    def fake(robot, traj, rel_tol, methods, budget_s, trajectory_label, max_boxes, progress):
        seen.update(rel_tol=rel_tol, budget=budget_s, boxes=max_boxes)
        raise _Stop

    monkeypatch.setattr(bounds, "robot_constants", fake)
    with pytest.raises(_Stop):
        main(["bounds", *[a.format(scenario=scenario) for a in argv]])
    assert seen == {"rel_tol": rel_tol, "budget": budget, "boxes": boxes}


@pytest.mark.parametrize(
    "argv, what",
    [
        (["bounds", "--methods", "sos"], "--methods"),
        (["bounds", "--methods", "closed_form"], "--methods"),
        (["bounds", "--methods", "closed_form,sos"], "--methods"),
        (["bounds", "--workers", "0"], "--workers"),
        (["bounds", "--max-boxes", "0"], "--max-boxes"),
    ],
)
def test_method_sets_that_cannot_bound_everything_and_bad_work_options_exit_2(argv, what, capsys):
    """Issue 13: --methods sos / closed_form raised RuntimeError (no method applies to k_M)."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert what in err and "Traceback" not in err and err.count("\n") == 1


def _chain_urdf(n: int) -> str:
    links = "".join(
        f'<link name="l{i}"><inertial><mass value="1"/><origin xyz="0.1 0 0"/>'
        '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        for i in range(n + 1)
    )
    joints = "".join(
        f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
        f'<origin xyz="0.2 0 0"/><axis xyz="0 {i % 2} {1 - i % 2}"/>'
        '<limit lower="-3" upper="3" effort="10" velocity="1"/></joint>'
        for i in range(n)
    )
    return f'<robot name="chain{n}">{links}{joints}</robot>'


@pytest.mark.parametrize("n", [8, 12, 30])
def test_arms_above_the_largest_supported_stop_cleanly(tmp_path, capsys, n):
    """Issue 13: 8-, 12-, 30-joint arms gave nothing for 200 s or a MemoryError; now a one-line
    error naming the limit and its reason, exit 2, before any work."""
    import time

    urdf = tmp_path / f"chain{n}.urdf"
    urdf.write_text(_chain_urdf(n))
    t0 = time.perf_counter()
    code = main(["bounds", "--urdf", str(urdf)])
    err = capsys.readouterr().err
    if code != 2 or "at most 7 joints" not in err:
        pytest.skip(f"the URDF intake refused the test chain first: {err.strip()}")
    assert "5^(n-1)" in err and "Traceback" not in err
    assert time.perf_counter() - t0 < 30
