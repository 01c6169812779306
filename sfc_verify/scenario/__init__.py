"""Scenario files: the only package that reads TOML. :func:`load_scenario` parses a file once into a
typed :class:`LoadedScenario` that every stage receives (SI units and radians throughout)."""

from sfc_verify.scenario.load import LoadedScenario, load_scenario, scenario_from_table

__all__ = ["LoadedScenario", "load_scenario", "scenario_from_table"]
