"""The package layout as checks: data flows one way through the pipeline's stages.

- only ``sfc_verify.scenario`` reads TOML;
- the model and computation stages (robot, trajectory, fuzzy, bounds, stability) never import the
  scenario parser, the pipeline, the record, the report, the commands or the CLI;
- the simulation stage takes a loaded scenario (``sfc_verify.scenario.load``) but no parser;
- the report renders the record and never imports the pipeline, the commands or a parser;
- nothing but the CLI imports the commands;
- no module imports another module's private (underscore) name.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "sfc_verify"

#: stage -> modules (prefixes) it must not import
FORBIDDEN = {
    "robot": [
        "scenario",
        "pipeline",
        "record",
        "report",
        "commands",
        "cli",
        "simulation",
        "stability",
        "fuzzy",
        "bounds",
        "trajectory",
    ],
    "trajectory": [
        "scenario",
        "pipeline",
        "record",
        "report",
        "commands",
        "cli",
        "simulation",
        "stability",
        "fuzzy",
        "bounds",
        "robot",
    ],
    "fuzzy": [
        "scenario",
        "pipeline",
        "record",
        "report",
        "commands",
        "cli",
        "simulation",
        "stability",
        "bounds",
    ],
    "bounds": [
        "scenario",
        "pipeline",
        "record",
        "report",
        "commands",
        "cli",
        "simulation",
        "stability",
        "fuzzy",
    ],
    "stability": ["scenario", "pipeline", "record", "report", "commands", "cli", "simulation"],
    "simulation": [
        "pipeline",
        "record",
        "report",
        "commands",
        "cli",
        "stability",
        "bounds",
        "scenario.fields",
        "scenario.sfc",
        "scenario.experiment",
        "scenario.trajectory",
        "scenario.analysis",
    ],
    # studies: sampling and aggregation know no stage; studies.simulate adapts the simulation
    "studies": [
        "pipeline",
        "record",
        "commands",
        "cli",
        "stability",
        "bounds",
        "scenario.fields",
        "scenario.sfc",
        "scenario.experiment",
        "scenario.trajectory",
        "scenario.analysis",
        "scenario.study",
    ],
    "report": [
        "pipeline",
        "commands",
        "cli",
        "scenario.fields",
        "scenario.sfc",
        "scenario.experiment",
        "scenario.trajectory",
        "scenario.analysis",
    ],
    "scenario": ["pipeline", "record", "report", "commands", "cli", "stability", "bounds"],
    # the certificate stage: fed by the loaded scenario and the simulation's loop, read by others
    "certificate": [
        "pipeline",
        "record",
        "report",
        "commands",
        "cli",
        "stability",
        "scenario.fields",
        "scenario.sfc",
        "scenario.experiment",
        "scenario.trajectory",
        "scenario.analysis",
    ],
    "record": ["pipeline", "report", "commands", "cli"],
    "pipeline": ["report", "commands", "cli"],
    # the Python API: the pipeline's entry points for programs (the CLI's commands are not used)
    "api": ["commands", "cli"],
    # the figure-grid helper knows no stage either
    "panels": [
        "scenario",
        "pipeline",
        "record",
        "report",
        "commands",
        "cli",
        "simulation",
        "stability",
        "fuzzy",
        "bounds",
        "robot",
        "trajectory",
    ],
    # the execution helper knows no stage
    "parallel": [
        "scenario",
        "pipeline",
        "record",
        "report",
        "commands",
        "cli",
        "simulation",
        "stability",
        "fuzzy",
        "bounds",
        "robot",
        "trajectory",
    ],
}


def _modules() -> dict[str, ast.Module]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        name = ".".join(rel.parts).removesuffix(".__init__")
        out[name] = ast.parse(path.read_text(), filename=str(path))
    return out


MODULES = _modules()


def _imports(tree: ast.Module) -> list[tuple[str, list[str]]]:
    """(module imported, names imported from it) for every import statement, nested ones too."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, []) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append((node.module, [a.name for a in node.names]))
    return out


def _stage(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


@pytest.mark.parametrize("module", sorted(MODULES))
def test_stages_import_only_downstream(module):
    forbidden = FORBIDDEN.get(_stage(module), [])
    for imported, names in _imports(MODULES[module]):
        targets = [imported] + [f"{imported}.{n}" for n in names]
        for t in targets:
            for f in forbidden:
                full = f"sfc_verify.{f}"
                assert not (t == full or t.startswith(full + ".")), f"{module} imports {t}"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_only_the_scenario_package_reads_toml(module):
    if module.startswith("sfc_verify.scenario"):
        return
    for imported, _ in _imports(MODULES[module]):
        assert imported not in ("tomllib", "tomli", "toml"), f"{module} reads TOML"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_only_the_cli_imports_the_commands(module):
    if module.startswith("sfc_verify.commands") or module in ("sfc_verify.cli",):
        return
    for imported, names in _imports(MODULES[module]):
        assert not imported.startswith("sfc_verify.commands"), f"{module} imports {imported}"
        assert not (imported == "sfc_verify" and "commands" in names), module


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_private_name_crosses_modules(module):
    for imported, names in _imports(MODULES[module]):
        if imported.startswith("sfc_verify"):
            private = [n for n in names if n.startswith("_") and not n.startswith("__")]
            assert not private, f"{module} imports {private} from {imported}"


def test_the_rules_cover_every_stage():
    stages = {_stage(m) for m in MODULES if "." in m}
    top = {"errors", "warn", "jsonout", "resources", "outdir", "cli", "__main__", "native", ""}
    assert stages - set(FORBIDDEN) - top - {"commands"} == set(), stages


def test_the_native_toolchain_module_is_a_leaf():
    """sfc_verify.native (compiler, cache primitives) serves the simulation and the bounds: it
    imports no other module of the package, so either stage may use it."""
    found = [m for m, _ in _imports(MODULES["sfc_verify.native"]) if m.startswith("sfc_verify")]
    assert found == []


def test_the_import_scanner_sees_imports():
    found = _imports(MODULES["sfc_verify.scenario.sfc"])
    assert ("sfc_verify.scenario.fields", ["choice", "number"]) in found
    nested = _imports(MODULES["sfc_verify.pipeline"])  # run_scenario is imported inside verify()
    assert ("sfc_verify.simulation.run", ["run_scenario"]) in nested
