"""Every shared quantity of the book comes from one place: the notebook that computes it.

Two checks over the narrative (book/*.md and the markdown cells of the notebooks):

* every glue reference (``{glue:text}``, ``{glue:}``, ``{glue:any}``, ``{glue:md}`` roles and
  the ``glue``/``glue:figure``/``glue:math``/``glue:md`` directives, with or without a
  ``path::`` of another notebook) names a glue the referenced notebook defines (its stored
  outputs, which the book shows), and each glue name is defined by exactly one notebook, the
  one its ``nbNN-`` prefix names;
* no result number is typed into the narrative: percentages ("+0.1 %"), numbers with units
  ("7.70 m s"), ranges ("0.52–1.00"), scientific notation ("10^{-4}") and decimals are looked
  for in the text (code, labels, roles, link targets and display math left out; inline math
  kept, because that is where a typed constant sits). A number is allowed when it is one the
  paper prints (``jibcrane_core.mathematics.printed``), a default of a notebook's
  ``parameters`` cell, or on the short explicit list ``ALLOWED`` below (a percentage only when
  it is on that list); numbers of equations,
  sections, figures, tables, items and vertices are references, not quantities.

The last tests plant each defect in a synthetic text, so that neither check passes because it
looks at nothing.
"""

import ast
import json
import math
import re
from collections import defaultdict
from pathlib import Path

from jibcrane_core.mathematics import printed

REPO = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((REPO / "notebooks").glob("[0-9][0-9]_*.ipynb"))

# Numbers the narrative may type although neither the paper prints them nor a parameters cell
# holds them, each with its reason. Keep it short: anything computed is glued.
ALLOWED = {
    1.875: "peak |l'| of a minimum-jerk profile is 15/8 |Δl|/T (a property of the polynomial)",
    5.774: "peak |l''| of a minimum-jerk profile is 10/√3 |Δl|/T² (a property of the polynomial)",
}


# --- the narrative --------------------------------------------------------------------------

def narrative():
    """(where, markdown) for every book page and every markdown cell of every notebook."""
    for page in sorted((REPO / "book").glob("*.md")):
        yield page.relative_to(REPO).as_posix(), page, page.read_text()
    for nb in NOTEBOOKS:
        for i, cell in enumerate(json.loads(nb.read_text())["cells"]):
            if cell["cell_type"] == "markdown":
                yield f"{nb.relative_to(REPO).as_posix()} (cell {i})", nb, "".join(cell["source"])


# --- glue references and definitions --------------------------------------------------------

GLUE_ROLE = re.compile(r"\{glue(?::(?:text|any|md))?:?\}`([^`]+)`")
GLUE_DIRECTIVE = re.compile(r"^(`{3,}|:{3,})\{glue(?::(?:any|figure|math|md))?\}[ \t]*(\S+)[ \t]*\n"
                            r"((?:[ \t]*:[\w-]+:.*\n)*)", re.M)


def glue_references(text, source):
    """(notebook path, glue name) of every glue reference of ``text`` written in ``source``.

    A reference without ``path::`` (or a directive without ``:doc:``) is to ``source`` itself.
    """
    refs = []
    for m in GLUE_ROLE.finditer(text):
        target = m.group(1)
        path, _, rest = target.rpartition("::")
        name = rest.split(":", 1)[0]  # {glue:text}`name:.2f`
        refs.append((path, name))
    for m in GLUE_DIRECTIVE.finditer(text):
        doc = re.search(r":doc:\s*(\S+)", m.group(3))
        refs.append((doc.group(1) if doc else "", m.group(2)))
    out = []
    for path, name in refs:
        target = (source.parent / path).resolve() if path else source
        if target.suffix != ".ipynb":
            target = target.with_suffix(".ipynb")
        out.append((target, name))
    return out


def glue_definitions(notebook):
    """Names glued by the stored outputs of ``notebook`` (what the book shows), with counts."""
    names = defaultdict(int)
    for cell in json.loads(notebook.read_text())["cells"]:
        for output in cell.get("outputs", []):
            name = output.get("metadata", {}).get("scrapbook", {}).get("name")
            if name is not None:
                names[name] += 1
    return dict(names)


