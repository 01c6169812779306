"""Render one verification record as Markdown, LaTeX and JSON, with its figures, into a folder.

All three formats come from the same record (the JSON *is* the record; Markdown and LaTeX render the
same :class:`~sfc_verify.report.document.Document`).
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from sfc_verify import jsonout
from sfc_verify.errors import InputError, one_line
from sfc_verify.outdir import (
    check_replaceable_dir,
    only_entries,
    recheck_entries,
    replacing_dir,
)
from sfc_verify.record import Verification
from sfc_verify.report.blocks import Box, Document, Figure, Math, Para, Table
from sfc_verify.report.document import build_document
from sfc_verify.report.format import tex

REPORT_STEM = "sfc-verify-report"


# -- Markdown
# ---------------------------------------------------------------------------------------
def _md_line(s: str) -> str:
    """Text that must stay on one Markdown line (a heading, a caption, a cell): line breaks
    become spaces, other control characters are escaped (:func:`~sfc_verify.errors.one_line`)."""
    return one_line(" ".join(str(s).splitlines()))


def _md_cell(s: str) -> str:
    return _md_line(s).replace("|", "\\|")


def to_markdown(doc: Document) -> str:
    out = [f"# {_md_line(doc.title)}", "", f"_{_md_line(doc.subtitle)}_", ""]
    for sec in doc.sections:
        out += [f"## {_md_line(sec.title)}", ""]
        for b in sec.blocks:
            if isinstance(b, Para):
                text = "\n".join(one_line(x) for x in b.text.splitlines())
                out += [f"**{_md_line(b.text)}**" if b.strong else text, ""]
            elif isinstance(b, Math):
                out += ["$$", b.latex, "$$", ""]
            elif isinstance(b, Table):
                if b.caption:
                    out += [f"*{_md_line(b.caption)}*", ""]
                out.append("| " + " | ".join(_md_cell(h) for h in b.header) + " |")
                out.append("|" + "|".join("---" for _ in b.header) + "|")
                out += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in b.rows]
                out.append("")
            elif isinstance(b, Figure):
                cap = _md_line(b.caption)
                out += [f"![{cap}]({b.path})", "", f"*{cap}*", ""]
            elif isinstance(b, Box):
                out += [f"> **{_md_line(b.title)}**", ">"]
                out += [f"> - {_md_cell(i)}" for i in b.items] + [""]
    return "\n".join(out).rstrip() + "\n"


# -- LaTeX
# ------------------------------------------------------------------------------------------
_PREAMBLE = r"""\documentclass[10pt]{article}
\usepackage[a4paper,margin=1.6cm]{geometry}
\usepackage[utf8]{inputenc}
\usepackage{amsmath,amssymb}
\usepackage{graphicx}
\usepackage{longtable,booktabs,array}
\setlength{\LTcapwidth}{\textwidth}
\renewcommand{\arraystretch}{1.1}
"""


def _colspec(t: Table, width_cm: float = 17.5) -> str:
    """Left-aligned columns; when the text is too wide, paragraph columns sized by content that fit
    the text width including the inter-column space (2 x 6 pt per column)."""
    lens = [max([len(str(h))] + [len(str(r[i])) for r in t.rows]) for i, h in enumerate(t.header)]
    total = sum(lens)
    if total <= 95:
        return "".join("l" for _ in lens)
    usable = width_cm - 0.43 * len(lens)
    widths = [max(1.2, usable * n / total) for n in lens]
    scale = usable / sum(widths)
    return "".join(f">{{\\raggedright\\arraybackslash}}p{{{w * scale:.2f}cm}}" for w in widths)


def to_latex(doc: Document) -> str:
    out = [
        _PREAMBLE,
        r"\title{" + tex(doc.title) + "}",
        r"\author{}",
        r"\date{" + tex(doc.subtitle) + "}",
        r"\begin{document}",
        r"\maketitle",
    ]
    for sec in doc.sections:
        out.append(r"\section{" + tex(sec.title) + "}")
        for b in sec.blocks:
            if isinstance(b, Para):
                out += [(r"\textbf{" + tex(b.text) + "}") if b.strong else tex(b.text), ""]
            elif isinstance(b, Math):
                out += [r"\[", b.latex, r"\]"]
            elif isinstance(b, Table):
                out.append(r"{\footnotesize")
                out.append(r"\begin{longtable}{" + _colspec(b) + "}")
                if b.caption:
                    out.append(r"\caption*{" + tex(b.caption) + r"}\\")
                out.append(r"\toprule")
                out.append(
                    " & ".join(r"\textbf{" + tex(h) + "}" for h in b.header)
                    + r" \\ \midrule \endhead"
                )
                for row in b.rows:
                    out.append(" & ".join(tex(c) for c in row) + r" \\")
                out += [r"\bottomrule", r"\end{longtable}}", ""]
            elif isinstance(b, Box):
                out += [
                    r"\noindent\fbox{\begin{minipage}{0.96\textwidth}",
                    r"\textbf{" + tex(b.title) + r"}\begin{itemize}\setlength{\itemsep}{0pt}",
                ]
                out += [r"\item " + tex(i) for i in b.items]
                out += [r"\end{itemize}\end{minipage}}", ""]
            elif isinstance(b, Figure):
                out += [
                    r"\begin{figure}[htbp]\centering",
                    r"\includegraphics[width=0.9\textwidth]{" + b.path + "}",
                    r"\caption{" + tex(b.caption) + "}",
                    r"\end{figure}",
                ]
    out.append(r"\end{document}")
    return "\n".join(out) + "\n"


#: Longest a pdflatex pass may take (s).
PDFLATEX_TIMEOUT_S = 300


def _latex_error(log: str) -> str:
    """The first error of a pdflatex transcript (``! ...`` and its ``l.N`` context) on one line."""
    lines = log.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("!"):
            where = next((x.strip() for x in lines[i + 1 : i + 12] if x.startswith("l.")), "")
            return one_line(line[1:].strip() + (f" (at {where})" if where else ""))
    rest = [x.strip() for x in lines if x.strip()]
    return one_line(rest[-1] if rest else "no output")


def compile_pdf(tex_path: Path) -> Path:
    """Run pdflatex twice on ``tex_path`` (in its folder); returns the PDF path.

    Raises:
        RuntimeError: pdflatex is missing, fails (the message holds its first error, on one line)
            or takes longer than :data:`PDFLATEX_TIMEOUT_S`.
    """
    exe = shutil.which("pdflatex")
    if exe is None:
        raise RuntimeError(
            "pdflatex not found: install texlive-latex-base and texlive-latex-recommended"
        )
    for _ in range(2):
        try:
            proc = subprocess.run(
                [exe, "-interaction=nonstopmode", "-halt-on-error", tex_path.name],
                cwd=tex_path.parent,
                stdin=subprocess.DEVNULL,
                capture_output=True,
                text=True,
                errors="replace",
                timeout=PDFLATEX_TIMEOUT_S,
            )
        except subprocess.TimeoutExpired:
            raise RuntimeError(
                f"pdflatex did not finish {tex_path.name} within {PDFLATEX_TIMEOUT_S} s"
            ) from None
        if proc.returncode != 0:
            raise RuntimeError(f"pdflatex failed on {tex_path.name}: {_latex_error(proc.stdout)}")
    for ext in (".aux", ".log", ".out"):
        tex_path.with_suffix(ext).unlink(missing_ok=True)
    return tex_path.with_suffix(".pdf")


# -- the folder
# -------------------------------------------------------------------------------------
def make_figures(verification: Verification, folder: Path) -> dict[str, str]:
    """Draw the figures of a verification into ``folder/figures``; returns id -> relative path."""
    from sfc_verify.report.plots import draw_all

    return draw_all(verification, folder)


#: The entries a report folder holds (what :func:`write_report` writes; nothing else).
REPORT_FILES = tuple(f"{REPORT_STEM}{ext}" for ext in (".md", ".tex", ".json", ".pdf"))
FIGURES_DIR = "figures"
#: Why the existing folder may not be replaced by a report (None when it may).
foreign_entry = only_entries(REPORT_FILES, FIGURES_DIR, "a report")


def check_report_dir(out_dir: str | Path, option: str = "--out") -> Path:
    """``out_dir`` if a report can be written there (see :func:`foreign_entry` and
    :func:`sfc_verify.outdir.check_replaceable_dir`); creates nothing. Raises InputError."""
    return check_replaceable_dir(out_dir, option, foreign_entry)


def write_report(verification: Verification, out_dir: str | Path, pdf: bool = False) -> list[Path]:
    """Write Markdown, LaTeX, JSON (and figures; the PDF when ``pdf``) as the folder ``out_dir``.

    The complete report is built in a hidden folder beside ``out_dir`` and swapped in atomically
    (:func:`sfc_verify.outdir.replacing_dir`): after a failure or a kill at any moment,
    ``out_dir`` holds the previous complete report or the new one, never a mix, and no file of a
    previous report survives a new one. Returns the files written (under ``out_dir`` as given)."""
    out_dir = check_report_dir(out_dir, "--out")
    try:
        return _write(verification, out_dir, pdf)
    except OSError as exc:  # a full disk, a quota, an I/O error: the previous report is intact
        raise InputError(
            out_dir,
            "--out",
            f"writing the report failed: {exc.strerror or exc}; the folder was left as it was",
        ) from None


def _write(verification: Verification, out_dir: Path, pdf: bool) -> list[Path]:
    with replacing_dir(out_dir, recheck=recheck_entries(foreign_entry)) as tmpd:
        figures = make_figures(verification, tmpd)
        rec = verification.record
        doc = build_document(rec, figures)
        (tmpd / f"{REPORT_STEM}.md").write_text(to_markdown(doc), encoding="utf-8")
        (tmpd / f"{REPORT_STEM}.tex").write_text(to_latex(doc), encoding="utf-8")
        (tmpd / f"{REPORT_STEM}.json").write_text(
            jsonout.dumps(rec.to_dict(), indent=1) + "\n", encoding="utf-8"
        )
        if pdf:
            compile_pdf(tmpd / f"{REPORT_STEM}.tex")
        written = sorted(p.relative_to(tmpd) for p in tmpd.rglob("*") if not p.is_dir())
    return [out_dir / p for p in written]
