"""
Every code block of ``docs/*.md`` and ``README.md`` runs, is checked, or says why it is not run.

A fenced block names its language; an indented block holds shell commands:

- ``python``: the blocks of a page run in order, as one session, in a process of their own in a
  folder with a copy of ``cases/`` (integration tier: they run studies). ``docs/tutorial.md`` is
  run so by ``tests/test_tutorial.py``, which also checks what its blocks compute.
- ``bash`` and indented blocks: every ``scmdao`` command (also under ``mpiexec``, ``srun`` or as
  ``python -m scmdao.cli``) names a subcommand and options of the command line, read from its
  ``--help`` (``scmdao.cli.main([..., '--help'])``); every ``python SCRIPT`` of ``benchmarks/``
  or ``scripts/`` exists and takes the options given, those its argparse parser declares (read
  from its source; tests/test_benchmarks.py runs the scripts); every ``python -c`` runs
  (integration tier).
- ``toml``: a whole case is valid; a fragment (a ``[driver]`` table, a design variable) is valid
  in ``cases/a1_reduced.toml``.
- ``text``: equations and diagrams, not code.
- Any block after a ``<!-- not run: reason -->`` line is left out, for that reason.
"""

import ast
import contextlib
import copy
import io
import os
import re
import shlex
import shutil
import subprocess
import sys
import tomllib
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = sorted((ROOT / 'docs').glob('*.md')) + [ROOT / 'README.md']
#: Pages whose python blocks another test runs, as one session with checks of their results.
RUN_BY = {'docs/tutorial.md': 'tests/test_tutorial.py'}
LANGUAGES = ('python', 'bash', 'toml', 'text')
_FENCE = re.compile(r'^(\s*)(```+)(\S*)\s*$')
_NOT_RUN = re.compile(r'^\s*<!--\s*not run:\s*(\S.*?)\s*-->\s*$')
_LAUNCHERS = ('mpiexec', 'mpirun', 'srun', 'env', 'time', 'timeout')


@dataclass
class Block:
    """A code block of a page."""

    page: Path
    line: int
    lang: str
    code: str
    not_run: str | None

    @property
    def where(self):
        return f'{self.page.relative_to(ROOT).as_posix()}:{self.line}'


def blocks(page):
    """The code blocks of a page: fenced (with their language) and indented (``indented``)."""
    lines = page.read_text().splitlines()
    out, k = [], 0

    def reason(i):
        j = i - 1
        while j >= 0 and not lines[j].strip():
            j -= 1
        m = _NOT_RUN.match(lines[j]) if j >= 0 else None
        return m.group(1) if m else None

    while k < len(lines):
        m = _FENCE.match(lines[k])
        if m:
            indent, ticks, lang = m.groups()
            end = next(
                j for j in range(k + 1, len(lines)) if lines[j].strip() == ticks
            )  # StopIteration: an unclosed fence
            code = '\n'.join(x[len(indent) :] for x in lines[k + 1 : end])
            out.append(Block(page, k + 1, lang, code + '\n', reason(k)))
            k = end + 1
            continue
        if re.match(r'^ {4,}\S', lines[k]) and (k == 0 or not lines[k - 1].strip()):
            end = k
            while end < len(lines) and (lines[end].startswith('    ') or not lines[end].strip()):
                end += 1
            code = '\n'.join(x[4:] for x in lines[k:end]).strip('\n')
            out.append(Block(page, k + 1, 'indented', code + '\n', reason(k)))
            k = end
            continue
        k += 1
    return out


ALL = [b for page in PAGES for b in blocks(page)]


def _ids(b):
    return f'{b.where}-{b.lang}'


def _of(*langs):
    return [b for b in ALL if b.lang in langs and b.not_run is None]


def test_every_block_says_what_it_is():
    bad = [b.where for b in ALL if b.lang not in (*LANGUAGES, 'indented') and b.not_run is None]
    assert not bad, (
        f'code blocks without a known language ({", ".join(LANGUAGES)}) and without a '
        f'"<!-- not run: reason -->" line before them: {bad}'
    )
    assert len(ALL) > 60 and _of('python') and _of('bash', 'indented') and _of('toml')


# ------------------------------------------------------------------------------ shell commands


