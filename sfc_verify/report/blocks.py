"""The format-neutral building blocks of a report: paragraphs, tables, display math, figures,
grouped in sections of one document (rendered by :mod:`sfc_verify.report.render`)."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class Para:
    text: str
    strong: bool = False


@dataclass
class Math:
    latex: str


@dataclass
class Table:
    header: list[str]
    rows: list[list[str]]
    caption: str = ""


@dataclass
class Figure:
    path: str  #: relative to the report folder
    caption: str


@dataclass
class Box:
    """A framed list (the report's warnings)."""

    title: str
    items: list[str]


Block = Para | Math | Table | Figure | Box


@dataclass
class Section:
    title: str
    blocks: list[Block] = field(default_factory=list)


@dataclass
class Document:
    title: str
    subtitle: str
    sections: list[Section]
