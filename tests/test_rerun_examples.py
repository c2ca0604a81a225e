"""The re-run examples of README.md and book/rerun.md run as printed; list parameters typed as
text and unwritable ``results_path`` values are handled by the validation cell.

Each fenced ``bash`` block that calls papermill is executed with bash from the repository
root, ``.venv/bin`` first on ``PATH``. Two substitutions keep the run fast and isolated:
``/tmp/`` becomes this test's temporary folder, and every papermill command of a chapter with
a simulation horizon (a ``t_final`` parameter: chapters 5, 8, 9) runs 2 s of it (its
``-p t_final`` value becomes 2, or ``-p t_final 2`` is added when it gives none). A ``text`` block right after a
``bash`` block is the output the page promises: the numbers the block prints must be those.

The keys that book/rerun.md lists for each chapter's JSON are those the notebook writes: read
from the notebook's ``write_results`` call (a dict literal, or the literal a package function
returns), and, when a default run has left ``notebooks/results/*.json``, from those files.
"""

import ast
import json
import math
import os
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from jibcrane_core.book.parameters import validate_parameters
from jibcrane_core.workflow.spec import notebook_parameter_names

REPO = Path(__file__).resolve().parent.parent
#: The horizon [s] of every example run of a chapter with a ``t_final`` parameter.
QUICK_T_FINAL = "2"
HORIZON_CHAPTERS = {nb.stem for nb in (REPO / "notebooks").glob("[0-9][0-9]_*.ipynb")
                    if "t_final" in notebook_parameter_names(nb.read_text())}


def _bash_blocks(path, section=None):
    """The papermill ``bash`` blocks of ``path``, each with the ``text`` block after it (or None)."""
    text = path.read_text()
    if section is not None:
        start = text.index(section)
        nxt = text.find("\n## ", start + len(section))
        text = text[start:nxt if nxt > 0 else None]
    blocks = re.findall(r"```bash\n(.*?)```((?:\s*\n[^`\n][^\n]*)*?\s*\n```text\n(.*?)```)?",
                        text, flags=re.S)
    return [(b, out if after else None) for b, after, out in blocks if "papermill" in b]


EXAMPLES = ([("README.md", *b) for b in _bash_blocks(REPO / "README.md",
                                                     "## Re-run a chapter with your own numbers")]
            + [("book/rerun.md", *b) for b in _bash_blocks(REPO / "book" / "rerun.md")])
NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def _same_numbers(printed, promised, rel=2e-3, abs_=2e-4):
    """The numbers of ``printed`` equal those of ``promised`` (rounded output, solver tolerance)."""
    a, b = NUMBER.findall(printed), NUMBER.findall(promised)
    return len(a) == len(b) and all(math.isclose(float(x), float(y), rel_tol=rel, abs_tol=abs_)
                                    for x, y in zip(a, b))


def _shorter(command):
    """``command`` (one shell command) with a horizon of :data:`QUICK_T_FINAL` seconds when it
    runs a chapter of :data:`HORIZON_CHAPTERS` with papermill."""
    chapter = re.search(r"(\d\d_\w+)\.ipynb", command)
    if "papermill" not in command or chapter is None or chapter[1] not in HORIZON_CHAPTERS:
        return command
    if re.search(r"-p\s+t_final\s", command):
        return re.sub(r"(-p\s+t_final\s+)\S+", rf"\g<1>{QUICK_T_FINAL}", command)
    return re.sub(r"papermill\b", f"papermill -p t_final {QUICK_T_FINAL}", command, count=1)


def _run(block, tmp):
    # one command per line that does not end with a backslash
    block = "\n".join(_shorter(c) for c in re.split(r"(?<!\\)\n", block))
    block = block.replace("/tmp/", f"{tmp}/")
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
               MPLBACKEND="module://matplotlib_inline.backend_inline")
    proc = subprocess.run(["bash", "-e", "-c", block], cwd=REPO, env=env, capture_output=True,
                          text=True, timeout=900)
    return block, proc


