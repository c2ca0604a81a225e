"""Writing a notebook's key results as JSON (the ``results_path`` parameter)."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import secrets
from pathlib import Path

import numpy as np

__all__ = ["results_with_parameters", "to_jsonable", "write_results", "write_text_atomic",
           "check_writable", "read_results"]


def to_jsonable(obj):
    """Convert numpy arrays/scalars, dataclasses, tuples and paths to JSON-ready values.

    Non-finite floats become ``None`` (JSON has no NaN) so a reader never meets a
    non-standard token.
    """
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return to_jsonable(dataclasses.asdict(obj))
    if hasattr(obj, "as_dict") and callable(obj.as_dict):
        return to_jsonable(obj.as_dict())
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        value = float(obj)
        return value if math.isfinite(value) else None
    if isinstance(obj, complex) or isinstance(obj, np.complexfloating):
        return {"re": to_jsonable(obj.real), "im": to_jsonable(obj.imag)}
    if isinstance(obj, Path):
        return str(obj)
    return obj


def _new_file(folder, prefix):
    """Create an empty file in ``folder`` named ``prefix.<random>.tmp``; return its fd, path.

    Created as ``open(path, "w")`` creates a new file (mode ``0o666`` less the umask: 0644
    under umask 022), unlike :func:`tempfile.mkstemp`'s 0600, because it becomes the result.
    """
    while True:
        path = Path(folder) / f"{prefix}.{secrets.token_hex(6)}.tmp"
        try:
            return os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666), path
        except FileExistsError:
            continue


def _missing_folders(folder):
    """The folders from the nearest existing ancestor down to ``folder``, top first."""
    missing = []
    folder = Path(folder).absolute()
    while not folder.exists() and folder != folder.parent:
        missing.append(folder)
        folder = folder.parent
    return missing[::-1]


def write_text_atomic(path, text):
    """Write ``text`` to ``path`` atomically (new file in its folder + rename); return the path.

    Missing parent folders are created. The file gets the mode a plain ``open(path, "w")``
    gives a new file (0644 under umask 022). Atomic so that a sweep never reads a
    half-written file.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = _new_file(path.parent, path.name)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        if tmp.exists():
            tmp.unlink()
        raise
    return path


def check_writable(path):
    """Check that :func:`write_text_atomic` can write ``path``: by doing what it would do.

    Creates the missing parent folders and a file next to ``path``, then removes both, so
    that nothing is left behind; raises the ``OSError`` the write would meet (a folder that
    cannot be created or a folder where no file can be created, such as ``/proc``).
    """
    created = []
    try:
        for folder in _missing_folders(Path(path).parent):
            folder.mkdir()
            created.append(folder)
        fd, probe = _new_file(Path(path).parent, Path(path).name)
        os.close(fd)
        probe.unlink()
    finally:
        for folder in reversed(created):
            folder.rmdir()


def write_results(path, results):
    """Write ``results`` as JSON to ``path`` atomically (:func:`write_text_atomic`); return it.

    Parent folders are created; the file gets a plain new file's mode (0644 under umask 022).
    """
    payload = json.dumps(to_jsonable(results), indent=2, sort_keys=True, allow_nan=False)
    return write_text_atomic(path, payload + "\n")


def read_results(path):
    """Read a results JSON written by :func:`write_results`."""
    with open(path) as fh:
        return json.load(fh)


def results_with_parameters(path, parameters, keys):
    """The results JSON at ``path`` if it was written with the same ``parameters`` on ``keys``
    (numbers compared with ``numpy.allclose``), else ``None`` (also when it is missing or
    unreadable): what another chapter may be compared with."""
    try:
        results = read_results(path)
        other = results["parameters"]
    except (OSError, ValueError, KeyError):
        return None
    for k in keys:
        mine, theirs = parameters[k], other.get(k)
        try:
            same = bool(np.allclose(theirs, mine))
        except (TypeError, ValueError):  # names, None, lists of another length
            same = theirs == mine
        if not same:
            return None
    return results
