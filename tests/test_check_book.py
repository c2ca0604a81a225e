"""tools/check_book.py: a synthetic site with one planted defect per page is caught page by page,
and a clean page passes. Needs Debian's chromium (installed by the checker when missing and
run as root); skipped when it cannot be had."""
import importlib.util
import shutil
import sys
from pathlib import Path

import pytest
from PIL import Image

# One pytest-xdist worker for the three Chromium tests: the module's fixture installs chromium
# when it is missing, and two apt-get runs at once would fail on dpkg's lock.
pytestmark = pytest.mark.xdist_group("chromium")

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("check_book", ROOT / "tools" / "check_book.py")
check_book = importlib.util.module_from_spec(spec)
sys.modules["check_book"] = check_book
spec.loader.exec_module(check_book)

MATHJAX = Path(sys.prefix) / "lib" / f"python{sys.version_info[0]}.{sys.version_info[1]}" / \
    "site-packages" / "sphinx-mathjax-offline" / "static" / "mathjax" / "tex-chtml.js"

# The content column is 700 px wide, as in the book's theme a fixed-width article.
PAGE = """<!DOCTYPE html><html><head><meta charset="utf-8">{head}</head>
<body style="margin:0"><main><article class="bd-article" style="width:700px;padding:0 10px">
{body}
</article></main></body></html>"""
MATHJAX_HEAD = ('<script>window.MathJax = {"options": {"processHtmlClass": "math"}}</script>'
                '<script defer src="tex-chtml.js"></script>')
# A numbered, captioned table as Sphinx writes a MyST list-table with :name:.
CAPTIONED = ('<table class="table" id="tbl-x"><caption><span class="caption-number">Table 5.1 </span>'
             '<span class="caption-text">Results</span></caption><thead><tr><th>IAE [m s]</th></tr>'
             '</thead><tbody><tr><td>{cell}</td></tr></tbody></table>')
# Planted defects: page -> (body, the one kind the checker must report).
PAGES = {
    "merror.html": ('<p class="tex2jax_ignore mathjax_ignore">An error: <span class="math">\\(\\frac{a}\\)</span></p>',
                    "mathjax"),
    "rawmath.html": ('<p class="tex2jax_ignore mathjax_ignore">A formula left as text: $$x = 1$$.</p>', "raw-math"),
    "splitmath.html": ('<p class="tex2jax_ignore mathjax_ignore">Split: $<span class="math">\\(r_i\\)</span> rest</p>',
                       "raw-math"),
    "overflow.html": ('<div class="cell_output"><pre style="overflow:auto">short\n' + "x" * 200
                      + "</pre></div>", "overflow"),
    "wideformula.html": ('<div class="math">\\[' + " + ".join(f"a_{{{i}}}" for i in range(60))
                         + "\\]</div>", "overflow"),
    "codeoverflow.html": ('<div class="cell_input"><pre style="overflow:auto">y = ' + "1 + " * 60
                          + "1</pre></div>", "code-overflow"),
    "shrunk.html": ('<img src="wide.png" style="max-width:100%">', "figure-shrunk"),
    "brokenlink.html": ('<a href="missing.html">gone</a>', "broken-link"),
    "brokenanchor.html": ('<a href="index.html#no-such-anchor">gone</a>', "broken-link"),
    # Generated text (display(Markdown(...)) parsed as CommonMark): a $...$ pair left as text.
    "rawtexpair.html": ('<div class="cell_output"><div class="output text_markdown"><p>The rate '
                        '$\\gamma_s$ is small.</p></div></div>', "raw-tex"),
    # A TeX control word in a cell of a numbered table (the table itself is fine).
    "rawtexword.html": (CAPTIONED.format(cell="\\frac{1}{2}"), "raw-tex"),
    # A line a cell prints (stream output, a pre inside .highlight) with TeX in it.
    "rawtexprinted.html": ('<div class="cell_output"><div class="output stream highlight-myst-ansi">'
                           '<div class="highlight"><pre>label x_{12} done</pre></div></div></div>',
                           "raw-tex"),
    # A markdown pipe table (no caption), a DataFrame's HTML in an output, a caption without
    # a number, and a folded uncaptioned table.
    "pipetable.html": ("<table><thead><tr><th>a</th></tr></thead><tbody><tr><td>1</td></tr>"
                       "</tbody></table>", "table-uncaptioned"),
    "dataframe.html": ('<div class="cell_output"><table border="1" class="dataframe"><tr><th>IAE</th>'
                       "</tr><tr><td>7.7</td></tr></table></div>", "table-uncaptioned"),
    "unnumbered.html": ('<table><caption><span class="caption-text">A caption</span></caption>'
                        "<tr><td>1</td></tr></table>", "table-uncaptioned"),
    "foldedtable.html": ('<details class="hide above-output"><summary>Show</summary><div class="cell_output">'
                         "<table><tr><td>1</td></tr></table></div></details>", "table-uncaptioned"),
    # Layout: a numbered table wider than the 700 px column (a long unbreakable cell), and a
    # number that a narrow table breaks across two lines.
    "widetable.html": (CAPTIONED.format(cell="x" * 150), "overflow"),
    "brokennumber.html": (CAPTIONED.replace('class="table"', 'class="table" style="width:50px;'
                                            'table-layout:fixed"').format(cell="7.86 × 10⁻⁵"),
                          "number-broken"),
    # A prose rule, reported from the page's HTML alongside the browser's measurements.
    "enotation.html": ("<p>The rate is 5.5e-05 here.</p>", "e-notation"),
}
CLEAN = ('<h1 id="top">Clean</h1><p class="tex2jax_ignore mathjax_ignore">Inline <span class="math">\\(a+b\\)</span>'
         ' and a display <span class="math">\\[E = mc^2\\]</span>.</p>'
         '<div class="cell_output"><pre style="overflow:auto">a short output line</pre></div>'
         '<img src="narrow.png" style="max-width:100%"> <a href="sub/other.html#sec">other</a>'
         ' <a href="https://example.invalid/x.html">external</a> <a href="#top">top</a>'
         # TeX inside code is code: inline code, a code cell's input; a numbered table.
         '<p>The option <code>$\\gamma_s$</code> and <code>\\frac</code>.</p>'
         '<div class="cell_input"><div class="highlight"><pre>label = r"$\\sigma_{1}$"</pre></div></div>'
         + CAPTIONED.format(cell="7.70") + '<table><caption><span class="caption-number">Table 2 '
         '</span>Unnumbered chapter</caption><tr><td>1</td></tr></table>'
         # Sphinx's general index lays itself out in a table: not a content table.
         '<table class="indextable genindextable"><tr><td>a</td></tr></table>')