def test_every_papermill_example_runs_as_printed(tmp_path):
    assert len(EXAMPLES) >= 6 and {src for src, *_ in EXAMPLES} == {"README.md", "book/rerun.md"}
    assert sum(promised is not None for *_, promised in EXAMPLES) >= 2
    with ThreadPoolExecutor(max_workers=2) as pool:  # the machine has two cores
        runs = list(pool.map(lambda ex: (ex[0], *_run(ex[1], tmp_path), ex[2]), EXAMPLES))
    for src, block, proc, promised in runs:
        assert proc.returncode == 0, f"{src}:\n{block}\n{proc.stderr[-3000:]}"
        for out in re.findall(r"-p results_path (\S+)", block):
            data = json.loads(Path(out).read_text())
            assert data, f"{src}: empty results in {out}"
        if promised is not None:
            assert _same_numbers(proc.stdout, promised), (
                f"{src}: the page promises\n{promised}but the block prints\n{proc.stdout}")
    # What book/rerun.md says of its first two examples: the integral weight moves K (|K_I|
    # several times larger, K_xi larger, |K_gamma| smaller), the scale of Q does not (the
    # bound scales by 10; the Q x 10 run prints the default K, compared above).
    qz = json.loads((tmp_path / "02_qz.json").read_text())
    q10 = json.loads((tmp_path / "02_q10.json").read_text())
    assert abs(qz["K"][4]) > 3 * abs(q10["K"][4]) and qz["K"][0] > q10["K"][0]
    assert abs(qz["K"][1]) < abs(q10["K"][1])
    # the documented values reached the notebooks
    motor = json.loads((tmp_path / "02_motor.json").read_text())
    assert motor["params"]["k_t"] == 1000.0 and motor["status"] == "optimal"
    heavy = json.loads((tmp_path / "01_heavy.json").read_text())
    assert "0.9" in json.dumps(heavy)


def test_infeasible_box_stops_chapter_2_with_its_certificate(tmp_path):
    """The example named in book/rerun.md: refused by a certified verdict, not an assert."""
    _, proc = _run(".venv/bin/papermill notebooks/02_robust_lq_synthesis.ipynb "
                   "/tmp/02_bad.ipynb --cwd notebooks -p ldd_bounds \"[-20, 20]\" "
                   "-p results_path /tmp/02_bad.json", tmp_path)
    assert proc.returncode != 0
    assert "LMIInfeasibleError" in proc.stderr and "AssertionError" not in proc.stderr
    assert "no robust LQ controller for this box" in proc.stderr
    assert not (tmp_path / "02_bad.json").exists()


@pytest.mark.parametrize("name, text, expected", [
    ("l_bounds", "[0.2, 0.9]", (0.2, 0.9)),
    ("ld_bounds", "(-0.1, 0.1)", (-0.1, 0.1)),
    ("ldd_bounds", " [-1, 1] ", (-1.0, 1.0)),
    ("phi1_bounds", "[-1.1, 1.1]", (-1.1, 1.1)),
    ("phi3_bounds", "[-0.3, 0.3]", (-0.3, 0.3)),
])
def test_bounds_typed_as_text_are_parsed(name, text, expected):
    assert validate_parameters(**{name: text})[name] == expected


def test_q_diag_typed_as_text_is_parsed():
    out = validate_parameters(Q_diag="[2000, 500, 100, 100, 100, 0, 0]")["Q_diag"]
    assert out.tolist() == [2000, 500, 100, 100, 100, 0, 0]


@pytest.mark.parametrize("name, text", [
    ("l_bounds", "[0.2, abc]"), ("l_bounds", "0.2"), ("Q_diag", "[1, 2, 'x', 4, 5, 0, 0]"),
    ("ld_bounds", "[True, 1]"), ("ldd_bounds", "{'a': 1}"), ("Q_diag", "")])
def test_text_that_is_not_a_list_of_numbers_names_the_parameter(name, text):
    with pytest.raises(ValueError, match=rf"^{name} must be a list of numbers"):
        validate_parameters(**{name: text})


def test_text_list_still_goes_through_its_rule():
    with pytest.raises(ValueError, match=r"^l_bounds must be a pair"):
        validate_parameters(l_bounds="[0.1, 0.2, 0.3]")
    with pytest.raises(ValueError, match=r"^ld_bounds is reversed"):
        validate_parameters(ld_bounds="[0.2, -0.2]")


