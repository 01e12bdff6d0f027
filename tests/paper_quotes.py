"""The paper's words as docs/model.md quotes them, and the passages of the paper they come from.

The rule (docs/model.md, Notation): a quotation of the paper is in curly double quotes, “…”;
straight quotes are everything else (the modelling notes, sheetsim's own messages, terms).
Inside a quotation "…" or "..." marks omitted words and [brackets] an inserted word, so a
quotation is the fragments between them, each verbatim in the paper and in order.  Verbatim
is compared after normalising whitespace, typographic quotes and dashes (a hyphen at a line
break joins the two halves as a hyphenated word), and a hyphen of the quotation may be absent
from the paper.

The paper's text is not in the repository (docs/sources.md S1.1); tests/data/paper_passages.txt
holds the sentences of it that the doc quotes, with the SHA-256 of the text they were taken
from, so the test needs only the repository.  After adding a quotation, regenerate the
passages from a copy of the paper (every quotation is checked against it first):

    python tests/paper_quotes.py PAPER.txt
"""
from __future__ import annotations

import hashlib
import re
import sys
import unicodedata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "model.md"
PASSAGES = ROOT / "tests" / "data" / "paper_passages.txt"

QUOTE = re.compile(r"“([^”]*)”")
OMISSION = re.compile(r"…|\.\.\.|\[[^\]]*\]")
EDGE = " \t\n.,;:"


def normalise(text: str) -> str:
    text = unicodedata.normalize("NFKC", text)
    for a, b in (("‘", "'"), ("’", "'"), ("“", '"'), ("”", '"'), ("–", "-"), ("—", "-"), ("\u00ad", "")):
        text = text.replace(a, b)
    text = re.sub(r"-[ \t]*\n\s*", "-", text)          # a hyphen at a line break
    return re.sub(r"\s+", " ", text)


def quotations(doc: str) -> list[tuple[int, str]]:
    """(line, quoted text) of every quotation of the paper in a markdown text."""
    return [(doc.count("\n", 0, m.start()) + 1, m.group(1)) for m in QUOTE.finditer(doc)]


def fragments(quote: str) -> list[str]:
    return [f for f in (p.strip(EDGE) for p in OMISSION.split(normalise(quote))) if f]


def find(quote: str, text: str) -> list[tuple[int, int]] | None:
    """The (start, end) in the normalised text of each fragment of the quotation, in order,
    or None if one is missing.  A hyphen of the quotation may be absent from the text (a
    word the doc hyphenates at a line break, or the paper joins)."""
    spans, at = [], 0
    for frag in fragments(quote):
        m = re.compile(re.escape(frag).replace(r"\-", "-?")).search(text, at)
        if m is None:
            return None
        spans.append(m.span())
        at = m.end()
    return spans or None


def missing(doc: str, text: str, where: str = "docs/model.md") -> list[str]:
    """One line per quotation of `doc` not verbatim in `text`."""
    text = normalise(text)
    return [f"{where}:{line}: “{' '.join(quote.split())}” is not in the paper's text"
            for line, quote in quotations(doc) if find(quote, text) is None]


def passages(doc: str, paper: str) -> list[str]:
    """The sentences of the paper that hold each quotation, in the paper's order, once each."""
    text = normalise(paper)
    stops = [0] + [m.end() for m in re.finditer(r"[.?!:]\s", text)] + [len(text)]
    chosen = set()
    for _, quote in quotations(doc):
        for start, end in find(quote, text) or ():
            a = max(s for s in stops if s <= start)
            b = min(s for s in stops if s >= end)
            chosen.add((a, b))
    merged: list[list[int]] = []
    for a, b in sorted(chosen):
        if merged and a < merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    return [text[a:b].strip() for a, b in merged]


def read_passages(path: Path = PASSAGES) -> str:
    return "\n".join(line for line in path.read_text(encoding="utf-8").splitlines() if not line.startswith("#"))


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print("usage: python tests/paper_quotes.py PAPER.txt", file=sys.stderr)
        return 2
    paper_path = Path(argv[0])
    try:
        paper = paper_path.read_text(encoding="utf-8")
    except OSError as exc:
        print(f"paper_quotes: cannot read {paper_path}: {exc.strerror}", file=sys.stderr)
        return 2
    doc = DOC.read_text(encoding="utf-8")
    bad = missing(doc, paper)
    if bad:
        print(bad[0], file=sys.stderr)
        return 2
    digest = hashlib.sha256(paper.encode("utf-8")).hexdigest()
    lines = ["# Sentences of Harle & Glyn-Davies, The Investigation and Modelling of Corkscrew Rollovers",
             "# (docs/sources.md S1.1), that docs/model.md quotes: short quotations for review, one a line,",
             "# whitespace normalised. Written by tests/paper_quotes.py from the text with",
             f"# sha256 {digest}; do not edit by hand.", *passages(doc, paper)]
    tmp = PASSAGES.with_suffix(".tmp")
    PASSAGES.parent.mkdir(parents=True, exist_ok=True)
    tmp.write_text("\n".join(lines) + "\n", encoding="utf-8")
    tmp.replace(PASSAGES)
    print(f"wrote {PASSAGES.relative_to(ROOT)}: {len(lines) - 4} passages for {len(quotations(doc))} quotations")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
