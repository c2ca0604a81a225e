"""The package's shape, read statically with ``ast`` (nothing of jibcrane_core is imported).

Rules (README "Layout"):

* every module lives in one of three layers, and imports point down only:
  ``mathematics`` < ``book`` < ``workflow`` (mathematics imports neither book nor workflow,
  book does not import workflow);
* no import cycle between modules of the package (imports inside functions count: a
  deferred import hides a cycle, it does not remove it);
* a private name (``_x``) is private to its module: no ``from .x import _y`` and no
  ``x._y`` on another module of the package;
* no module over ``MAX_LINES`` lines (a file a newcomer can read in one sitting);
* imports at module top, except the optional dependencies of ``LAZY_IMPORTS``;
* the README's "Layout" block lists exactly the modules of each layer, and the package
  docstring names the layers.

Every failure names ``file:line``. The last test plants each defect in a synthetic package
and checks that it is reported, so that no check passes because it looks at nothing.
"""

import ast
import re
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "jibcrane_core"
LAYERS = ("mathematics", "book", "workflow")  # bottom to top
MAX_LINES = 600

# Optional dependencies that may be imported inside the function that needs them, and why
# (import times measured on the 2-core machine, numpy and scipy already loaded).
LAZY_IMPORTS = {
    "cvxpy": "only the literal formulations (Theorem 2's vertex LMIs, the oracles) use it; "
             "its import takes seconds, which every papermill point would pay",
    "distributed": "only a run on a Dask cluster needs it (import about 1-4 s: Tornado, "
                   "dask, msgpack)",
    "dask": "as distributed: only cluster runs need it",
    "papermill": "only the sweeps execute notebooks (import about 1-4 s: nbclient, "
                 "jupyter_client, zmq)",
    "traitlets": "papermill's kernel-manager configuration, used only where papermill is",
    "nbformat": "reads executed notebooks, only where papermill is (import about 1 s)",
    "nbclient": "as papermill",
    "IPython": "the display hooks of a running kernel: needed only inside a notebook",
    "myst_nb": "glue() of the book's notebooks: needed only inside a notebook",
}


class Tree:
    """The modules of ``PACKAGE`` under ``root``, parsed, with their package imports."""

    def __init__(self, root):
        self.root = Path(root)
        self.modules = {}  # dotted name -> (path, ast tree, source lines)
        self.dynamic = []  # (module, call node) of imports whose name is computed
        for path in sorted((self.root / PACKAGE).rglob("*.py")):
            text = path.read_text(encoding="utf-8")
            self.modules[self.name(path)] = (path, ast.parse(text, filename=str(path)),
                                             text.splitlines())
        # Directories holding modules are packages too (the layers are namespace packages).
        self.packages = {PACKAGE} | {self.name(d / "__init__.py")
                                     for d in (self.root / PACKAGE).rglob("*")
                                     if d.is_dir() and any(d.glob("*.py"))}
        self.imports = {m: self._imports(m) for m in self.modules}
        self.edges = defaultdict(list)  # module -> [(imported package module, node)]
        for module, imports in self.imports.items():
            for node, base, name, _, _ in imports:
                if not self.inside(base):
                    continue
                target = f"{base}.{name}" if name and self.is_module(f"{base}.{name}") \
                    else base
                # a layer or subpackage imported whole (``from .. import book``,
                # ``import jibcrane_core.book``) is an edge to that package
                if self.is_module(target) and target != PACKAGE:
                    self.edges[module].append((target, node))

    def name(self, path):
        rel = path.relative_to(self.root).with_suffix("")
        return ".".join(rel.parts[:-1] if rel.name == "__init__" else rel.parts)

    def where(self, module, node):
        return f"{self.modules[module][0].relative_to(self.root)}:{node.lineno}"

    @staticmethod
    def inside(dotted):
        return dotted == PACKAGE or dotted.startswith(PACKAGE + ".")

    def is_module(self, dotted):
        return dotted in self.modules or dotted in self.packages

    def _base(self, module, node):
        """The absolute name an ``ImportFrom`` starts from (relative levels resolved)."""
        if not node.level:
            return node.module
        is_init = self.modules[module][0].name == "__init__.py"
        package = module if is_init else module.rpartition(".")[0]
        for _ in range(node.level - 1):
            package = package.rpartition(".")[0]
        return f"{package}.{node.module}" if node.module else package

    def _imports(self, module):
        """(node, module imported from, name or None, alias, enclosing def or None).

        ``importlib.import_module("x")`` and ``__import__("x")`` with a constant name count
        as ``import x`` (a relative name resolved against the module's package); with a
        name computed at run time they are recorded as :attr:`dynamic`, which the layer
        check reports, because no static reading can say where they point.
        """
        out = []

        def visit(node, scope):
            for child in ast.iter_child_nodes(node):
                if isinstance(child, ast.Call) and _is_import_call(child):
                    first = child.args[0] if child.args else None
                    if isinstance(first, ast.Constant) and isinstance(first.value, str):
                        out.append((child, self._absolute(module, first.value), None, None,
                                    scope))
                    else:
                        self.dynamic.append((module, child))
                if isinstance(child, ast.Import):
                    out.extend((child, a.name, None, a.asname, scope) for a in child.names)
                elif isinstance(child, ast.ImportFrom):
                    base = self._base(module, child)
                    out.extend((child, base, a.name, a.asname, scope) for a in child.names)
                defs = (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)
                visit(child, child if isinstance(child, defs) else scope)

        visit(self.modules[module][1], None)
        return out

    def _absolute(self, module, dotted):
        """``dotted`` as an absolute module name (``..book.x`` seen from ``module``)."""
        level = len(dotted) - len(dotted.lstrip("."))
        if not level:
            return dotted
        node = ast.ImportFrom(module=dotted[level:] or None, names=[], level=level)
        return self._base(module, node)


