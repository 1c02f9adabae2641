"""
The documentation cites what exists: file paths, links, Python names and section numbers.

Other pages, the code and the tests move while the docs stay put; these checks fail on a
citation that no longer resolves, so that a move updates the pages that cite it. Read from
``docs/*.md`` and ``README.md``:

- every repository path (``scmdao/...``, ``docs/...``, ``cases/...``, ``benchmarks/...``,
  ``scripts/...``, ``tests/...``, ``n2_diagrams/...``, ``.ci/...``), every backticked module path
  relative to ``scmdao/`` (``trim/solve.py``) or bare file name (``fins.py``); a removed file is
  cited with a ``git show REV:path`` of a revision that holds it, on the same page;
- every relative Markdown link;
- every backticked dotted name under ``scmdao`` (``scmdao.trim.solve.trim``);
- every section cited by number or title (``model.md 12.4``, ``docs/model.md, "Determinism"``,
  ``section 2.4`` within a page), which must be a heading of that page, and not one whose body
  only says where it moved.

Placeholders (``cases/NAME.toml``, ``n2_diagrams/<case>.html``), globs that match nothing yet
(none today) and files the docs create (`CREATED`) are not files of the repository.
"""

import importlib
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = sorted((ROOT / 'docs').glob('*.md')) + [ROOT / 'README.md']

#: Paths a page tells the reader to create, with the page that does.
CREATED = {'cases/a1_slow.toml': 'docs/tutorial.md, exercise 1 (cp cases/a1_reduced.toml ...)'}

_ROOTS = r'(?:scmdao|docs|cases|benchmarks|scripts|tests|n2_diagrams|\.ci)'
_PATH = re.compile(r'(?<![\w./~$-])(' + _ROOTS + r'/[\w./*<>-]*[\w*>])')
_SPAN = re.compile(r'`([^`\n]+)`')
_GIT_SHOW = re.compile(r'^git show ([0-9a-f]{7,40}):(\S+)$')
_PLACEHOLDER = re.compile(r'<|\b(?:NAME|DIR|CASE|NxM|REV)\b')
_LINK = re.compile(r'\]\(([^)\s]+)\)')
_DOTTED = re.compile(r'^scmdao(?:\.\w+)+$')


def _rel(path):
    return path.relative_to(ROOT).as_posix()


def _exists(path):
    if '*' in path:
        return any(ROOT.glob(path))
    return (ROOT / path).exists()


def _packages():
    return sorted(p.name for p in (ROOT / 'scmdao').iterdir() if (p / '__init__.py').is_file())


def _cited_paths(text):
    """Every path a page cites: (path as cited, path from the repository root)."""
    out = set()
    spans = _SPAN.findall(text)
    git_spans = {s for s in spans if _GIT_SHOW.match(s.strip())}
    plain = text
    for s in git_spans:
        plain = plain.replace(f'`{s}`', '')
    for m in _PATH.finditer(plain):
        p = m.group(1).rstrip('.')
        if not _PLACEHOLDER.search(p):
            out.add((p, p))
    module = re.compile(r'^(?:' + '|'.join(_packages()) + r')/[\w/]+\.py(?:::\w+)?$')
    for s in spans:
        s = s.strip()
        if module.match(s):
            out.add((s, 'scmdao/' + s.split('::')[0]))
        elif re.fullmatch(r'\w+\.py', s):
            out.add((s, s))
    return out


def _find_bare(name):
    return any(
        p.name == name
        for top in ('scmdao', 'benchmarks', 'scripts', 'tests')
        for p in (ROOT / top).rglob(name)
    )


def test_pages_are_found():
    names = {p.name for p in PAGES}
    assert {'README.md', 'model.md', 'tutorial.md', 'cases.md'} <= names


def _history(text):
    """The paths a page cites as ``git show REV:path``: files kept in the history only."""
    return {m.group(2) for s in _SPAN.findall(text) if (m := _GIT_SHOW.match(s.strip()))}