def test_the_refusal_of_an_unknown_name_is_quoted_as_the_code_gives_it():
    """README.md and book/rerun.md quote chapter 5's message for ``-p gama_s 5.5``."""
    from jibcrane_core.book.parameters import check_parameter_names
    from jibcrane_core.workflow.spec import notebook_parameter_names

    chapter5 = REPO / "notebooks" / "05_friction_simulation.ipynb"
    names = notebook_parameter_names(chapter5.read_text())
    with pytest.raises(ValueError) as err:
        check_parameter_names(["gama_s"], names)
    for doc in ("README.md", "book/rerun.md"):
        assert f"`{err.value}`" in (REPO / doc).read_text(), doc


def _literal_keys(node, where):
    """String keys of a dict literal, and whether it also spreads another mapping (``**x``)."""
    keys = [k.value for k in node.keys if isinstance(k, ast.Constant)]
    assert all(k is None or isinstance(k, ast.Constant) for k in node.keys), where
    return set(keys), any(k is None for k in node.keys)


def _written_keys(notebook):
    """Top-level keys of the dict the notebook passes to ``write_results`` (and if it is open)."""
    found = []
    for cell in json.loads(notebook.read_text())["cells"]:
        if cell["cell_type"] != "code":
            continue
        src = "\n".join(line for line in "".join(cell["source"]).splitlines()
                        if not line.lstrip().startswith(("%", "!")))
        for node in ast.walk(ast.parse(src)):
            if not (isinstance(node, ast.Call) and getattr(node.func, "id", None) == "write_results"):
                continue
            arg = node.args[1]
            if isinstance(arg, ast.Call):  # a package function that returns the dict literal
                module = REPO / "jibcrane_core" / "book" / f"{arg.func.value.id}.py"
                (func,) = [f for f in ast.parse(module.read_text()).body
                           if isinstance(f, ast.FunctionDef) and f.name == arg.func.attr]
                (arg,) = [n.value for n in ast.walk(func)
                          if isinstance(n, ast.Return) and isinstance(n.value, ast.Dict)]
            assert isinstance(arg, ast.Dict), f"{notebook.name}: write_results of a non-literal"
            found.append(_literal_keys(arg, notebook.name))
    assert len(found) == 1, f"{notebook.name}: {len(found)} write_results calls"
    return found[0]


def _listed_keys():
    """book/rerun.md's list: notebook stem -> the keys it names for that chapter's JSON."""
    text = (REPO / "book" / "rerun.md").read_text()
    section = text[text.index("(rerun-json-keys)="):]
    listed = {}
    for stem, keys in re.findall(r"^\* .*?\(`(\d\d_\w+)\.json`\): (.*)$", section, flags=re.M):
        listed[stem] = set(re.findall(r"`([^`]+)`", keys))
    return listed


def test_listed_json_keys_are_what_each_chapter_writes():
    listed = _listed_keys()
    notebooks = sorted((REPO / "notebooks").glob("[0-9][0-9]_*.ipynb"))
    assert set(listed) == {nb.stem for nb in notebooks}
    results = REPO / "notebooks" / "results"
    for nb in notebooks:
        keys, spread = _written_keys(nb)
        if spread:  # the literal's own keys are listed; the file says the rest
            assert keys <= listed[nb.stem], (nb.name, sorted(keys - listed[nb.stem]))
        else:
            assert keys == listed[nb.stem], (nb.name, sorted(keys ^ listed[nb.stem]))
        default_run = results / f"{nb.stem}.json"
        if default_run.exists():
            written = set(json.loads(default_run.read_text()))
            assert written == listed[nb.stem], (default_run.name, sorted(written ^ listed[nb.stem]))


def test_the_key_list_check_sees_a_missing_and_an_extra_key(tmp_path):
    """_written_keys reads a planted notebook: a key added to the code is not on the list."""
    nb = {"cells": [{"cell_type": "code", "source": [
        "%matplotlib inline\n", "write_results(results_path, {'a': 1, 'b': 2, **box.as_dict()})"]}]}
    path = tmp_path / "09_x.ipynb"
    path.write_text(json.dumps(nb))
    assert _written_keys(path) == ({"a", "b"}, True)
    nb["cells"][0]["source"][1] = "write_results(results_path, {'a': 1})"
    path.write_text(json.dumps(nb))
    assert _written_keys(path) == ({"a"}, False)
    assert _listed_keys()["02_robust_lq_synthesis"] >= {"K", "cost_bound"}