def _is_import_call(call):
    """``importlib.import_module(...)``, ``import_module(...)`` or ``__import__(...)``."""
    f = call.func
    name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", None)
    return name in ("import_module", "__import__")


def _layer(module):
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS else None


def _is_private(name):
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def stray_modules(tree):
    """Modules outside the three layers (the package's ``__init__`` excepted)."""
    return [f"{path.relative_to(tree.root)}:1: {name} is in none of the layers {LAYERS}"
            for name, (path, _, _) in tree.modules.items()
            if name != PACKAGE and _layer(name) is None]


def upward_imports(tree):
    """Imports of a higher layer's module."""
    rank = {layer: i for i, layer in enumerate(LAYERS)}
    out = []
    for module, targets in tree.edges.items():
        here = _layer(module)
        for target, node in targets:
            there = _layer(target)
            if here and there and rank[there] > rank[here]:
                out.append(f"{tree.where(module, node)}: {here} module {module} imports "
                           f"{target} ({there}); layers {' < '.join(LAYERS)}")
    for module, node in tree.dynamic:
        out.append(f"{tree.where(module, node)}: {module} imports a module whose name is "
                   "computed at run time; the layers cannot be checked (name it literally)")
    return out


def _components(nodes, edges):
    """Tarjan's strongly connected components of the directed graph ``edges``."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def connect(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w, _ in edges.get(v, ()):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.add(w)
                if w == v:
                    break
            out.append(component)

    for v in sorted(nodes):
        if v not in index:
            connect(v)
    return out


def import_cycles(tree):
    """One shortest cycle for each strongly connected group of modules, edge by edge."""
    out = []
    for component in _components(tree.modules, tree.edges):
        start = min(component)
        frontier, seen, cycle = [(start, [])], {start}, None
        while frontier and cycle is None:  # breadth first: a shortest cycle through start
            nxt = []
            for v, path in frontier:
                for w, node in tree.edges.get(v, ()):
                    if w == start:
                        cycle = path + [(v, w, node)]
                        break
                    if w in component and w not in seen:
                        seen.add(w)
                        nxt.append((w, path + [(v, w, node)]))
                if cycle:
                    break
            frontier = nxt
        if cycle:
            steps = "\n".join(f"    {tree.where(v, node)}: {v} imports {w}"
                              for v, w, node in cycle)
            out.append(f"import cycle among {sorted(component)}:\n{steps}")
    return out


def private_uses(tree):
    """``from .x import _y`` and ``x._y`` where x is another module of the package."""
    out = set()
    for module, imports in tree.imports.items():
        bound = {}  # local name -> package module it refers to
        for node, base, name, asname, _ in imports:
            if not tree.inside(base):
                continue
            if name is None:  # import jibcrane_core.a.b binds jibcrane_core; "as z" binds b
                bound[asname or PACKAGE] = base if asname else PACKAGE
            elif tree.is_module(f"{base}.{name}"):
                bound[asname or name] = f"{base}.{name}"
            elif _is_private(name) and base != module:
                out.add(f"{tree.where(module, node)}: {module} imports {name} from {base}")
        for node in ast.walk(tree.modules[module][1]):
            if not isinstance(node, ast.Attribute):
                continue
            chain, value = [node.attr], node.value
            while isinstance(value, ast.Attribute):
                chain.append(value.attr)
                value = value.value
            if not isinstance(value, ast.Name) or value.id not in bound:
                continue
            target = bound[value.id]
            for attr in reversed(chain):
                if tree.is_module(f"{target}.{attr}"):
                    target = f"{target}.{attr}"
                    continue
                if _is_private(attr) and target != module:
                    out.add(f"{tree.where(module, node)}: {module} uses {target}.{attr}")
                break
    return sorted(out)


def long_modules(tree):
    return [f"{path.relative_to(tree.root)}:{len(lines)}: {len(lines)} lines > {MAX_LINES}"
            for path, _, lines in tree.modules.values() if len(lines) > MAX_LINES]


def deferred_imports(tree):
    """Imports inside a function or class, other than those of ``LAZY_IMPORTS``."""
    out = set()
    for module, imports in tree.imports.items():
        for node, base, _, _, scope in imports:
            if scope is None or (not getattr(node, "level", 0)
                                 and base.split(".")[0] in LAZY_IMPORTS):
                continue
            what = "." * node.level + (node.module or "") \
                if isinstance(node, ast.ImportFrom) else base
            out.add(f"{tree.where(module, node)}: import of {what} inside {scope.name}")
    return sorted(out, key=lambda s: (s.split(":")[0], int(s.split(":")[1])))


def readme_layers(readme_text):
    """{folder: entries} of the README's Layout block: lines ``  <folder>/   a, b, c,`` (a
    layer, or a subpackage of one such as ``mathematics/simulate``) and their continuation
    lines (indented by more than 4 spaces)."""
    section = re.search(r"^## Layout\n(.*?)(?=^## |\Z)", readme_text, flags=re.S | re.M)
    block = section and re.search(r"```\n(.*?)```", section.group(1), flags=re.S)
    if not block:
        return None
    listed, current = {}, None
    for line in block.group(1).splitlines():
        head = re.match(r"^  ([\w/]+)/\s+(.*)$", line)
        if head and head.group(1).split("/")[0] in LAYERS:
            current, rest = head.group(1), head.group(2)
            listed[current] = set()
        elif current and re.match(r"^\s{5,}\S", line):
            rest = line
        else:
            current = None
            continue
        listed[current] |= {w.strip() for w in rest.split(",") if w.strip()}
    return listed


def layer_entries(tree):
    """{folder: module stems, and ``name/`` for each subpackage} for each layer and each
    subpackage in a layer (folders relative to the package)."""
    out = {}
    for layer in LAYERS:
        top = tree.root / PACKAGE / layer
        folders = [top] + sorted(d for d in top.rglob("*") if d.is_dir()) if top.is_dir() else []
        for folder in folders:
            if not any(folder.rglob("*.py")):
                continue
            out[folder.relative_to(tree.root / PACKAGE).as_posix()] = \
                {p.stem for p in folder.glob("*.py") if p.stem != "__init__"} | \
                {f"{d.name}/" for d in folder.iterdir() if d.is_dir() and any(d.rglob("*.py"))}
    return out


def stale_layout(tree, readme_text):
    listed = readme_layers(readme_text)
    if listed is None:
        return ["README.md: no '## Layout' section with a code block"]
    out = []
    actual = layer_entries(tree)
    for folder, entries in actual.items():
        got = listed.get(folder)
        if got is None:
            out.append(f"README.md: the Layout block has no '  {folder}/' line")
            continue
        if entries - got:
            out.append(f"README.md: the Layout block's {folder}/ misses {sorted(entries - got)}")
        if got - entries:
            out.append(f"README.md: the Layout block's {folder}/ lists {sorted(got - entries)}, "
                       f"which {PACKAGE}/{folder}/ does not have")
    for folder in sorted(set(listed) - set(actual)):
        out.append(f"README.md: the Layout block lists {folder}/, which {PACKAGE}/ does not have")
    return out


TREE = Tree(ROOT)


def test_every_module_lives_in_a_layer():
    assert not (found := stray_modules(TREE)), "\n".join(found)


def test_imports_point_down_only():
    assert not (found := upward_imports(TREE)), "\n".join(found)


def test_no_import_cycle():
    assert not (found := import_cycles(TREE)), "\n".join(found)


def test_no_private_name_of_another_module():
    assert not (found := private_uses(TREE)), "\n".join(found)


def test_no_module_over_the_line_limit():
    assert not (found := long_modules(TREE)), "\n".join(found)


def test_imports_at_module_top_except_optional_dependencies():
    assert not (found := deferred_imports(TREE)), "\n".join(found)


def test_readme_layout_lists_exactly_the_modules_of_each_layer():
    found = stale_layout(TREE, (ROOT / "README.md").read_text(encoding="utf-8"))
    assert not found, "\n".join(found)


def test_package_docstring_names_the_layers():
    doc = ast.get_docstring(TREE.modules[PACKAGE][1]) or ""
    missing = [layer for layer in LAYERS if f"{PACKAGE}.{layer}" not in doc]
    assert not missing, f"{PACKAGE}/__init__.py:1: its docstring does not name {missing}"


# ----------------------------------------------------------- the checks check something

PLANTED = {
    "__init__.py": "",
    "stray.py": "",
    "mathematics/a.py": "from . import b\n",
    "mathematics/up.py": "from ..book import e\n",
    # the layer imported whole, through the package, and by importlib (constant and computed)
    "mathematics/whole.py": ("from .. import book\nimport jibcrane_core.workflow\n"
                             "import importlib\n\n"
                             "e = importlib.import_module('..book.e', __package__)\n"
                             "d = __import__('jibcrane_core.workflow.d')\n"
                             "f = importlib.import_module(name)\n"),
    "book/e.py": "",
    "mathematics/b.py": ("import numpy as np\n\n\ndef f():\n    from . import a\n"
                         "    import cvxpy\n    return a._hidden, cvxpy, np\n"),
    "book/c.py": "from ..mathematics.b import _secret\n" + "x = 1\n" * MAX_LINES,
    "workflow/d.py": ("import jibcrane_core.mathematics.a as a\nimport jibcrane_core\n\n\n"
                      "def g():\n    import yaml\n    return a._p, jibcrane_core.book.c._q\n"),
}
CLEAN = {
    "__init__.py": "",
    "mathematics/a.py": "import numpy as np\n_private = 1\nvalue = _private\n",
    "mathematics/sub/e.py": "from .. import a\n\nx = a.value\n",
    "book/c.py": "from ..mathematics import a\nfrom ..mathematics.a import np\n",
    "workflow/d.py": ("from ..book import c\n\n\ndef g():\n    import papermill\n"
                      "    return c, papermill\n"),
}
README = ("## Layout\n\n```\njibcrane_core/\n  mathematics/   a,\n                 sub/\n"
          "  mathematics/sub/   e\n  book/          c\nnotebooks/     x\n```\n\n## Next\n")


def _plant(root, files):
    for rel, text in files.items():
        (root / PACKAGE / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / PACKAGE / rel).write_text(text)
    return Tree(root)


def test_each_check_catches_a_planted_defect(tmp_path):
    bad = _plant(tmp_path / "bad", PLANTED)
    assert stray_modules(bad) == [
        f"jibcrane_core/stray.py:1: jibcrane_core.stray is in none of the layers {LAYERS}"]
    layers = "layers mathematics < book < workflow"
    whole = "jibcrane_core/mathematics/whole.py"
    assert sorted(upward_imports(bad)) == sorted([
        "jibcrane_core/mathematics/up.py:1: mathematics module jibcrane_core.mathematics.up "
        f"imports jibcrane_core.book.e (book); {layers}",
        f"{whole}:1: mathematics module jibcrane_core.mathematics.whole imports "
        f"jibcrane_core.book (book); {layers}",
        f"{whole}:2: mathematics module jibcrane_core.mathematics.whole imports "
        f"jibcrane_core.workflow (workflow); {layers}",
        f"{whole}:5: mathematics module jibcrane_core.mathematics.whole imports "
        f"jibcrane_core.book.e (book); {layers}",
        f"{whole}:6: mathematics module jibcrane_core.mathematics.whole imports "
        f"jibcrane_core.workflow.d (workflow); {layers}",
        f"{whole}:7: jibcrane_core.mathematics.whole imports a module whose name is computed "
        "at run time; the layers cannot be checked (name it literally)"])
    assert import_cycles(bad) == [
        "import cycle among ['jibcrane_core.mathematics.a', 'jibcrane_core.mathematics.b']:\n"
        "    jibcrane_core/mathematics/a.py:1: jibcrane_core.mathematics.a imports "
        "jibcrane_core.mathematics.b\n"
        "    jibcrane_core/mathematics/b.py:5: jibcrane_core.mathematics.b imports "
        "jibcrane_core.mathematics.a"]
    assert private_uses(bad) == [
        "jibcrane_core/book/c.py:1: jibcrane_core.book.c imports _secret from "
        "jibcrane_core.mathematics.b",
        "jibcrane_core/mathematics/b.py:7: jibcrane_core.mathematics.b uses "
        "jibcrane_core.mathematics.a._hidden",
        "jibcrane_core/workflow/d.py:7: jibcrane_core.workflow.d uses "
        "jibcrane_core.book.c._q",
        "jibcrane_core/workflow/d.py:7: jibcrane_core.workflow.d uses "
        "jibcrane_core.mathematics.a._p"]
    assert long_modules(bad) == [f"jibcrane_core/book/c.py:{MAX_LINES + 1}: "
                                 f"{MAX_LINES + 1} lines > {MAX_LINES}"]
    assert deferred_imports(bad) == ["jibcrane_core/mathematics/b.py:5: import of . inside f",
                                     "jibcrane_core/workflow/d.py:6: import of yaml inside g"]
    assert stale_layout(bad, README) == [
        "README.md: the Layout block's mathematics/ misses ['b', 'up', 'whole']",
        "README.md: the Layout block's mathematics/ lists ['sub/'], which "
        "jibcrane_core/mathematics/ does not have",
        "README.md: the Layout block's book/ misses ['e']",
        "README.md: the Layout block has no '  workflow/' line",
        "README.md: the Layout block lists mathematics/sub/, which jibcrane_core/ does not have"]


def test_a_clean_package_passes_every_check(tmp_path):
    good = _plant(tmp_path / "good", CLEAN)
    for check in (stray_modules, upward_imports, import_cycles, private_uses, long_modules,
                  deferred_imports):
        assert check(good) == [], check.__name__
    assert readme_layers(README) == {"mathematics": {"a", "sub/"}, "mathematics/sub": {"e"},
                                     "book": {"c"}}
    assert stale_layout(good, README) == [
        "README.md: the Layout block has no '  workflow/' line"]
