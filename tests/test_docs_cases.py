"""
docs/cases.md documents every key the case parser accepts, with the parser's defaults and limits.

The keys are read from `scmdao.problem.case` itself: every ``_unknown(where, table, allowed)``
call of the module names a table and the keys it allows (a set literal, or a module-level set
such as ``_TOP_KEYS``, ``_ENV_KEYS``, ``_CONSTRAINT_KEYS`` or ``_DRIVER_KEYS``), so a key added
to the parser and not to the page fails here. Each table of the page is a section whose heading
names it, with one row per key: ``| `key` | type | allowed | default | what it does |``. A
default written in code font is a TOML value and must be the parser's; a soft or hard size
limit written as "above S only with `--yes`, at most H" must be that of `scmdao.core.work`.
"""

import ast
import re
import tomllib
from pathlib import Path

import pytest

import scmdao.problem.case as case_module
from scmdao.config.environment import Environment
from scmdao.core.work import LIMITS
from scmdao.drivers.restart_options import CASE_OPTIONS, GLOBAL_OPTIONS
from scmdao.geometry.design import DESIGN_VARIABLES, nominal_design
from scmdao.maneuver import DEFAULT_INTERVALS
from scmdao.problem.case import Case
from scmdao.problem.model import DEFAULT_HEADING_CHANGE

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / 'docs' / 'cases.md'

#: The parser's name of a table (the ``where`` of its ``_unknown`` call) -> the page's heading.
SECTIONS = {
    'the case{}': 'Top level',
    '[environment]': '`[environment]`',
    '[design]': '`[design]`',
    '[design_variables]': '`[design_variables.NAME]`',
    '[design_variables.{}]': '`[design_variables.NAME]`',
    '[constraints]': '`[constraints]`',
    '[constraints.turn]': '`[constraints.turn]`',
    '[constraints.maneuver]': '`[constraints.maneuver]`',
    '[sweep]': '`[sweep]`',
    '[driver]': '`[driver]`',
    'case.driver': '`[driver]`',
}
_HEADING = re.compile(r'^(#+)\s+(.*)$', re.MULTILINE)
_ROW = re.compile(r'^\|\s*`(\w+)`\s*\|(.*)\|\s*$', re.MULTILINE)
_LIMIT = re.compile(r'above ([\d,]+) only with `--yes`, at most ([\d,]+)')


def _where(node):
    """The table an ``_unknown`` call checks, with ``{}`` for its formatted parts."""
    if isinstance(node, ast.Constant):
        return node.value
    return ''.join(v.value if isinstance(v, ast.Constant) else '{}' for v in node.values)


def parser_tables():
    """Table -> the keys the parser allows in it, read from the module's ``_unknown`` calls."""
    tree = ast.parse(Path(case_module.__file__).read_text())
    # a name given as ``allowed`` is a module-level set or a local assigned from module names
    local = {
        n.targets[0].id: n.value
        for n in ast.walk(tree)
        if isinstance(n, ast.Assign) and len(n.targets) == 1 and isinstance(n.targets[0], ast.Name)
    }
    tables = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, 'id', None) == '_unknown':
            where, _, allowed = node.args
            if isinstance(allowed, ast.Name) and not hasattr(case_module, allowed.id):
                allowed = local[allowed.id]
            expr = compile(ast.Expression(allowed), case_module.__file__, 'eval')
            keys = set(eval(expr, vars(case_module)))
            tables.setdefault(_where(where), set()).update(keys)
    return tables


def page_sections():
    """Heading -> (its text with its subsections, key -> cells of its table's rows).

    A section's rows are those of its own table and of its subsections that are not tables of
    the parser themselves (``[driver]`` holds the rows of its drivers' options).
    """
    text = PAGE.read_text()
    heads = list(_HEADING.finditer(text))
    out = {}
    for k, m in enumerate(heads):
        level = len(m.group(1))
        end = next((h.start() for h in heads[k + 1 :] if len(h.group(1)) <= level), len(text))
        inner = next(
            (
                h.start()
                for h in heads[k + 1 :]
                if h.start() < end and h.group(2).strip() in SECTIONS.values()
            ),
            end,
        )
        rows = {
            r.group(1): [c.strip() for c in r.group(2).split('|')]
            for r in _ROW.finditer(text[m.end() : inner])
        }
        out[m.group(2).strip()] = (text[m.end() : end], rows)
    return out


