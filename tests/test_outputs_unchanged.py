"""Every ``--json`` output of the bundled inputs equals the recorded golden output (see
tests/golden.py: recorded before the layout change; intended changes are listed there)."""

from __future__ import annotations

import copy
import json

import pytest
from golden import CASES, GOLDEN, INTENDED, differences, run, sensitive_controllers


@pytest.mark.parametrize("name", sorted(CASES))
def test_output_equals_the_golden_record(name):
    old = json.loads((GOLDEN / f"{name}.json").read_text())
    diffs = [d for d in differences(old, run(name)) if (name, d.split(":")[0]) not in INTENDED]
    assert not diffs, "\n".join(diffs[:20])


def test_the_comparison_sees_a_changed_number_a_missing_key_and_a_changed_string():
    old = json.loads((GOLDEN / "check.json").read_text())
    new = copy.deepcopy(old)
    new["conditions"]["tight"][0]["rhs"] *= 1 + 1e-7
    del new["gamma_set"]["book"]["explanation"]
    new["verdict"]["status"] = "proven"
    diffs = differences(old, new)
    assert any("conditions.tight[0].rhs" in d for d in diffs)
    assert any("gamma_set.book.explanation: only in old" in d for d in diffs)
    assert any("verdict.status" in d for d in diffs)
    assert not differences(old, copy.deepcopy(old))


def test_only_the_chaotic_closed_loop_is_left_out():
    sim = json.loads((GOLDEN / "simulate.json").read_text())
    assert sensitive_controllers(sim) == {"sfc-nn"}  # PD+FF and SFC+FF spreads are round-off
    assert sensitive_controllers(json.loads((GOLDEN / "simulate_r0.json").read_text())) == set()
    new = copy.deepcopy(sim)
    new["controllers"]["sfc-ff"]["rms_deg"]["total"][1] += 1e-6
    new["controllers"]["sfc-nn"]["rms_deg"]["total"][1] += 1.0
    assert [d.split(":")[0] for d in differences(sim, new)] == [
        "$.controllers.sfc-ff.rms_deg.total[1]"
    ]
    del new["controllers"]["sfc-nn"]["convergence"]
    assert any("sfc-nn.convergence: only in old" in d for d in differences(sim, new))
