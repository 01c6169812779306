"""Shared (expensive) certificate runs for tests/certificate."""

from __future__ import annotations

import pytest
from certificate_reference import paper_scenario

from sfc_verify.scenario.load import LoadedScenario


@pytest.fixture(scope="session")
def half_friction() -> LoadedScenario:
    return paper_scenario(0.5)


@pytest.fixture(scope="session")
def paper() -> LoadedScenario:
    return paper_scenario(1.0)


@pytest.fixture(scope="session")
def half_friction_sampled(half_friction):
    """certify on the x 0.5 scenario with a small proof budget (about 25 s)."""
    from sfc_verify.certificate.stage import CertifyOptions, certify

    return certify(half_friction, "sfc-ff", CertifyOptions(proof_max_boxes=20_000))


@pytest.fixture(scope="session")
def paper_sampled(paper):
    """certify without the proof on the paper's own plant (about 30 s)."""
    from sfc_verify.certificate.stage import CertifyOptions, certify

    return certify(paper, "sfc-ff", CertifyOptions(prove=False))


@pytest.fixture(scope="session")
def tiny_arm_text(tmp_path_factory) -> str:
    """``sfc-verify init`` of example-robot-data's asr TwoDofs: SFC outputs of 0.14-0.28 N m
    against 30 N m torque limits, no friction (the arm whose LMI collapsed, issue 23)."""
    from robot_corpus import BY_ID

    from sfc_verify.cli import main

    try:
        urdf = BY_ID["asr_twodofs"].path
        assert urdf.exists()
    except Exception:  # noqa: BLE001 - example-robot-data missing
        pytest.skip("example-robot-data is not installed")
    out = tmp_path_factory.mktemp("tiny") / "asr.toml"
    assert main(["init", "--urdf", str(urdf), "--out", str(out)]) == 0
    return out.read_text()
