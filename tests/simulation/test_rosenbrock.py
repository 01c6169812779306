"""The linearly implicit ROS2 step (sfc_verify.simulation.rosenbrock): its stability function, the
scenario key, init's choice, the record, and (slow) each controller on a stiff 7-DOF arm against a
fine-step explicit reference."""

from __future__ import annotations

import re
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from sfc_verify.cli import main
from sfc_verify.errors import InputError
from sfc_verify.robot.model import RobotModel
from sfc_verify.scenario.load import load_scenario
from sfc_verify.scenario.starter import design
from sfc_verify.simulation.compile import compile_simulation
from sfc_verify.simulation.rosenbrock import stability_function
from sfc_verify.simulation.run import initial_state, parameter_vector, run_scenario
from sfc_verify.simulation.setup import load_setup

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import robot_corpus  # noqa: E402

XARM7 = robot_corpus.robots_dir() / "xarm_description/urdf/xarm7.urdf"


def test_stability_function_is_l_stable_and_second_order():
    assert abs(stability_function(-1e9)) < 1e-8  # R(-inf) = 0: stiff modes are damped
    for z in [-0.5, -3.0, -30.0, -3e3, complex(-1.0, 5.0), complex(-1e-3, 50.0), 20j]:
        assert abs(stability_function(z)) <= 1.0 + 1e-12  # A-stable on the left half-plane
    # local error |R(z) - e^z| = O(z^3): a tenth of z, a thousandth of the error
    e1, e2 = (abs(stability_function(z) - np.exp(z)) for z in (-1e-2, -1e-3))
    assert 5e2 < e1 / e2 < 2e3


def test_init_picks_ros2_for_a_stiff_arm_and_rk4_otherwise(arms):
    stiff = design(RobotModel.from_urdf(XARM7))
    assert stiff.integrator == "ros2"
    assert stiff.step_s == 2.5e-4
    assert stiff.fastest_rate * 2.5e-4 > 2.8  # explicit RK4 is unstable at that step
    assert "accuracy" in stiff.notes["step"]
    paper = design(arms["cicese_2dof"])
    assert paper.integrator == "rk4"


def _xarm7_scenario(tmp_path: Path, horizon_s: float, iterations: int) -> Path:
    """init's scenario of xArm7 (ROS2 at 0.25 ms), shortened and with a quick NN pre-training."""
    out = tmp_path / "xarm7.toml"
    assert main(["init", "--urdf", str(XARM7), "--out", str(out)]) == 0
    text = out.read_text()
    assert re.search(r'^integrator = "ros2"', text, re.M)
    text = re.sub(r"^horizon_s = 10.0", f"horizon_s = {horizon_s}", text, flags=re.M)
    text = re.sub(r"^steady_from_s = .*$", f"steady_from_s = {horizon_s / 2}", text, flags=re.M)
    text = re.sub(r"^iterations = \d+", f"iterations = {iterations}", text, flags=re.M)
    out.write_text(text)
    return out


def test_ros2_rejects_a_sampled_controller(tmp_path):
    path = _xarm7_scenario(tmp_path, 1.0, 0)
    text = path.read_text()
    path.write_text(
        re.sub(r"^controller_rate_hz = .*$", "controller_rate_hz = 500", text, flags=re.M)
    )
    with pytest.raises(InputError, match="continuous controller only"):
        load_scenario(path)


def test_ros2_record_names_the_method_and_the_step_rule(tmp_path):
    setup = load_setup(_xarm7_scenario(tmp_path, 0.1, 0))
    res = run_scenario(setup=setup, controllers=("pd-ff",), sensitivity_runs=0)
    rec = res.to_dict()["integration"]
    assert rec["method"] == "ros2"
    assert "Rosenbrock" in rec["method_detail"] and "accuracy" in rec["step_rule"]
    assert rec["dynamics"].startswith("compact RNEA")