OTHER = '<h2 id="sec">Section</h2><a href="../index.html#top">back</a> <img src="../narrow.png">'


@pytest.fixture(scope="module")
def chromium():
    exe = check_book.ensure_chromium(install=True)
    if exe is None:
        pytest.skip("chromium not installed and not installable here")
    if not MATHJAX.exists():
        pytest.skip(f"MathJax bundle not found at {MATHJAX}")
    return exe


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    root = tmp_path_factory.mktemp("site")
    shutil.copy(MATHJAX, root / "tex-chtml.js")
    Image.new("RGB", (1500, 200), "white").save(root / "wide.png")   # shown at 700 px: 47 %
    Image.new("RGB", (600, 200), "white").save(root / "narrow.png")  # shown at natural size
    (root / "index.html").write_text(PAGE.format(head=MATHJAX_HEAD, body=CLEAN))
    (root / "sub").mkdir()
    (root / "sub" / "other.html").write_text(PAGE.format(head="", body=OTHER))
    for name, (body, _) in PAGES.items():
        (root / name).write_text(PAGE.format(head=MATHJAX_HEAD, body=body))
    # Redirect pages (as Jupyter Book's index.html): only their target is checked.
    for name, target in [("redirect.html", "sub/other.html"), ("badredirect.html", "gone.html")]:
        (root / name).write_text(f'<meta http-equiv="Refresh" content="0; url={target}" />')
    return root


@pytest.mark.notebook  # headless Chromium
def test_each_planted_defect_is_caught_and_the_clean_pages_pass(chromium, site):
    result = check_book.check_site(site, width=1000, install=False, mathjax_timeout_ms=10000)
    kinds = {page: sorted({d["kind"] for d in defects}) for page, defects in result["pages"].items()}
    assert kinds["index.html"] == [] and kinds["sub/other.html"] == [], result["pages"]
    for name, (_, kind) in PAGES.items():
        assert kinds[name] == [kind], (name, result["pages"][name])
    assert kinds["redirect.html"] == [] and kinds["badredirect.html"] == ["broken-link"]
    assert set(kinds) == {"index.html", "sub/other.html", "redirect.html", "badredirect.html", *PAGES}
    # The numbers behind two verdicts: the wide image is shown at 700 of 1500 px, and the
    # overflowing output has exactly one line wider than the column.
    (shrunk,) = result["pages"]["shrunk.html"]
    assert "natural 1500 px shown at 700 px" in shrunk["detail"]
    assert len(result["pages"]["overflow.html"]) == 1
    assert result["column_px"]["index.html"] == 700
    # The raw-TeX defects name where the text came from and quote it.
    (pair,) = result["pages"]["rawtexpair.html"]
    assert pair["detail"].startswith("generated <p>") and "$\\gamma_s$" in pair["detail"]
    (printed,) = result["pages"]["rawtexprinted.html"]
    assert "x_{12}" in printed["detail"]
    (folded,) = result["pages"]["foldedtable.html"]
    assert folded["detail"].startswith("generated table (folded), no caption")
    (unnumbered,) = result["pages"]["unnumbered.html"]
    assert "caption without a number" in unnumbered["detail"]