def commands(code):
    """The commands of a shell block, as token lists (comments, options in brackets, pipes)."""
    text = re.sub(r'\\\n\s*', ' ', code)
    out = []
    for line in text.splitlines():
        if line.lstrip().startswith('#'):
            continue
        try:
            tokens = shlex.split(line, comments=True)
        except ValueError:
            tokens = line.split()
        cmd = []
        for tok in [*tokens, '&&']:
            if tok in ('&&', '||', ';', '|'):
                if cmd:
                    out.append(cmd)
                cmd = []
            else:
                cmd.append(tok)
    return out


def program(tokens):
    """
    What a command runs: ``('scmdao', args)``, ``('script', path, args)``, ``('python-c', code)``.

    None for anything else (``cp``, ``pip``, ``pytest``, a shell script).
    """
    t = list(tokens)
    while t and re.fullmatch(r'[A-Z_][A-Z0-9_]*=\S*', t[0]):  # VAR=value prefixes
        t = t[1:]
    while t and Path(t[0]).name in _LAUNCHERS:
        t = t[1:]
        while t and (t[0].startswith('-') or re.fullmatch(r'\d+|"?\$\w+"?', t[0])):
            t = t[1:]
    if not t:
        return None
    name = Path(t[0]).name
    if name == 'scmdao':
        return ('scmdao', t[1:])
    if not name.startswith('python'):
        return None
    rest = t[1:]
    while rest[:1] == ['-m']:
        module, rest = rest[1], rest[2:]
        if module == 'scmdao.cli':
            return ('scmdao', rest)
        if module != 'mpi4py':
            return None
    if rest[:1] == ['-c']:
        return ('python-c', rest[1])
    if rest and rest[0].endswith('.py'):
        return ('script', rest[0], rest[1:])
    return None


def _options(args):
    """The options of an argument list, as written (``[--quiet | --verbose]`` gives both)."""
    out = []
    for a in args:
        a = a.strip('[]()|')
        if a.startswith('--'):
            out.append(a.split('=', 1)[0])
    return out


@cache
def cli_help(*argv):
    """The help text of ``scmdao ARGV --help``, or None if argparse refuses the command."""
    from scmdao.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            main([*argv, '--help'])
        except SystemExit as exc:
            return out.getvalue() if exc.code in (0, None) else None
    return out.getvalue()


def _names_option(help_text, option):
    return re.search(r'(?<![\w-])' + re.escape(option) + r'(?![\w-])', help_text) is not None


def check_scmdao(args):
    """What is wrong with a ``scmdao`` command line (empty if nothing)."""
    top = cli_help()
    assert top, 'scmdao --help printed nothing'
    args = [a for a in args if a.strip('[]()|')]
    k = 0
    while k < len(args) and args[k].startswith('-'):
        k += 1
    if k == len(args):
        return [f'no subcommand in {args}']
    sub = args[k]
    text = cli_help(sub)
    if text is None:
        return [f'{sub!r} is not a subcommand of scmdao']
    bad = [o for o in _options(args[:k]) if not _names_option(top, o)]
    bad += [o for o in _options(args[k + 1 :]) if not _names_option(text + top, o)]
    return [f'scmdao {sub}: no option {o}' for o in bad]


@cache
def script_options(path):
    """The options a script's argparse parser declares (read from its source), or None."""
    source = (ROOT / path).read_text()
    if 'argparse' not in source:
        return None
    calls = [
        n
        for n in ast.walk(ast.parse(source))
        if isinstance(n, ast.Call) and getattr(n.func, 'attr', None) == 'add_argument'
    ]
    return {
        a.value
        for c in calls
        for a in c.args
        if isinstance(a, ast.Constant) and str(a.value).startswith('-')
    } | {'-h', '--help'}


def check_script(path, args):
    """What is wrong with a ``python benchmarks/X.py ...`` or ``scripts/X.py`` command line."""
    if not (ROOT / path).is_file():
        return [f'{path} does not exist']
    options = _options(args)
    if not options:
        return []
    declared = script_options(path)
    if declared is None:
        return [f'{path} takes no options (no argparse), but is given {options}']
    return [f'{path}: no option {o}' for o in options if o not in declared]


SHELL = _of('bash', 'indented')


