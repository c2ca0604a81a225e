"""Sweep specs: the YAML that names a notebook and its points, checked before anything runs.

A spec names a notebook and the parameter sets to run it with (see
:mod:`jibcrane_core.workflow.sweep` for the format and how points run). Loading one checks
the notebook exists and that every parameter name is one of its ``parameters`` cell
(:func:`jibcrane_core.book.parameters.check_parameter_names`), and gives every point its key:
a hash of the notebook's code and the point's canonical parameters.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from ..book.parameters import assigned_names, check_parameter_names

__all__ = ["SweepSpecError", "SweepSpec", "SweepPoint", "REPO_ROOT", "NOTEBOOKS_DIR", "KERNEL_NAME",
           "resolve_notebook", "load_spec", "notebook_parameter_names", "notebook_code_hash",
           "canonical_json", "point_key"]

REPO_ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS_DIR = REPO_ROOT / "notebooks"
KERNEL_NAME = "python3"
RESERVED_PARAMETERS = ("results_path",)
SPEC_KEYS = {"name", "notebook", "description", "fixed", "grid", "points", "timeout_s"}

class SweepSpecError(ValueError):
    """A sweep spec that cannot run: malformed, unknown notebook or unknown parameter name."""


@dataclass(frozen=True)
class SweepPoint:
    """One parameter set of a sweep, with its key (run-folder name)."""

    key: str
    parameters: dict


@dataclass
class SweepSpec:
    """A validated sweep: notebook, its accepted parameter names and the points to run."""

    name: str
    notebook: Path
    notebook_source: str
    notebook_hash: str
    accepted_parameters: tuple
    points: list
    timeout_s: float = 600.0
    description: str = ""
    spec_path: Path | None = None

    @property
    def notebook_label(self):
        """The notebook's path relative to the repository when inside it."""
        try:
            return str(self.notebook.relative_to(REPO_ROOT))
        except ValueError:
            return str(self.notebook)


def resolve_notebook(name, spec_dir=None):
    """Path of the notebook ``name``: absolute, or relative to the repo, notebooks/ or the spec."""
    if not isinstance(name, str) or not name.strip():
        raise SweepSpecError(f"notebook must be a non-empty path string, got {name!r}")
    candidates = [Path(name)] if Path(name).is_absolute() else [
        REPO_ROOT / name, NOTEBOOKS_DIR / name] + ([Path(spec_dir) / name] if spec_dir else [])
    if any(c in name for c in "*?["):  # a pattern such as "05_*.ipynb" must match one file
        found = sorted({m.resolve() for c in candidates for m in c.parent.glob(c.name)
                        if m.is_file() and m.suffix == ".ipynb"})
        if len(found) == 1:
            return found[0]
        if len(found) > 1:
            raise SweepSpecError(f"notebook pattern {name!r} matches several notebooks: "
                                 + ", ".join(str(f) for f in found))
    for path in candidates:
        if path.is_file() and path.suffix == ".ipynb":
            return path.resolve()
    raise SweepSpecError(
        f"notebook {name!r} not found (looked for " + ", ".join(str(c) for c in candidates) + ")")


def _read_notebook(path):
    try:
        with open(path) as fh:
            return fh.read()
    except OSError as exc:
        raise SweepSpecError(f"notebook {str(path)!r} cannot be read: {exc}") from None


def notebook_parameter_names(notebook_source):
    """Names assigned in the notebook's single ``parameters``-tagged cell (parsed with ``ast``).

    Raises
    ------
    SweepSpecError
        If the notebook has no or several ``parameters`` cells, or the cell does not parse.
    """
    nb = json.loads(notebook_source)
    cells = [c for c in nb.get("cells", []) if c.get("cell_type") == "code"
             and "parameters" in c.get("metadata", {}).get("tags", [])]
    if len(cells) != 1:
        raise SweepSpecError(f"the notebook must have exactly one code cell tagged 'parameters', "
                             f"found {len(cells)}")
    source = cells[0]["source"]
    source = "".join(source) if isinstance(source, list) else source
    try:
        return assigned_names(source)
    except SyntaxError as exc:
        raise SweepSpecError(f"the notebook's parameters cell does not parse: {exc}") from None


def notebook_code_hash(notebook_source):
    """SHA-256 of the notebook's code cells (sources and order) and kernel.

    Stored outputs and markdown do not enter: re-executing a notebook in place or editing its
    prose keeps the points of a sweep valid; changing any code makes them new points.
    """
    nb = json.loads(notebook_source)
    digest = hashlib.sha256(KERNEL_NAME.encode())
    for cell in nb.get("cells", []):
        if cell.get("cell_type") == "code":
            source = cell["source"]
            source = "".join(source) if isinstance(source, list) else source
            digest.update(b"\x00cell\x00" + source.encode())
    return digest.hexdigest()


def _canonical(value):
    # Integers and floats of equal value hash alike (1 and 1.0 are the same R).
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, float, np.integer, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else repr(value)
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_canonical(v) for v in value]
    return repr(value)


def canonical_json(parameters):
    """Canonical JSON of a parameter set (sorted keys, numbers as floats)."""
    return json.dumps(_canonical(parameters), sort_keys=True, separators=(",", ":"))