@pytest.mark.notebook  # headless Chromium
def test_main_exit_status_and_summary(chromium, site, capsys, tmp_path):
    good = tmp_path / "good"
    good.mkdir()
    shutil.copy(site / "narrow.png", good / "narrow.png")
    (good / "index.html").write_text(PAGE.format(head="", body='<img src="narrow.png">'))
    assert check_book.main([str(good), "--no-install"]) == 0
    assert check_book.main([str(site), "--no-install", "--width", "1000"]) == 1
    out = capsys.readouterr().out
    assert "shrunk.html (column 700 px): figure-shrunk 1" in out
    assert "brokenlink.html" in out and "missing.html: no such file" in out


def test_missing_build_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="make book"):
        check_book.check_site(tmp_path / "nothing", install=False)


@pytest.mark.notebook  # headless Chromium
def test_folded_cells_are_not_visible(chromium, tmp_path):
    # A hide-input cell is a closed <details>: its long line is not on the page until unfolded.
    body = ('<details class="hide above-input"><summary>Show code</summary><div class="cell_input">'
            '<pre style="overflow:auto">' + "z" * 300 + "</pre></div></details>")
    (tmp_path / "index.html").write_text(PAGE.format(head="", body=body))
    assert check_book.check_site(tmp_path, width=1000, install=False)["pages"]["index.html"] == []
    (tmp_path / "index.html").write_text(PAGE.format(head="", body=body.replace("<details ", "<details open ")))
    (d,) = check_book.check_site(tmp_path, width=1000, install=False)["pages"]["index.html"]
    assert d["kind"] == "code-overflow"



# --- The prose rules read the built HTML's text: planted defects, no browser needed. ---------

def _page(body):
    return PAGE.format(head="", body=body)


PLANTED_PROSE = {
    "e-notation in prose": ("<p>The rate γₛ = 5.5e-05 is small.</p>", "e-notation", "5.5e-05"),
    "e-notation, plus sign": ("<p>It grows 1e+04 times.</p>", "e-notation", "1e+04"),
    "e-notation, capital E, end of sentence": ("<p>A bound of 2.397E4.</p>", "e-notation", "2.397E4"),
    "e-notation in a table": (CAPTIONED.format(cell="1.2e-07"), "e-notation", "1.2e-07"),
    "e-notation in generated Markdown": ('<div class="cell_output"><div class="output text_markdown">'
                                         "<p>margin 9e-08</p></div></div>", "e-notation", "9e-08"),
    "Python name": ("<p>The horizon t_final is long.</p>", "snake-case", "t_final"),
    "Python name, three parts": ("<p>the rope moves during hoist_l_start.</p>", "snake-case",
                                 "hoist_l_start"),
    "file name in prose": ("<p>see 05_friction_simulation.ipynb</p>", "snake-case",
                           "05_friction_simulation"),
    "Python name in a heading": ("<h2>The results_path</h2>", "snake-case", "results_path"),
    "Python name in a table that is not of parameters": (
        CAPTIONED.format(cell="cost_bound"), "snake-case", "cost_bound"),
    "typed subscript, Greek base": ("<p>the best γ_s here</p>", "subscript", "γ_s"),
    "typed subscript, Greek subscript": ("<p>legend K_γ dotted</p>", "subscript", "K_γ"),
    "typed subscript, Latin": ("<p>the mass m_j = 2.5 kg</p>", "subscript", "m_j"),
    "typed subscript in a caption": ('<figure><figcaption>λ_min(P) = 1</figcaption></figure>',
                                     "subscript", "λ_min"),
    "section number": ("<p>as shown in §2.3, the oracle</p>", "section-number", "§2"),
    "section number with a space": ("<p>see § 4</p>", "section-number", "§ 4"),
    "straight apostrophe in pasted text": ('<p>against <span class="pasted-text">LQ only\'s'
                                           "</span> run</p>", "straight-apostrophe", "'"),
    "negative zero in a table": (CAPTIONED.format(cell="−0.00 %"), "negative-zero", "−0.00"),
    "negative zero, ASCII minus": (CAPTIONED.format(cell="-0.0000"), "negative-zero", "-0.0000"),
    "negative zero of a complex number": (CAPTIONED.format(cell="-0.0000 +0.0000j"),
                                          "negative-zero", "-0.0000"),
    "negative zero in prose": ("<p>the offset is −0 mm</p>", "negative-zero", "−0"),
    "inf as a table value": (CAPTIONED.format(cell="inf"), "table-value", "inf"),
    "Inf with a sign": (CAPTIONED.format(cell="-Inf"), "table-value", "-Inf"),
    "nan as a table value": (CAPTIONED.format(cell="NaN"), "table-value", "NaN"),
    "hyphen-minus in a table": (CAPTIONED.format(cell="-0.5"), "hyphen-minus", "-0.5"),
    "hyphen-minus after a bracket": (CAPTIONED.format(cell="[-0.2609, 0.2609]"), "hyphen-minus",
                                     "-0.2609"),
    "hyphen-minus in a pair of cells' text": (CAPTIONED.format(cell="4.1 / -15.7"),
                                              "hyphen-minus", "-15.7"),
}

