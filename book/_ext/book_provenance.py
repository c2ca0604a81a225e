"""The book's version, build date and source archive, computed when the book is built.

A reader who has only the HTML can cite it and re-run it:

* every page's footer names the version (``git describe --always --dirty``), the commit and
  the build date (UTC; ``SOURCE_DATE_EPOCH`` when set) and links to the source archive;
* ``{book-version}``, ``{book-commit}`` and ``{book-date}`` (roles; their text is ignored) put
  the version, the commit and the build date in a page's text, ``{book-archive}`text``` links the archive, and the ``book-bibtex`` directive writes a
  BibTeX entry for the book with that version;
* at the end of an HTML build ``SOURCE_ARCHIVE`` (``jibcrane-book-source.tar.gz``) is written
  into the output folder: every file of the working tree as built (tracked files and untracked
  ones that ``.gitignore`` does not exclude, with their uncommitted changes), under the folder
  ``jibcrane-book-<version>/``, plus ``BOOK_VERSION.json`` with the version, commit and date.

Built from such an archive (no ``.git``), the version and commit are read from its
``BOOK_VERSION.json`` and the archive is made of the same folders walked on disk.
"""

from __future__ import annotations

import datetime as _dt
import io
import json
import os
import posixpath
import subprocess
import tarfile
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import Directive

SOURCE_ARCHIVE = "jibcrane-book-source.tar.gz"
VERSION_FILE = "BOOK_VERSION.json"
# Not part of the source when the tree is walked without git (mirrors .gitignore).
WALK_EXCLUDED = {".git", ".venv", "_build", "__pycache__", ".pytest_cache", ".ipynb_checkpoints",
                 "runs", "results"}
BIBTEX_KEY = "jibcrane_book"


def _git(root, *args):
    """Output of ``git args`` in ``root`` (stripped), or None outside a git work tree."""
    try:
        out = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, check=True)
    except (OSError, subprocess.CalledProcessError):
        return None
    return out.stdout.strip()


def build_date(environ=os.environ):
    """The build time (UTC): ``SOURCE_DATE_EPOCH`` when set (reproducible builds), else now."""
    epoch = environ.get("SOURCE_DATE_EPOCH")
    if epoch:
        return _dt.datetime.fromtimestamp(int(epoch), _dt.timezone.utc)
    return _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0)


def provenance(root, environ=os.environ):
    """Version, commit, dirty flag and build date of the tree at ``root``.

    From git when ``root`` is in a work tree, else from ``BOOK_VERSION.json`` of an unpacked
    source archive; ``"unknown"`` when neither is there.
    """
    date = build_date(environ)
    version = _git(root, "describe", "--always", "--dirty")
    if version is not None:
        commit = _git(root, "rev-parse", "HEAD")
        dirty = version.endswith("-dirty")
        source = "git"
    else:
        path = Path(root) / VERSION_FILE
        recorded = json.loads(path.read_text()) if path.is_file() else {}
        version = recorded.get("version", "unknown")
        commit = recorded.get("commit", "unknown")
        dirty = bool(recorded.get("dirty", False))
        source = VERSION_FILE if recorded else "none"
    return {"version": version, "commit": commit, "dirty": dirty, "source": source,
            "date": date.strftime("%Y-%m-%d"), "datetime": date.strftime("%Y-%m-%d %H:%M UTC")}


def source_files(root):
    """The files of the working tree at ``root`` (posix paths, sorted), as git sees them.

    Tracked files that exist on disk plus untracked files not ignored by ``.gitignore``; outside
    git, every file below ``root`` except the folders of ``WALK_EXCLUDED``.
    """
    root = Path(root)
    listed = _git(root, "ls-files", "-z", "--cached", "--others", "--exclude-standard")
    if listed is not None:
        names = {n for n in listed.split("\0") if n}
    else:
        names = set()
        for folder, dirs, files in os.walk(root):
            dirs[:] = [d for d in dirs if d not in WALK_EXCLUDED]
            rel = Path(folder).relative_to(root)
            names |= {(rel / f).as_posix() for f in files}
    names.discard(VERSION_FILE)
    return sorted(n for n in names if (root / n).is_file())


def write_source_archive(root, out, info):
    """Write the source of ``root`` to the gzipped tar ``out``; return the archived names.

    Members live under ``jibcrane-book-<version>/``; ``BOOK_VERSION.json`` (``info`` without
    the build time) is added, so a book built from the archive still knows its version.
    """
    root, out = Path(root), Path(out)
    prefix = f"jibcrane-book-{info['version']}"
    names = source_files(root)
    mtime = int(_dt.datetime.strptime(info["date"], "%Y-%m-%d")
                .replace(tzinfo=_dt.timezone.utc).timestamp())
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    with tarfile.open(tmp, "w:gz") as tar:
        for name in names:
            tar.add(root / name, arcname=f"{prefix}/{name}", recursive=False)
        data = json.dumps({k: info[k] for k in ("version", "commit", "dirty", "date")},
                          indent=1).encode() + b"\n"
        member = tarfile.TarInfo(f"{prefix}/{VERSION_FILE}")
        member.size, member.mtime, member.mode = len(data), mtime, 0o644
        tar.addfile(member, io.BytesIO(data))
    tmp.replace(out)
    return names + [VERSION_FILE]


