"""
The compile cache checks what it loads (`scmdao.core.compile`): every artefact of an entry has
its sha256 beside it, the hashes are verified before the library is opened, and an entry that
fails any check is rebuilt, with one warning on stderr, never a crash. Small libraries of one
function, compiled in about a second each.
"""

import hashlib
import json
import os

import casadi as ca
import pytest

from scmdao.core import compile as cc

pytestmark = pytest.mark.skipif(cc.compiler() is None, reason='no C compiler on this machine')


def _square(c=1.0):
    x = ca.SX.sym('x')
    return ca.Function('square', [x], [x**2 + c])


def _entry(folder):
    (lib,) = folder.glob('test_cache_*.so')
    return lib, lib.with_suffix('.json')


def _rehash(path):
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    path.with_name(path.name + '.sha256').write_text(f'{digest}  {path.name}\n')


def _foreign_library(tmp_path):
    """A real shared library of another function, as a foreign file in the entry's place."""
    y = ca.SX.sym('y')
    cc.compiled([ca.Function('cube', [y], [y**3])], 'other', directory=tmp_path / 'other')
    (lib,) = (tmp_path / 'other').glob('other_*.so')
    return lib.read_bytes()


def _break(kind, lib, side, tmp_path):
    if kind == 'truncated':
        lib.write_bytes(lib.read_bytes()[: lib.stat().st_size // 2])
    elif kind == 'foreign':
        lib.write_bytes(_foreign_library(tmp_path))
    elif kind == 'garbled':
        lib.write_bytes(os.urandom(lib.stat().st_size))
    elif kind == 'json-not-json':
        side.write_text('not json {')
    elif kind == 'wrong-function-list':
        side.write_text(json.dumps({'functions': ['nosuch'], 'metadata': {}}))
    elif kind == 'hash-missing':
        lib.with_name(lib.name + '.sha256').unlink()
    elif kind == 'hash-garbled':
        lib.with_name(lib.name + '.sha256').write_bytes(os.urandom(80))
    # entries whose hashes were made to match: the checks after the hash must catch them
    elif kind == 'wrong-function-list-rehashed':
        side.write_text(json.dumps({'functions': ['square', 'nosuch'], 'metadata': {}}))
        _rehash(side)
    elif kind == 'json-list-rehashed':
        side.write_text('[1, 2]')
        _rehash(side)
    elif kind == 'other-signature-rehashed':
        # the library of a function of the same name with two inputs
        x, y = ca.SX.sym('x'), ca.SX.sym('y')
        cc.compiled([ca.Function('square', [x, y], [x * y])], 'sig', directory=tmp_path / 'sig')
        (other,) = (tmp_path / 'sig').glob('sig_*.so')
        lib.write_bytes(other.read_bytes())
        _rehash(lib)


KINDS = [
    'truncated',
    'foreign',
    'garbled',
    'json-not-json',
    'wrong-function-list',
    'hash-missing',
    'hash-garbled',
    'wrong-function-list-rehashed',
    'json-list-rehashed',
    'other-signature-rehashed',
]


def test_every_artefact_has_its_sha256_beside_it(tmp_path):
    table = cc.compiled([_square()], 'test_cache', directory=tmp_path)
    assert float(table['square'](3.0)) == 10.0
    lib, side = _entry(tmp_path)
    for path in (lib, side):
        recorded = path.with_name(path.name + '.sha256').read_text().split()
        assert recorded == [hashlib.sha256(path.read_bytes()).hexdigest(), path.name]
    assert json.loads(side.read_text())['functions'] == ['square']
    assert not [p for p in tmp_path.iterdir() if p.name.startswith('.')]  # no temporary left


@pytest.mark.parametrize('kind', KINDS)
def test_a_broken_entry_is_rebuilt_with_one_warning(kind, tmp_path, capsys, monkeypatch):
    cc.compiled([_square()], 'test_cache', directory=tmp_path)
    lib, side = _entry(tmp_path)
    _break(kind, lib, side, tmp_path)
    capsys.readouterr()
    opened = []
    external = ca.external

    def checked_external(name, path):
        # nothing is opened whose bytes do not match the hash written when it was built
        cc._verified(cc.Path(path))
        opened.append(path)
        return external(name, path)

    monkeypatch.setattr(cc.ca, 'external', checked_external)
    table = cc.compiled([_square()], 'test_cache', directory=tmp_path)
    assert table is not None and float(table['square'](2.0)) == 5.0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert 'warning' in err[0] and lib.name in err[0] and 'rebuilding' in err[0], err
    # rebuilt: the entry checks out again and loads without a word
    assert opened and cc._load(lib, side, [_square()], None)
    cc.compiled([_square()], 'test_cache', directory=tmp_path)
    assert capsys.readouterr().err == ''


def test_a_failed_check_of_the_caller_rebuilds(tmp_path, capsys):
    cc.compiled_from([_square()], 'test_cache', lambda: ([_square()], {'n': 1}), directory=tmp_path)
    calls = []

    def check(table, metadata):
        calls.append(metadata)
        if len(calls) == 1:
            raise KeyError('sparsity')

    got = cc.compiled_from(
        [_square()], 'test_cache', lambda: ([_square()], {'n': 2}), directory=tmp_path, check=check
    )
    assert got[1] == {'n': 2} and calls == [{'n': 1}, {'n': 2}]
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'rebuilding' in err


def test_a_cache_that_cannot_be_written_falls_back_with_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cc, '_said', set())
    a_file = tmp_path / 'a_file'
    a_file.write_text('x')
    assert cc.compiled([_square()], 'test_cache', directory=a_file / 'cache') is None
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'virtual machine' in err[0], err