def point_key(notebook_hash, parameters):
    """Run-folder key of a point: hash of the notebook code hash and the parameters' JSON."""
    digest = hashlib.sha256((notebook_hash + "\x00" + canonical_json(parameters)).encode())
    return digest.hexdigest()[:16]


def _check_mapping(name, value):
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise SweepSpecError(f"{name} must be a mapping of parameter name to value, got "
                             f"{type(value).__name__}")
    return dict(value)


def load_spec(spec, *, spec_path=None):
    """Read and validate a sweep spec (a YAML path or an already parsed mapping).

    Every parameter name used anywhere in the spec must be assigned in the notebook's
    ``parameters`` cell, and ``results_path`` is reserved (the sweep sets it per point).

    Returns
    -------
    SweepSpec

    Raises
    ------
    SweepSpecError
        Malformed spec, unknown notebook, unknown parameter name, no points.
    """
    if not isinstance(spec, dict):
        spec_path = Path(spec)
        spec = _read_spec(spec_path)
    spec_dir = None if spec_path is None else Path(spec_path).resolve().parent
    unknown_keys = set(spec) - SPEC_KEYS
    if unknown_keys:
        raise SweepSpecError(f"sweep spec has unknown keys {sorted(unknown_keys)}; "
                             f"allowed: {sorted(SPEC_KEYS)}")
    name = spec.get("name") or (Path(spec_path).stem if spec_path is not None else None)
    if not isinstance(name, str) or not name or any(c in name for c in "/\\ ") or name in (".", ".."):
        raise SweepSpecError(f"name must be a non-empty folder name without '/', '\\' or "
                             f"spaces, got {name!r}")
    if "notebook" not in spec:
        raise SweepSpecError("sweep spec must name a notebook")
    notebook = resolve_notebook(spec["notebook"], spec_dir)
    source = _read_notebook(notebook)
    try:
        accepted = notebook_parameter_names(source)
    except json.JSONDecodeError as exc:
        raise SweepSpecError(f"notebook {str(notebook)!r} is not valid JSON: {exc}") from None
    nb_hash = notebook_code_hash(source)
    fixed, sets = _point_sets(spec)
    _check_used_names(set(fixed) | {n for s in sets for n in s}, accepted, notebook)
    timeout = spec.get("timeout_s", 600.0)
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or timeout <= 0:
        raise SweepSpecError(f"timeout_s must be a number > 0, got {timeout!r}")
    seen = {}
    for s in sets:
        merged = {**fixed, **s}
        key = point_key(nb_hash, merged)
        seen.setdefault(key, SweepPoint(key, merged))  # duplicates run once
    return SweepSpec(name=name, notebook=notebook, notebook_source=source,
                     notebook_hash=nb_hash, accepted_parameters=accepted,
                     points=list(seen.values()), timeout_s=float(timeout),
                     description=str(spec.get("description", "")),
                     spec_path=Path(spec_path).resolve() if spec_path is not None else None)


def _read_spec(spec_path):
    """The mapping of the YAML file ``spec_path`` (a :class:`SweepSpecError` if it is not one)."""
    if not spec_path.is_file():
        raise SweepSpecError(f"sweep spec {str(spec_path)!r} not found")
    try:
        with open(spec_path) as fh:
            spec = yaml.safe_load(fh)
    except yaml.YAMLError as exc:
        raise SweepSpecError(f"sweep spec {str(spec_path)!r} is not valid YAML: {exc}") from None
    if not isinstance(spec, dict):
        raise SweepSpecError(f"sweep spec {str(spec_path)!r} must be a YAML mapping")
    return spec


def _point_sets(spec):
    """``(fixed, sets)`` of a spec: its fixed values and its points, the grid's combinations
    (in order) first, then the listed ``points``; at least one."""
    fixed = _check_mapping("fixed", spec.get("fixed"))
    grid = _check_mapping("grid", spec.get("grid"))
    for gname, values in grid.items():
        if not isinstance(values, list) or not values:
            raise SweepSpecError(f"grid.{gname} must be a non-empty list of values, got {values!r}")
    points = spec.get("points") or []
    if not isinstance(points, list) or not all(isinstance(p, dict) for p in points):
        raise SweepSpecError("points must be a list of mappings (parameter name -> value)")
    sets = []
    if grid:
        names = list(grid)
        sets += [dict(zip(names, combo)) for combo in itertools.product(*(grid[n] for n in names))]
    sets += [dict(p) for p in points]
    if not sets:
        raise SweepSpecError("sweep spec gives no points: add a grid or points")
    return fixed, sets


def _check_used_names(used, accepted, notebook):
    """Every parameter name ``used`` by the spec is one of the notebook's, and none is reserved."""
    reserved = sorted(used & set(RESERVED_PARAMETERS))
    if reserved:
        raise SweepSpecError(f"parameter(s) {reserved} are set by the sweep itself (each point "
                             f"writes into its run folder); remove them from the spec")
    try:
        check_parameter_names(sorted(used), accepted, where=notebook.name)
    except ValueError as exc:
        raise SweepSpecError(str(exc)) from None