def test_every_glue_reference_names_a_glue_of_its_notebook():
    defined = {nb.resolve(): glue_definitions(nb) for nb in NOTEBOOKS}
    assert all(defined.values()), "a notebook without stored glue outputs: re-execute it"
    missing = []
    n_refs = 0
    for where, source, text in narrative():
        for target, name in glue_references(text, source.resolve()):
            n_refs += 1
            if target not in defined:
                missing.append(f"{where}: {name} refers to {target.name}, not a chapter")
            elif name not in defined[target]:
                missing.append(f"{where}: {name} is not glued by {target.name}")
    assert n_refs > 100, n_refs  # the parser sees the book's references
    assert not missing, "\n".join(missing)


GLUE_MD_ROLE = re.compile(r"\{glue:md\}`([^`]+)`")


def test_every_glue_md_role_parses_its_markdown_as_myst():
    """``{glue:md}`key``` pastes the glued Markdown as CommonMark, without the book's math:
    a "$P$" in it reaches the reader as "$P$" (tools/check_book.py's raw-tex found one). The
    role must name the ``:myst`` format, ``{glue:md}`key:myst```."""
    roles = [(where, m.group(1)) for where, _, text in narrative()
             for m in GLUE_MD_ROLE.finditer(text)]
    assert roles  # the chapters use the role
    plain = [f"{where}: {{glue:md}}`{key}`" for where, key in roles if not key.endswith(":myst")]
    assert not plain, "\n".join(plain)


def test_each_glue_name_is_defined_by_one_notebook_the_one_it_names():
    where = defaultdict(list)
    for nb in NOTEBOOKS:
        for name in glue_definitions(nb):
            where[name].append(nb.name)
    twice = {n: nbs for n, nbs in where.items() if len(nbs) > 1}
    assert not twice, twice
    misplaced = [f"{n} in {nbs[0]}" for n, nbs in where.items()
                 if re.match(r"nb\d\d-", n) and not nbs[0].startswith(n[2:4] + "_")]
    unprefixed = [f"{n} in {nbs[0]}" for n, nbs in where.items() if not re.match(r"nb\d\d-", n)]
    assert not misplaced and not unprefixed, (misplaced, unprefixed)


# --- typed numbers --------------------------------------------------------------------------

FENCE = re.compile(r"^(`{3,}|~{3,}|:{3,})(\{[\w:-]+\}|\w*)[^\n]*\n(.*?)^\1[ \t]*$", re.M | re.S)
CODE_DIRECTIVES = {"{code-cell}", "{code-block}", "{code}", "{math}", "{glue}", "{glue:any}",
                   "{glue:math}", "{bibliography}", "{eval-rst}", "{book-bibtex}"}
OPTION = re.compile(r"^[ \t]*:[\w-]+:.*$", re.M)


def prose(text):
    """``text`` without what is not prose: code, display math, options, roles, labels, links."""
    def fence(m):
        kind = m.group(2)
        if not kind.startswith("{") or kind in CODE_DIRECTIVES:
            return "\n"  # code, math blocks
        return OPTION.sub("", m.group(0).split("\n", 1)[0].split("}", 1)[1] + "\n" + m.group(3))
    prev = None
    while prev != text:
        prev, text = text, FENCE.sub(fence, text)
    text = re.sub(r"^\([\w-]+\)=[ \t]*$", "", text, flags=re.M)              # (label)=
    text = re.sub(r"\$\$.*?\$\$", " ", text, flags=re.S)                     # display math
    text = re.sub(r"\\begin\{(\w+\*?)\}.*?\\end\{\1\}", " ", text, flags=re.S)
    text = re.sub(r"\{[\w:-]+\}`[^`]*`", " ", text)                          # roles
    text = re.sub(r"`[^`\n]*`", " ", text)                                   # inline code
    text = re.sub(r"\]\([^)]*\)", "]", text)                                 # link targets
    return text