def _section(heading):
    sections = page_sections()
    assert heading in sections, f'docs/cases.md has no section {heading!r}'
    return sections[heading]


def test_the_parser_tables_are_found():
    tables = parser_tables()
    assert set(tables) == set(SECTIONS), 'a table the parser checks has no section: add it'
    assert tables['the case{}'] == case_module._TOP_KEYS
    assert tables['[driver]'] == case_module._DRIVER_KEYS


@pytest.mark.parametrize('where', sorted(SECTIONS))
def test_every_key_is_documented(where):
    keys = parser_tables()[where]
    body, rows = _section(SECTIONS[where])
    if where == '[design_variables]':  # its keys are the design variables' names
        missing = sorted(k for k in keys if f'`{k}`' not in body)
    else:
        missing = sorted(set(keys) - set(rows))
    assert not missing, f'docs/cases.md, {SECTIONS[where]}: keys not documented: {missing}'


def test_no_key_is_documented_that_the_parser_refuses():
    tables = parser_tables()
    allowed = {}
    for where, heading in SECTIONS.items():
        allowed.setdefault(heading, set()).update(tables[where])
    for heading, keys in allowed.items():
        extra = sorted(set(_section(heading)[1]) - keys)
        assert not extra, f'docs/cases.md, {heading}: keys the parser refuses: {extra}'


def _defaults():
    """Heading -> key -> the parser's default of every key that has one."""
    env = Environment()
    case = Case(name='x')
    common = {k: case.driver[k] for k in ('name', 'maxiter', 'tol', 'objective_ref')}
    return {
        '`[environment]`': {f: getattr(env, f) for f in Environment.__dataclass_fields__},
        '`[design]`': dict(nominal_design()),
        '`[constraints]`': {'configurational': case.configurational},
        '`[constraints.maneuver]`': {
            'heading_change_deg': DEFAULT_HEADING_CHANGE,
            'intervals': DEFAULT_INTERVALS,
        },
        '`[driver]`': common,
        'RandomRestart options': {k: v[1] for k, v in CASE_OPTIONS.items()},
        'GlobalSearch options': {k: v[1] for k, v in GLOBAL_OPTIONS.items()},
    }


def _toml(cell):
    m = re.fullmatch(r'`([^`]+)`', cell)
    if m is None:
        return None
    try:
        return tomllib.loads(f'v = {m.group(1)}')['v']
    except tomllib.TOMLDecodeError:
        return None


@pytest.mark.parametrize('heading', sorted(_defaults()))
def test_documented_defaults_are_the_parsers(heading):
    _, rows = _section(heading)
    bad = {}
    for key, default in _defaults()[heading].items():
        written = _toml(rows[key][2]) if key in rows else None
        if written != default or type(written) is not type(default):
            bad[key] = (rows[key][2] if key in rows else 'no row', default)
    assert not bad, f'docs/cases.md, {heading}: (written, parser default): {bad}'


def test_documented_size_limits_are_the_work_limits():
    key_of = {'max_time': 'sweep'}
    bad = {}
    for heading, (_, rows) in page_sections().items():
        for key, cells in rows.items():
            m = _LIMIT.search(cells[1])
            if m is None:
                continue
            limit = LIMITS[key_of.get(key, key)]
            written = tuple(int(g.replace(',', '')) for g in m.groups())
            if written != (limit.soft, limit.hard):
                bad[f'{heading} {key}'] = (written, (limit.soft, limit.hard))
    assert not bad, f'docs/cases.md: (written, scmdao.core.work) soft and hard limits: {bad}'
    assert len([1 for _, rows in page_sections().values() for c in rows.values()]) > 40


def test_the_design_variables_listed_are_the_parsers():
    body, _ = _section('`[design_variables.NAME]`')
    listed = re.search(r'eight design variables of `\[design\]`\s*\(([^)]*)\)', body).group(1)
    assert re.findall(r'`(\w+)`', listed) == list(DESIGN_VARIABLES)


def test_the_example_is_cases_a1_reduced():
    block = re.search(r'```toml\n(.*?)```', PAGE.read_text(), re.DOTALL).group(1)
    a1 = (ROOT / 'cases' / 'a1_reduced.toml').read_text()
    assert tomllib.loads(block) == tomllib.loads(a1)
