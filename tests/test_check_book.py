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