NUM = r"[-+−±]?\d+(?:\.\d+)?"
SCI = rf"{NUM}\s*(?:\\cdot|\\times|×|·)\s*10\^\{{?[-−]?\d+\}}?|{NUM}[eE][-+]?\d+|10\^\{{?[-−]?\d+\}}?"
UNIT = (r"(?:m\s?s|mm|ms|m/s²|m/s\^2|m/s|N\s?s/m|N\s?m/A|N/A|kg|Hz|rad|cm|1/s|A|N|s|m|%|\\%"
        r"|\\,\\mathrm\{[\w/ ]+\}|\\,\\%)")
PATTERNS = [  # first match wins for a position
    ("range", re.compile(rf"(?<![\w.§])({NUM}\s*(?:–|--|…|\.\.\.|\\ldots|\\dots)\s*{NUM})(?![\w)])")),
    ("scientific", re.compile(rf"(?<![\w.])({SCI})")),
    ("percentage", re.compile(rf"(?<![\w.])({NUM})\s*(?:%|\\%|\\,\\%|percent)")),
    ("with unit", re.compile(rf"(?<![\w.\\^_{{])({NUM})\s*{UNIT}(?![\w/])")),
    ("decimal", re.compile(r"(?<![\w.§\\^_{])([-+−±]?\d+\.\d+)(?![\w.])")),
]
# A number right after these words is a reference (eq. (5)–(7), Figs. 3–4, §2.1, vertices 1–8).
REFERENCE = re.compile(r"(?:eqs?\.|Eqs?\.|equations?|Figs?\.|Figures?|§|[Cc]hapters?|[Tt]ables?|"
                       r"[Ss]ections?|items?|rows?|columns?|vertices|vertex|steps?|[Tt]heorems?)"
                       r"[\s(]*$")
SCI_VALUE = re.compile(r"([-+−±]?\d+(?:\.\d+)?)?\s*(?:\\cdot|\\times|×|·|[eE])?\s*(?:10\^)?\{?([-−+]?\d+)?\}?")


def _values(token):
    """The numbers a matched token stands for (a range gives two)."""
    token = token.replace("−", "-").replace("±", "")
    if re.search(r"\\cdot|\\times|×|·|10\^", token):
        m = re.match(r"\s*([-+]?\d+(?:\.\d+)?)?\s*(?:\\cdot|\\times|×|·)?\s*10\^\{?([-+]?\d+)\}?", token)
        mant = float(m.group(1)) if m and m.group(1) else 1.0
        return [mant * 10.0 ** int(m.group(2))] if m else []
    return [float(x) for x in re.findall(r"[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?", token)]


def _flatten(value):
    if isinstance(value, (list, tuple)):
        return [x for v in value for x in _flatten(v)]
    if hasattr(value, "tolist"):
        return _flatten(value.tolist())
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return []
    return [float(value)]


def parameter_defaults():
    """Every number assigned in the ``parameters`` cell of a chapter (its defaults)."""
    values = []
    for nb in NOTEBOOKS:
        for cell in json.loads(nb.read_text())["cells"]:
            if "parameters" in cell.get("metadata", {}).get("tags", []):
                for node in ast.walk(ast.parse("".join(cell["source"]))):
                    if isinstance(node, ast.Assign):
                        try:
                            values += _flatten(ast.literal_eval(node.value))
                        except ValueError:
                            pass
    return values


def allowed_values():
    paper = [x for name in printed.__all__ for x in _flatten(getattr(printed, name))]
    return sorted({abs(v) for v in paper + parameter_defaults() + list(ALLOWED)})


def typed_numbers(text, allowed):
    """(kind, token, context) of every number of ``prose(text)`` that is not allowed."""
    text = prose(text)
    found, taken = [], []
    for kind, pattern in PATTERNS:
        for m in pattern.finditer(text):
            start, end = m.span(1)
            if any(a <= start < b or a < end <= b for a, b in taken):
                continue
            taken.append((start, end))
            if REFERENCE.search(text[max(0, start - 14):start]):
                continue
            values = _values(m.group(1))
            # A percentage is a result or a rule, never a printed constant or a default.
            pool = ALLOWED if kind == "percentage" else allowed
            if values and all(any(math.isclose(abs(v), a, rel_tol=1e-9, abs_tol=1e-12)
                                  for a in pool) for v in values):
                continue
            context = " ".join(text[max(0, start - 50):end + 20].split())
            found.append((kind, m.group(0).strip(), context))
    return found


