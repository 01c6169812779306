"""Render one verification record as Markdown, LaTeX and JSON, with its figures, into a folder.

All three formats come from the same record (the JSON *is* the record; Markdown and LaTeX render the
same :class:`~sfc_verify.report.document.Document`).
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

from sfc_verify import jsonout
from sfc_verify.record import Verification
from sfc_verify.report.blocks import Box, Document, Figure, Math, Para, Table
from sfc_verify.report.document import build_document
from sfc_verify.report.format import tex

REPORT_STEM = "sfc-verify-report"


# -- Markdown
# ---------------------------------------------------------------------------------------
def _md_cell(s: str) -> str:
    return str(s).replace("|", "\\|").replace("\n", " ")


def to_markdown(doc: Document) -> str:
    out = [f"# {doc.title}", "", f"_{doc.subtitle}_", ""]
    for sec in doc.sections:
        out += [f"## {sec.title}", ""]
        for b in sec.blocks:
            if isinstance(b, Para):
                out += [f"**{b.text}**" if b.strong else b.text, ""]
            elif isinstance(b, Math):
                out += ["$$", b.latex, "$$", ""]
            elif isinstance(b, Table):
                if b.caption:
                    out += [f"*{b.caption}*", ""]
                out.append("| " + " | ".join(_md_cell(h) for h in b.header) + " |")
                out.append("|" + "|".join("---" for _ in b.header) + "|")
                out += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in b.rows]
                out.append("")
            elif isinstance(b, Figure):
                out += [f"![{b.caption}]({b.path})", "", f"*{b.caption}*", ""]
            elif isinstance(b, Box):
                out += [f"> **{b.title}**", ">"] + [f"> - {_md_cell(i)}" for i in b.items] + [""]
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


def compile_pdf(tex_path: Path) -> Path:
    """Run pdflatex twice on ``tex_path`` (in its folder); returns the PDF path. Raises
    RuntimeError."""
    exe = shutil.which("pdflatex")
    if exe is None:
        raise RuntimeError(
            "pdflatex not found: install texlive-latex-base and texlive-latex-recommended"
        )
    for _ in range(2):
        proc = subprocess.run(
            [exe, "-interaction=nonstopmode", "-halt-on-error", tex_path.name],
            cwd=tex_path.parent,
            capture_output=True,
            text=True,
            timeout=300,
        )
        if proc.returncode != 0:
            tail = "\n".join(proc.stdout.splitlines()[-30:])
            raise RuntimeError(f"pdflatex failed on {tex_path}:\n{tail}")
    for ext in (".aux", ".log", ".out"):
        tex_path.with_suffix(ext).unlink(missing_ok=True)
    return tex_path.with_suffix(".pdf")


# -- the folder
# -------------------------------------------------------------------------------------
def make_figures(verification: Verification, folder: Path) -> dict[str, str]:
    """Draw the figures of a verification into ``folder/figures``; returns id -> relative path."""
    from sfc_verify.report.plots import draw_all

    return draw_all(verification, folder)


def write_report(verification: Verification, out_dir: str | Path, pdf: bool = False) -> list[Path]:
    """Write Markdown, LaTeX, JSON (and figures; the PDF when ``pdf``) into ``out_dir``.

    Everything is first written into a temporary folder in the nearest existing ancestor of
    ``out_dir`` and moved into place only when complete, so a failure leaves no half-written report
    and creates no folder."""
    from sfc_verify.outdir import check_output_dir, nearest_existing

    out_dir = check_output_dir(out_dir, "--out")
    with tempfile.TemporaryDirectory(
        dir=nearest_existing(out_dir.parent), prefix=".sfc-verify-"
    ) as tmp:
        tmpd = Path(tmp)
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
        out_dir.mkdir(parents=True, exist_ok=True)
        written = []
        for p in sorted(tmpd.rglob("*")):
            if p.is_dir():
                continue
            dest = out_dir / p.relative_to(tmpd)
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.move(str(p), dest)
            written.append(dest)
    return written