# Everything here is legitimate and must pass: names in code, subscripts in math, decimals
# and "× 10ⁿ", small negative numbers, words that contain "inf", a URL with underscores,
# Unicode subscripts, the paper's sections in words, printed output and code cells, a table
# of parameters whose first column holds the names, and the theme's chrome outside <article>.
CLEAN_PROSE = (
    '<p>Set <code>t_final</code> to 40 and <code>results_path</code> to a file; the rate '
    '<span class="math notranslate nohighlight">\\(\\gamma_s\\)</span> = 5.5 × 10⁻⁵ and '
    '<span class="math">\\(K_\\gamma\\)</span> = −0.0236, a change of −0.05 % and −0.0001 m; '
    "the information is infinite in no sense; γₛ and Kγ typed with Unicode; the paper’s "
    "gain; Section 2.3 of "
    'the paper; see <a href="https://example.invalid/a_b/c_d.html">https://example.invalid/a_b</a>; '
    "1_000 is a number; 10–0.5 m is a range; e.g. 2e is not a number.</p>"
    '<div class="cell_input"><div class="highlight"><pre>gamma_s = 5.5e-05  # §2</pre></div></div>'
    '<div class="cell_output"><div class="output stream"><pre>margin 1.2e-07 -0.0000 inf t_final</pre>'
    "</div></div>"
    '<table class="table"><caption><span class="caption-number">Table 6.1 </span>Parameters'
    "</caption><thead><tr><th>parameter</th><th>meaning</th></tr></thead><tbody>"
    "<tr><td>gamma_s</td><td>adaptation rate</td></tr><tr><td>hoist_duration</td>"
    "<td>time of the hoist [s]</td></tr></tbody></table>"
    '<script>var x_y = 1e-5;</script>'
)


@pytest.mark.parametrize("case", PLANTED_PROSE)
def test_each_planted_prose_defect_is_caught(case):
    body, kind, quoted = PLANTED_PROSE[case]
    (defect,) = check_book.prose_defects(_page(body))
    assert defect["kind"] == kind, defect
    assert repr(quoted) in defect["detail"], defect


# A table cell's hyphens that are not the sign of a number: a range, a date, labels.
CLEAN_TABLE = CAPTIONED.format(cell="−0.5, 0.1-0.6 m, 10–20, 2026-12-24, tbl-nb05, K-1, a - b")


def test_legitimate_text_passes_the_prose_rules():
    assert check_book.prose_defects(_page(CLEAN_PROSE)) == []
    assert check_book.prose_defects(_page(CLEAN_TABLE)) == []
    # The theme's navigation (outside the article) is not the page's prose.
    page = _page("<p>clean</p>").replace("<main>", '<nav><a href="x.html">t_final 1e-05</a></nav><main>')
    assert check_book.prose_defects(page) == []


def test_prose_defects_say_where_the_text_is():
    (generated,) = check_book.prose_defects(_page(
        '<div class="cell_output"><div class="output text_markdown"><p>γ_s</p></div></div>'))
    assert generated["detail"].startswith("generated:")
    (cell,) = check_book.prose_defects(_page(CAPTIONED.format(cell="inf")))
    assert cell["detail"].startswith("text table:")
    # A Python name in the header of a table of parameters is still a defect: only the cells
    # under a "parameter"/"key"/"name" header hold names as content.
    header = ('<table><thead><tr><th>parameter</th><th>default_value</th></tr></thead><tbody>'
              "<tr><td>a_b_c</td><td>1</td></tr></tbody></table>")
    (head,) = check_book.prose_defects(_page(header))
    assert head["kind"] == "snake-case" and head["detail"].startswith("text table header:")


def test_a_table_of_parameters_allows_names_only_in_its_name_column():
    table = ('<table><thead><tr><th>key</th><th>meaning</th></tr></thead><tbody>'
             "<tr><td>iae_lq</td><td>the IAE of LQ, cf. iae_mrac</td></tr></tbody></table>")
    (defect,) = check_book.prose_defects(_page(table))
    assert defect["kind"] == "snake-case" and "'iae_mrac'" in defect["detail"]