def test_no_result_number_is_typed_into_the_narrative():
    allowed = allowed_values()
    offenders = []
    for where, _, text in narrative():
        offenders += [f"{where}: [{kind}] {token!r} in …{context}…"
                      for kind, token, context in typed_numbers(text, allowed)]
    assert not offenders, f"{len(offenders)} typed numbers (glue them):\n" + "\n".join(offenders)


# --- the checks find what is planted --------------------------------------------------------

def test_typed_numbers_are_found_and_references_constants_and_code_are_not():
    allowed = allowed_values()
    planted = ("The IAE falls from 7.70 m s to 6.1 m s (+0.1 %, i.e. 3\\,\\% less), over "
               "0.52–1.00 of the range; it agrees to about $10^{-7}$ and to 1e-6, at $l=0.43$.")
    kinds = [(k, t) for k, t, _ in typed_numbers(planted, allowed)]
    assert kinds == [("range", "0.52–1.00"), ("scientific", "10^{-7}"), ("scientific", "1e-6"),
                     ("percentage", "+0.1 %"), ("percentage", "3\\,\\%"),
                     ("with unit", "7.70 m s"), ("with unit", "6.1 m s"),
                     ("decimal", "0.43")], kinds
    clean = ("eqs. (5)–(7) and Figs. 3–4, §2.1, Figure 5.1, vertices 1–8, Table 5.2; the paper's "
             "$f_v=6.2$, $f_s=2.3$ N, $\\gamma_s=5.5\\cdot10^{-5}$, $K_I=-0.0236$, the box "
             "$l\\in[0.1, 0.7]$ m and a horizon of 30 s; the IAE {glue:text}`nb05-iae-lq:.2f` m s; "
             "`x = 7.70` is code.\n\n```python\ny = 0.52\n```\n\n$$e = 2.71828$$\n\n"
             "```{glue:figure} nb05-fig\n:name: fig-nb05-x\n:width: 0.8\n\nA caption.\n```\n")
    assert typed_numbers(clean, allowed) == []
    # A number typed into a figure caption is prose.
    assert [t for _, t, _ in typed_numbers(clean.replace("A caption.", "IAE 7.70 m s."), allowed)] \
        == ["7.70 m s"]


def test_glue_references_are_parsed_and_resolved(tmp_path):
    page = tmp_path / "book" / "intro.md"
    text = ("{glue:text}`../notebooks/05_x.ipynb::nb05-iae-lq:.2f` and {glue:}`nb05-y` and "
            "{glue:text}`nb05-z`\n\n```{glue} nb05-fig-a\n:doc: ../notebooks/05_x.ipynb\n```\n\n"
            "```{glue:figure} nb05-fig-b\n:name: fig-nb05-b\n\nCaption.\n```\n")
    refs = glue_references(text, page)
    nb = (tmp_path / "notebooks" / "05_x.ipynb").resolve()
    assert refs == [(nb, "nb05-iae-lq"), (page.with_suffix(".ipynb"), "nb05-y"),
                    (page.with_suffix(".ipynb"), "nb05-z"), (nb, "nb05-fig-a"),
                    (page.with_suffix(".ipynb"), "nb05-fig-b")]
    nb.parent.mkdir(parents=True)
    nb.write_text(json.dumps({"cells": [{"cell_type": "code", "source": [], "outputs": [
        {"output_type": "display_data", "metadata": {"scrapbook": {"name": "nb05-iae-lq"}}},
        {"output_type": "display_data", "metadata": {"scrapbook": {"name": "nb05-iae-lq"}}}]}]}))
    assert glue_definitions(nb) == {"nb05-iae-lq": 2}