@pytest.mark.parametrize('page', PAGES, ids=_rel)
def test_cited_paths_exist(page):
    text = page.read_text()
    removed = _history(text)
    removed |= {Path(p).name for p in removed}
    missing = []
    for cited, path in sorted(_cited_paths(text)):
        if path in CREATED or path in removed:
            continue
        found = _find_bare(path) if '/' not in path else _exists(path)
        if not found:
            missing.append(cited)
    assert not missing, f'{_rel(page)} cites paths that do not exist: {missing}'


def _git(*args):
    return subprocess.run(['git', *args], cwd=ROOT, capture_output=True, text=True)


@pytest.mark.parametrize('page', PAGES, ids=_rel)
def test_history_citations_exist(page):
    """A ``git show REV:path`` cited for a removed file names a file of that revision."""
    spans = [_GIT_SHOW.match(s.strip()) for s in _SPAN.findall(page.read_text())]
    cited = [m.groups() for m in spans if m]
    if not cited:
        return
    if shutil.which('git') is None or _git('rev-parse', '--git-dir').returncode:
        pytest.skip('not a git checkout')
    missing = [f'{r}:{p}' for r, p in cited if _git('cat-file', '-e', f'{r}:{p}').returncode]
    if missing and _git('rev-parse', '--is-shallow-repository').stdout.strip() == 'true':
        pytest.skip('a shallow clone lacks the history')
    assert not missing, f'{_rel(page)} cites files of revisions that do not hold them: {missing}'


@pytest.mark.parametrize('page', PAGES, ids=_rel)
def test_links_resolve(page):
    bad = []
    for target in _LINK.findall(page.read_text()):
        if re.match(r'[a-z]+:', target) or target.startswith('#'):
            continue
        if not (page.parent / target.split('#')[0]).exists():
            bad.append(target)
    assert not bad, f'{_rel(page)} links to files that do not exist: {bad}'


def _resolve(dotted):
    """The object a dotted name under scmdao names, else the reason it names none."""
    parts = dotted.split('.')
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module('.'.join(parts[:k]))
        except ModuleNotFoundError:
            continue
        for attr in parts[k:]:
            if not hasattr(obj, attr):
                return f'{".".join(parts[:k])} has no {attr!r}'
            obj = getattr(obj, attr)
        return None
    return 'no such module'


@pytest.mark.parametrize('page', PAGES, ids=_rel)
def test_cited_python_names_exist(page):
    names = {s.strip() for s in _SPAN.findall(page.read_text()) if _DOTTED.match(s.strip())}
    bad = {n: why for n in sorted(names) if (why := _resolve(n))}
    assert not bad, f'{_rel(page)} cites Python names that do not exist: {bad}'


# ------------------------------------------------------------------------------- sections

_HEADING = re.compile(r'^#+\s+(\d+(?:\.\d+)*)\.?\s+(.*)$', re.MULTILINE)
_TITLED = re.compile(r'^#+\s+(.*)$', re.MULTILINE)
_NUMS = r'\d+(?:\.\d+)?(?:(?:,\s*|\s+and\s+|\s+to\s+)\d+(?:\.\d+)?)*'
#: ``model.md 12.4``, ``docs/model.md, sections 5 and 12.6``, ``[model.md](model.md) 3.5``
_CROSS = re.compile(
    r'(?P<file>(?:docs/)?[a-z_]+\.md|README)(?:\]\([^)]*\))?,?\s+'
    r'(?:(?:its\s+)?sections?\s+)?(?P<nums>' + _NUMS + r')\b(?![.\d]*\s*(?:%|s\b|m\b|mm\b))'
)
#: ``docs/model.md, "Determinism"``
_CROSS_TITLE = re.compile(r'(?P<file>(?:docs/)?[a-z_]+\.md|README),\s+"(?P<title>[^"]+)"')
#: ``section 2.4``, ``sections 12.2, 12.3`` and ``(12.5)`` within a page with numbered sections
_SAME = re.compile(
    r'(?<![\w.])(?:sections?\s+(?P<nums>' + _NUMS + r')|\((?P<bare>[1-9]\d?\.\d{1,2})\))'
)
#: What a same-page number may belong to instead: the specification, the notes, a book.
_OTHER_SOURCE = re.compile(r'(?:SPEC|notes|Table|\.md|README|its)[\s,()]*$')