@pytest.mark.parametrize('block', SHELL, ids=_ids)
def test_shell_commands_are_valid(block):
    bad = []
    for tokens in commands(block.code):
        run = program(tokens)
        if run is None:
            continue
        if run[0] == 'scmdao':
            bad += check_scmdao(run[1])
        elif run[0] == 'script' and run[1].startswith(('benchmarks/', 'scripts/')):
            bad += check_script(run[1], run[2])
    assert not bad, f'{block.where}: {bad}'


def test_the_command_checks_catch_mistakes():
    assert check_scmdao(['run', 'cases/a1_reduced.toml', '--out', 'x']) == []
    assert check_scmdao(['--debug', 'trim', 'c.toml', '[--load-factor', '2]']) == []
    assert check_scmdao(['rnu', 'c.toml']) == ["'rnu' is not a subcommand of scmdao"]
    assert check_scmdao(['map', 'c.toml', '--gird', '3x3']) == ['scmdao map: no option --gird']
    assert program(['mpiexec', '-n', '2', '.venv/bin/scmdao', 'map', 'c']) == (
        'scmdao',
        ['map', 'c'],
    )
    assert program(
        ['srun', '--mpi=pmi2', 'python', '-m', 'mpi4py', '-m', 'scmdao.cli', 'map', 'c']
    ) == ('scmdao', ['map', 'c'])
    assert program(['cp', 'a', 'b']) is None
    assert check_script('benchmarks/bench_global.py', ['--seeds', '5']) == []
    assert check_script('benchmarks/bench_global.py', ['--sedes', '5']) == [
        'benchmarks/bench_global.py: no option --sedes'
    ]


PYTHON_C = [
    (b, run[1])
    for b in SHELL
    for tokens in commands(b.code)
    if (run := program(tokens)) and run[0] == 'python-c'
]


@pytest.mark.integration
@pytest.mark.parametrize(
    ('block', 'code'), PYTHON_C, ids=[f'{_ids(b)}-{k}' for k, (b, _) in enumerate(PYTHON_C)]
)
def test_python_c_commands_run(block, code, tmp_path):
    env = dict(os.environ, OPENMDAO_REPORTS='0', MPLBACKEND='Agg')
    p = subprocess.run(
        [sys.executable, '-c', code], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert p.returncode == 0, f'{block.where}: python -c {code!r}\n{p.stderr[-3000:]}'


# ------------------------------------------------------------------------------------ TOML

#: The case a fragment is checked in.
BASE_CASE = ROOT / 'cases' / 'a1_reduced.toml'


def _merged(base, fragment):
    out = copy.deepcopy(base)
    for key, value in fragment.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict) and key != 'driver':
            out[key] = _merged(out[key], value)
        else:
            out[key] = value
    return out


@pytest.mark.parametrize('block', _of('toml'), ids=_ids)
def test_toml_blocks_are_valid_cases(block):
    from scmdao.problem.case import case_from_dict

    data = tomllib.loads(block.code)
    if 'design_variables' not in data or 'name' not in data:
        data = _merged(tomllib.loads(BASE_CASE.read_text()), data)
    case_from_dict(data, source=block.where)


# ---------------------------------------------------------------------------------- python

PYTHON_PAGES = sorted({b.page for b in _of('python')})


def test_python_pages_run_elsewhere_are_run_there():
    for page, test in RUN_BY.items():
        assert (ROOT / test).is_file(), test
        assert Path(page).name in (ROOT / test).read_text(), f'{test} does not read {page}'


@pytest.mark.integration
@pytest.mark.parametrize('page', PYTHON_PAGES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_python_blocks_run(page, tmp_path):
    rel = page.relative_to(ROOT).as_posix()
    if rel in RUN_BY:
        pytest.skip(f'{RUN_BY[rel]} runs these blocks')
    code = '\n'.join(b.code for b in _of('python') if b.page == page)
    shutil.copytree(ROOT / 'cases', tmp_path / 'cases')
    script = tmp_path / 'blocks.py'
    script.write_text(code)
    env = dict(os.environ, OPENMDAO_REPORTS='0', MPLBACKEND='Agg')
    p = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert p.returncode == 0, f'{rel}: its python blocks fail:\n{p.stderr[-3000:]}'
