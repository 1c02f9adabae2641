"""The package's layers: no module imports from a layer above its own (every import, even local)."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / 'scmdao'

#: Sub-packages by layer, bottom first: a module may import from its own layer and the ones below.
LAYERS = (
    ('config', 'core'),
    ('geometry', 'cavity', 'hydro'),
    ('dynamics',),
    ('trim',),
    ('maneuver',),
    ('performance',),
    ('maps', 'problem', 'drivers'),
    ('cli', 'api', 'api_doors', '__init__'),
)
LAYER = {name: k for k, names in enumerate(LAYERS) for name in names}

#: Known imports against the order, each with its reason; the list is to shrink, not to grow.
ALLOWED = set()


def _part(path):
    rel = path.relative_to(PACKAGE)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def _imports(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module == 'scmdao':
                yield from (f'scmdao.{a.name}' for a in node.names)
            else:
                yield node.module
        elif isinstance(node, ast.Import):
            yield from (a.name for a in node.names)


def test_every_package_has_a_layer():
    parts = {_part(p) for p in PACKAGE.rglob('*.py')}
    assert parts <= set(LAYER), sorted(parts - set(LAYER))


def test_no_import_from_a_higher_layer():
    bad = []
    for path in sorted(PACKAGE.rglob('*.py')):
        here = _part(path)
        rel = path.relative_to(PACKAGE).as_posix()
        for module in _imports(path):
            parts = module.split('.')
            if parts[0] != 'scmdao' or len(parts) < 2:
                continue
            if LAYER[parts[1]] > LAYER[here] and (rel, module) not in ALLOWED:
                bad.append(f'{rel} imports {module}')
    assert bad == []


@pytest.mark.parametrize('rel, module', sorted(ALLOWED))
def test_allowed_exceptions_still_exist(rel, module):
    # an exception that is gone must leave the list
    assert module in set(_imports(PACKAGE / rel))
