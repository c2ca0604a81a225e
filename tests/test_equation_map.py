"""The equation map of the book (``book/equations.md``) names only things that exist.

Every equation (1)-(36) of the paper has an entry; every function it names imports; every test
it names is a test function of that file and exercises the row: it (or a helper, fixture or
parametrization of its file or of ``conftest.py`` that it uses) refers to at least one of the
row's functions, and every function of the row is referred to by one of its tests; every
chapter it names is a notebook of the book.
"""

import ast
import importlib
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
MAP = REPO / "book" / "equations.md"


ENTRY = re.compile(r"^- \*\*(\(\d+\))\*\* (.*?)\. Implemented by (.*?); checked by (.*?); "
                   r"in (.*)\.$")


def _rows():
    """(equation, what, functions, tests, chapter) of each entry of the map."""
    return [list(m.groups()) for m in map(ENTRY.match, MAP.read_text().splitlines()) if m]


def _equations(cell):
    """The equation numbers of a row: ``(5)`` or a range ``(5–7)``."""
    lo, _, hi = cell.strip("()").partition("–")
    return range(int(lo), int(hi or lo) + 1)


def _names(cell):
    return re.findall(r"`([^`]+)`", cell)


def _defined(tree):
    """Module-level functions of a parsed test file, by name."""
    return {n.name: n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))}


def _referred(node):
    """The names a piece of code refers to: bare names, attributes and fixture arguments."""
    out = set()
    for n in ast.walk(node):
        if isinstance(n, ast.Name):
            out.add(n.id)
        elif isinstance(n, ast.Attribute):
            out.add(n.attr)
        elif isinstance(n, ast.arg):
            out.add(n.arg)
    return out


def _package_definitions(root=REPO / "jibcrane_core"):
    """Name -> [definitions] of the package's module-level functions and classes (methods
    included with their class): what a call into the package can run."""
    out = {}
    for path in sorted(Path(root).rglob("*.py")):
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
                out.setdefault(node.name, []).append(node)
    return out


PACKAGE = _package_definitions()


def reached_names(test_file, test_name, conftest=REPO / "tests" / "conftest.py",
                  package=None):
    """Every name the test ``test_name`` of ``test_file`` reaches: the names it refers to,
    following the helper functions and fixtures of its file and of ``conftest`` that it
    uses, and the functions and classes of the package it calls and those they call in turn
    (transitively, by name: a static over-approximation of what running it executes)."""
    own = _defined(ast.parse(Path(test_file).read_text()))
    helpers = {**(_defined(ast.parse(conftest.read_text())) if conftest.exists() else {}),
               **own}
    package = PACKAGE if package is None else package
    todo, seen, names = [test_name], set(), set()
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        nodes = [helpers[name]] if name in helpers else package.get(name, [])
        for node in nodes:
            found = _referred(node)
            names |= found
            todo.extend(found & (helpers.keys() | package.keys()))
    return names


def unexercised(row, tests_dir=REPO / "tests", package=None):
    """What of ``row`` its tests do not exercise: tests that refer to none of its functions,
    functions that none of its tests refers to."""
    label, _, functions, tests, _ = row
    wanted = {dotted.rpartition(".")[2] for dotted in _names(functions)}
    reached = {}
    for node in _names(tests):
        path, _, name = node.partition("::")
        reached[node] = reached_names(tests_dir / path, name, tests_dir / "conftest.py",
                                      package)
    out = [f"{label}: {node} refers to none of {sorted(wanted)}"
           for node, names in reached.items() if not names & wanted]
    everything = set().union(*reached.values()) if reached else set()
    out += [f"{label}: no test of the row refers to {name}" for name in sorted(wanted - everything)]
    return out


def test_every_equation_of_the_paper_has_a_row():
    covered = sorted(n for row in _rows() for n in _equations(row[0]))
    assert covered == list(range(1, 37)), f"missing or repeated: {covered}"


@pytest.mark.parametrize("row", _rows(), ids=lambda r: r[0])
def test_named_functions_tests_and_chapters_exist(row):
    _, _, functions, tests, chapters = row
    assert _names(functions), f"{row[0]}: no function named"
    for dotted in _names(functions):
        module, _, attr = f"jibcrane_core.mathematics.{dotted}".rpartition(".")
        obj = importlib.import_module(module)
        assert hasattr(obj, attr), f"{row[0]}: {dotted} does not exist"
    assert _names(tests), f"{row[0]}: no test named"
    for node in _names(tests):
        path, _, name = node.partition("::")
        tree = ast.parse((REPO / "tests" / path).read_text())
        defined = {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}
        assert name in defined, f"{row[0]}: {node} is not a test of {path}"
    for target in re.findall(r"\{doc\}`[^<`]*<([^>]+)>`", chapters):
        assert (MAP.parent / f"{target}.ipynb").resolve().exists(), f"{row[0]}: {target}"


@pytest.mark.parametrize("row", _rows(), ids=lambda r: r[0])
def test_named_tests_exercise_their_row(row):
    assert not (found := unexercised(row)), "\n".join(found)


def test_an_unexercised_row_is_reported(tmp_path):
    """A planted map row whose test calls another function, one that calls its own
    function only through a helper and a fixture (which counts), and one that reaches it
    through a function of the package that calls it (which counts too)."""
    (tmp_path / "conftest.py").write_text(
        "import pytest\n\n@pytest.fixture\ndef built():\n    return model.descriptor_matrices()\n")
    (tmp_path / "test_x.py").write_text(
        "def helper():\n    return model.plant_state_space()\n\n"
        "def test_other():\n    assert lyapunov.lyapunov_P()\n\n"
        "def test_through_helper(built):\n    assert helper() is not built\n")
    row = ["(2)", "x", "`model.descriptor_matrices`, `model.plant_state_space`",
           "`test_x.py::test_other`", ""]
    assert unexercised(row, tmp_path, {}) == [
        "(2): test_x.py::test_other refers to none of "
        "['descriptor_matrices', 'plant_state_space']",
        "(2): no test of the row refers to descriptor_matrices",
        "(2): no test of the row refers to plant_state_space"]
    row[3] = "`test_x.py::test_through_helper`"
    assert unexercised(row, tmp_path, {}) == []
    (tmp_path / "pkg.py").write_text(
        "def lyapunov_P():\n    return plant_state_space() + descriptor_matrices()\n")
    package = _package_definitions(tmp_path)
    row[3] = "`test_x.py::test_other`"
    assert unexercised(row, tmp_path, package) == []
    assert unexercised(row, tmp_path, {}) != []