def _sections(page):
    """Number -> whether the section holds only a pointer to where it moved."""
    text = page.read_text()
    out = {}
    heads = list(_HEADING.finditer(text))
    for k, m in enumerate(heads):
        body_end = heads[k + 1].start() if k + 1 < len(heads) else len(text)
        body = text[m.end() : body_end].strip()
        out[m.group(1)] = body.startswith('Moved to')
    return out


def _page(name):
    name = name.removeprefix('docs/')
    return ROOT / 'README.md' if name.startswith('README') else ROOT / 'docs' / name


def _numbers(nums):
    return re.findall(r'\d+(?:\.\d+)?', nums)


def _check(target, numbers, where, bad):
    sections = _sections(target)
    for n in numbers:
        if n not in sections:
            bad.append(f'{where}: {target.name} has no section {n}')
        elif sections[n]:
            bad.append(f'{where}: section {n} of {target.name} has moved; cite where it went')


def _line(text, pos):
    return text.count('\n', 0, pos) + 1


def _cross_citations(text, label):
    """What is wrong with the citations of other pages' sections in a text."""
    bad = []
    for m in _CROSS.finditer(text):
        target = _page(m.group('file'))
        where = f'{label}:{_line(text, m.start())} {" ".join(m.group(0).split())!r}'
        if target.is_file():
            _check(target, _numbers(m.group('nums')), where, bad)
        elif m.group('file').startswith('docs/'):
            bad.append(f'{where}: no such page')
    for m in _CROSS_TITLE.finditer(text):
        target = _page(m.group('file'))
        heads = _TITLED.findall(target.read_text()) if target.is_file() else []
        titles = [h.lower() for h in heads]
        title = ' '.join(m.group('title').split()).lower()
        if not any(title in h for h in titles):
            bad.append(f'{label}:{_line(text, m.start())}: no heading {m.group(0)!r}')
    return bad


@pytest.mark.parametrize('page', PAGES, ids=_rel)
def test_cited_sections_exist(page):
    text = page.read_text()
    bad = _cross_citations(text, _rel(page))
    if _sections(page):
        for m in _SAME.finditer(text):
            if _OTHER_SOURCE.search(text[max(0, m.start() - 24) : m.start()]):
                continue
            nums = m.group('nums') or m.group('bare')
            where = f'{_rel(page)}:{_line(text, m.start())} {" ".join(m.group(0).split())!r}'
            _check(page, _numbers(nums), where, bad)
    assert not bad, '\n'.join(bad)


#: The code, tests and scripts that cite the pages in their comments and docstrings.
SOURCES = sorted(
    p for top in ('scmdao', 'tests', 'benchmarks', 'scripts') for p in (ROOT / top).rglob('*.py')
)


def test_code_cites_existing_sections():
    """``docs/model.md 12.4`` in a comment or docstring names a section of that page."""
    bad = [b for src in SOURCES for b in _cross_citations(src.read_text(), _rel(src))]
    assert not bad, '\n'.join(bad)


def test_readme_table_lists_every_package():
    """README's "What is in it" names every sub-package and top-level module of scmdao."""
    text = (ROOT / 'README.md').read_text()
    table = text.split('## What is in it', 1)[1].split('\n## ', 1)[0]
    cited = set(_SPAN.findall(table))
    missing = []
    for p in sorted((ROOT / 'scmdao').iterdir()):
        if p.name.startswith(('_', '.')) or not (p.is_dir() or p.suffix == '.py'):
            continue
        if p.is_dir() and not (p / '__init__.py').is_file():
            continue
        stem = p.stem if p.suffix == '.py' else p.name
        path = f'scmdao/{p.name}' + ('/' if p.is_dir() else '')
        if not any(c.startswith(path) or c.split()[0] == f'scmdao.{stem}' for c in cited):
            missing.append(path)
    assert not missing, f'README.md, "What is in it", does not list {missing}'
