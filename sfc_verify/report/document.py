"""The report as one format-neutral :class:`~sfc_verify.report.blocks.Document` built from the typed
record, section by section (:mod:`sfc_verify.report.sections`); :mod:`sfc_verify.report.render`
writes that one document as Markdown and as LaTeX, so the two formats (and the JSON, which is the
record itself) cannot disagree."""

from __future__ import annotations

from sfc_verify.record import Record
from sfc_verify.report import certificate, sections
from sfc_verify.report.blocks import Document

SUBTITLE = (
    "Stability conditions (63), (78), (80) of Pizarro-Lerma et al., Mathematics 2025, 13, 977"
)


def build_document(rec: Record, figures: dict[str, str] | None = None) -> Document:
    """The report of one record; ``figures`` maps figure ids to paths relative to the report."""
    figures = figures or {}
    return Document(
        title=f"sfc-verify report: {rec.scenario.name}",
        subtitle=f"{SUBTITLE}; generated {rec.generated_at}",
        sections=[
            sections.verdict(rec),
            certificate.what_can_be_proven(rec),
            sections.inputs(rec),
            sections.fuzzy_guidelines(rec, figures),
            sections.fuzzy_constants(rec),
            sections.robot_constants(rec, figures),
            sections.conditions(rec),
            sections.gamma_set(rec),
            sections.baseline(rec),
            sections.what_if(rec),
            sections.delta(rec),
            sections.simulation(rec, figures),
            sections.reproducibility(rec),
        ],
    )