def bibtex_entry(info, title, author):
    """A BibTeX ``@misc`` entry for the book at the version of ``info``."""
    return (f"@misc{{{BIBTEX_KEY},\n"
            f"  title   = {{{{{title}}}}},\n"
            f"  author  = {{{{{author}}}}},\n"
            f"  year    = {{{info['date'][:4]}}},\n"
            f"  version = {{{info['version']}}},\n"
            f"  howpublished = {{Jupyter Book (HTML) with its source archive\n"
            f"             {SOURCE_ARCHIVE}}},\n"
            f"  note    = {{Version {info['version']} (commit\n"
            f"             {info['commit']}), built {info['date']};\n"
            f"             source: {SOURCE_ARCHIVE}, shipped with the HTML}}\n"
            f"}}")


def _archive_uri(docname):
    """The archive's address relative to the HTML page of ``docname``."""
    return posixpath.relpath(SOURCE_ARCHIVE, posixpath.dirname(docname) or ".")


def _used(inliner_or_state):
    env = inliner_or_state.document.settings.env
    env.book_provenance_docs = getattr(env, "book_provenance_docs", set()) | {env.docname}
    return env


def version_role(name, rawtext, text, lineno, inliner, options=None, content=None):
    env = _used(inliner)
    return [nodes.literal(rawtext, env.config.book_provenance["version"])], []


def commit_role(name, rawtext, text, lineno, inliner, options=None, content=None):
    env = _used(inliner)
    return [nodes.literal(rawtext, env.config.book_provenance["commit"])], []


def date_role(name, rawtext, text, lineno, inliner, options=None, content=None):
    env = _used(inliner)
    return [nodes.Text(env.config.book_provenance["date"])], []


def archive_role(name, rawtext, text, lineno, inliner, options=None, content=None):
    env = _used(inliner)
    label = text or SOURCE_ARCHIVE
    return [nodes.reference(rawtext, label, refuri=_archive_uri(env.docname))], []


class BibtexDirective(Directive):
    """``book-bibtex``: the book's BibTeX entry at the version being built, as a code block."""

    has_content = False

    def run(self):
        env = _used(self.state)
        cfg = env.config
        text = bibtex_entry(cfg.book_provenance, cfg.html_title or cfg.project, cfg.author)
        block = nodes.literal_block(text, text)
        block["language"] = "bibtex"
        return [block]


def _config_inited(app, config):
    info = provenance(app.srcdir)
    config.book_provenance = info
    options = dict(config.html_theme_options or {})
    # Also in the configuration, so a new version rewrites every page of an incremental build.
    options["extra_footer"] = _footer(info, SOURCE_ARCHIVE)
    config.html_theme_options = options


def _footer(info, archive_uri):
    dirty = " (with uncommitted changes)" if info["dirty"] else ""
    return (f'<p class="book-provenance">Version <code>{info["version"]}</code>{dirty}, '
            f'commit <code>{info["commit"]}</code>, built {info["datetime"]}. '
            f'<a href="{archive_uri}">Source of this build</a> '
            f'(<code>{SOURCE_ARCHIVE}</code>): unpack, then <code>make book</code>.</p>')


def _page_context(app, pagename, templatename, context, doctree):
    context["theme_extra_footer"] = _footer(app.config.book_provenance, _archive_uri(pagename))


def _env_outdated(app, env, added, changed, removed):
    """Pages that show the version are re-read when it changes."""
    info = app.config.book_provenance
    if getattr(env, "book_provenance_seen", None) == info:
        return []
    env.book_provenance_seen = info
    return sorted(getattr(env, "book_provenance_docs", set()) - set(removed))


def _build_finished(app, exception):
    if exception is None and app.builder.format == "html":
        write_source_archive(app.srcdir, Path(app.outdir) / SOURCE_ARCHIVE,
                             app.config.book_provenance)


def setup(app):
    # Set at config-inited; "" so that a new build date does not re-read every page (the pages
    # that show it are re-read by _env_outdated, and the footer is in html_theme_options).
    app.add_config_value("book_provenance", {}, "")
    app.connect("config-inited", _config_inited)
    app.connect("html-page-context", _page_context)
    app.connect("env-get-outdated", _env_outdated)
    app.connect("build-finished", _build_finished)
    app.add_role("book-version", version_role)
    app.add_role("book-commit", commit_role)
    app.add_role("book-date", date_role)
    app.add_role("book-archive", archive_role)
    app.add_directive("book-bibtex", BibtexDirective)
    return {"version": "1", "parallel_read_safe": False, "parallel_write_safe": True}