#: ROS2 at init's 0.25 ms against explicit RK4 at the old stable step (25 us), over the first 3 s
#: of xArm7's init scenario, every joint, every 0.25 ms sample. Under the exact Coulomb sign the
#: arm sticks and slips, where the explicit reference converges only to first order: its own error
#: is estimated by halving its step, est = |y(25 us) - y(12.5 us)| (measured up to 0.41 deg in
#: |e| and 0.12 deg in RMS on the wrist, joint 7; RK4 at 50 us is 0.78 / 0.28 deg from it). ROS2
#: must agree within FACTOR x est + an absolute floor, per joint, in max |e - e_ref| and in RMS.
#: Without the Coulomb secant in its Jacobian ROS2 was 30 deg off here (see rosenbrock.py).
FACTOR = 3.0
MAX_FLOOR_DEG = 0.1
RMS_FLOOR_DEG = 0.05


def _rms_deg(Y: np.ndarray, n: int) -> np.ndarray:
    return np.degrees(np.sqrt(np.mean(Y[:n] ** 2, axis=1)))


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["pd-ff", "sfc-ff", "sfc-nn"])
def test_ros2_agrees_with_fine_explicit_reference(tmp_path, controller):
    setup = load_setup(_xarm7_scenario(tmp_path, 3.0, 3))
    sim = setup.experiment.simulation
    assert sim.integrator == "ros2" and sim.step_s == 2.5e-4
    n = setup.n
    x0, P = initial_state(setup, controller), parameter_vector(setup, controller=controller)
    Y = compile_simulation(setup, controller).run(x0, P)[1]

    def reference(h: float) -> np.ndarray:
        ref = replace(sim, integrator="rk4", step_s=h)
        Yr = compile_simulation(setup, controller, ref, compact=True).run(x0, P)[1]
        return Yr[:, :: int(round(sim.step_s / h))]

    Yr, Yf = reference(2.5e-5), reference(1.25e-5)
    assert Y.shape == Yr.shape == Yf.shape and np.all(np.isfinite(Y))
    err = np.degrees(np.abs(Y[:n] - Yr[:n])).max(axis=1)
    est = np.degrees(np.abs(Yf[:n] - Yr[:n])).max(axis=1)
    assert np.all(err <= FACTOR * est + MAX_FLOOR_DEG), (err, est)
    rms, rms_r, rms_f = _rms_deg(Y, n), _rms_deg(Yr, n), _rms_deg(Yf, n)
    rms_est = np.abs(rms_f - rms_r)
    assert np.all(np.abs(rms - rms_r) <= FACTOR * rms_est + RMS_FLOOR_DEG), (rms, rms_r, rms_f)
    # the errors compared are not trivially small (the start is several degrees away)
    assert np.degrees(np.abs(Yr[:n])).max() > 10 * MAX_FLOOR_DEG


def test_compact_dynamics_kernel_matches_the_expanded_one():
    """dynamics = "compact" (RNEA) against the default expanded kernel on the paper's arm: PD+FF
    over 1 s with RK4, the same run to round-off (1e-9 rad; PD+FF is not chaotic)."""
    setup = load_setup(None)
    sim = replace(setup.experiment.simulation, horizon_s=1.0, integrator="rk4")
    x0, P = initial_state(setup, "pd-ff", sim), parameter_vector(setup, controller="pd-ff")
    runs = [
        compile_simulation(setup, "pd-ff", replace(sim, dynamics=d)).run(x0, P)[1]
        for d in ("expanded", "compact")
    ]
    assert np.max(np.abs(runs[0] - runs[1])[:4]) < 1e-9
    assert np.max(np.abs(runs[0][:2])) > 1e-3  # the error being compared is not zero


def test_init_writes_compact_dynamics(tmp_path):
    text = _xarm7_scenario(tmp_path, 1.0, 0).read_text()
    assert re.search(r'^dynamics = "compact"', text, re.M)
    assert load_scenario(tmp_path / "xarm7.toml").experiment.simulation.dynamics == "compact"
