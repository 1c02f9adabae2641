"""
CasADi functions compiled to a shared library once, cached on disk, loaded on later runs.

`compiled` generates the C code of a set of CasADi functions (``casadi.CodeGenerator``), compiles
it with the system C compiler and loads each function back with ``casadi.external``. The library
is cached in `cache_dir` under a name keyed by a hash of the functions (their serialized
expression graphs), the CasADi version,
the compiler's identity, its flags and the cache's layout (`CACHE_LAYOUT`): a problem structure
that was compiled once, by any run on this machine, is loaded in milliseconds; any change of the
functions, of CasADi or of the compiler gives a new key. The cache is safe to delete at any time
and is never part of the project.

An entry is trusted only as far as it checks out. Each of its two artefacts, the library
(``<stem>.so``) and its sidecar (``<stem>.json``: the function list and the caller's metadata), is
written under a temporary name and renamed into place, and then the sha256 of its bytes is written
beside it (``<stem>.so.sha256``, ``<stem>.json.sha256``), the sidecar's hash last: an entry exists
once that file does. On a load every hash is verified before the library is opened (a truncated,
foreign or garbled library is never mapped into the process), the sidecar must be the JSON of a
function list that holds the key functions, and the functions loaded must have their inputs' and
outputs' sparsities (and pass the caller's own ``check``). An entry that fails any of these is
rebuilt, with one warning on ``stderr`` naming it and what was wrong; an entry that cannot be
rebuilt either (a read-only cache, ...) leaves the functions on CasADi's virtual machine, said on
one line. Nothing found in the cache stops the process.

Without a working C compiler `compiled` returns None, and says so on one line of ``stderr``
(once per process): the caller then evaluates the same functions on CasADi's virtual machine.
"""

import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
from functools import lru_cache
from pathlib import Path

import casadi as ca

#: The layout of a cache entry (its files and what they hold), part of every key: a change of
#: the layout gives new keys, so that an entry of another layout is never read the new way.
#: 2: each artefact's sha256 beside it (1 had none).
CACHE_LAYOUT = '2'

#: Compiler flags. For the maneuver's derivative blocks (N = 40, this 2-core machine): -O0
#: builds in 9 s and evaluates the Hessian in 4.3 ms; -O1 in 25 s and 1.5 ms; -O2 in 40 s and
#: 2.1 ms (docs/solver_notes.md 12.7).
DEFAULT_FLAGS = ('-O1', '-fPIC', '-shared')

_said = set()


def cache_dir():
    """
    The directory of the compiled libraries.

    ``$SCMDAO_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/scmdao``, else ``~/.cache/scmdao``.

    Returns
    -------
    Path
        The directory (not created here).
    """
    if os.environ.get('SCMDAO_CACHE_DIR'):
        return Path(os.environ['SCMDAO_CACHE_DIR'])
    base = os.environ.get('XDG_CACHE_HOME') or Path.home() / '.cache'
    return Path(base) / 'scmdao'


def _say_once(message):
    if message not in _said:
        _said.add(message)
        print(f'scmdao: {message}', file=sys.stderr)


@lru_cache(maxsize=4)
def compiler(name=None):
    """
    The C compiler and its identity, or None if there is none that runs.

    Parameters
    ----------
    name : str or None
        Compiler command; default ``$CC``, else ``cc``, else ``gcc``.

    Returns
    -------
    tuple or None
        ``(path, version line)``.
    """
    for cand in [name] if name else [os.environ.get('CC'), 'cc', 'gcc']:
        if not cand:
            continue
        path = shutil.which(cand)
        if path is None:
            continue
        try:
            out = subprocess.run([path, '--version'], capture_output=True, text=True, timeout=30)
        except (OSError, subprocess.SubprocessError):
            continue
        if out.returncode == 0:
            return path, (out.stdout.splitlines() or [''])[0]
    return None


def source(functions, name):
    """
    The C source of a set of functions, as ``casadi.CodeGenerator`` writes it.

    Parameters
    ----------
    functions : sequence of casadi.Function
        The functions (their names are the symbols of the library).
    name : str
        Name of the generated file (without extension).

    Returns
    -------
    str
        The source.
    """
    cg = ca.CodeGenerator(name + '.c')
    for f in functions:
        cg.add(f)
    return cg.dump()


def library_key(text, compiler_id, flags):
    """The cache key of a library: a hash of its functions, CasADi, the compiler and the flags."""
    h = hashlib.sha256()
    for part in (text, ca.__version__, compiler_id, ' '.join(flags), f'layout {CACHE_LAYOUT}'):
        h.update(part.encode())
        h.update(b'\0')
    return h.hexdigest()[:20]


def compiled(functions, name, flags=DEFAULT_FLAGS, directory=None):
    """
    The functions compiled (or loaded from the cache), or None without a working compiler.

    Parameters
    ----------
    functions : sequence of casadi.Function
        SX or MX functions with distinct names.
    name : str
        Stem of the library's file name.
    flags : sequence of str
        Compiler flags.
    directory : path-like or None
        Cache directory (default `cache_dir`).

    Returns
    -------
    dict or None
        Function name -> the compiled ``casadi.Function`` (same inputs, outputs and
        sparsity), or None if no compiler was found or the compilation failed (said once on
        ``stderr``).
    """
    # the key hashes the functions' serialized graphs (exact, and much cheaper to make than
    # their C source, which is generated only when the library is not in the cache)
    found = compiled_from(
        functions, name, lambda: (functions, {}), flags=flags, directory=directory
    )
    return None if found is None else found[0]


def compiled_from(
    key_functions, name, build, flags=DEFAULT_FLAGS, directory=None, tag='', check=None
):
    """
    A library keyed by some functions, whose contents are made only when it is not cached.

    Parameters
    ----------
    key_functions : sequence of casadi.Function
        The functions whose serialized graphs, with ``tag``, key the library; each is one of the
        library's functions. ``build`` must make its functions from these alone (``tag`` names
        the code that does, so that a change of that code changes the key).
    name : str
        Stem of the library's file name.
    build : callable
        ``build()`` -> ``(functions, metadata)``: the functions of the library and a
        JSON-serializable dict kept beside it (``<library>.json``); called on a cache miss
        only.
    flags : sequence of str
        Compiler flags.
    directory : path-like or None
        Cache directory (default `cache_dir`).
    tag : str
        Identifies how ``build`` derives its functions from ``key_functions``.
    check : callable or None
        ``check(table, metadata)`` raises (any exception) if a loaded entry is not what
        ``build`` makes: the entry is then rebuilt.

    Returns
    -------
    tuple or None
        ``(table, metadata)``: function name -> compiled ``casadi.Function``, and the
        metadata; None if no compiler was found or the compilation failed (said once on
        ``stderr``).
    """
    cc = compiler()
    if cc is None:
        _say_once(
            "no C compiler found (set CC, or install gcc): the maneuver NLP runs on CasADi's "
            'virtual machine, several times slower'
        )
        return None
    graphs = '\n'.join(f.name() + '\n' + f.serialize() for f in key_functions) + '\n' + tag
    folder = Path(directory) if directory is not None else cache_dir()
    lib = folder / f'{name}_{library_key(graphs, cc[1], flags)}.so'
    side = lib.with_suffix('.json')
    if _hash_file(side).exists():  # an entry is complete once its sidecar's hash is written
        try:
            return _load(lib, side, key_functions, check)
        except Exception as e:  # whatever is wrong with it, the entry is rebuilt
            print(
                f'scmdao: warning: compile cache entry {str(lib)!r} is broken ({_why(e)}): '
                'rebuilding it',
                file=sys.stderr,
            )
    functions, extra = build()
    meta = {'functions': [f.name() for f in functions], 'metadata': extra}
    try:
        folder.mkdir(parents=True, exist_ok=True)
        _build(source(functions, name), name, cc[0], flags, lib)
        _write_atomic(side, json.dumps(meta).encode())
        return _load(lib, side, key_functions, check)
    except Exception as e:  # a compiler error, a read-only cache, a library that will not load
        _say_once(f"compiling {name} failed ({_why(e)}): using CasADi's virtual machine")
        return None


class CacheEntryError(Exception):
    """A cache entry that fails a check: the message says which and how."""


def _why(err):
    text = ' '.join(str(err).split()) or type(err).__name__
    return text if len(text) <= 300 else text[:300] + '...'


def _hash_file(path):
    return path.with_name(path.name + '.sha256')


def _verified(path):
    """The bytes of a cache artefact whose sha256 matches the one written beside it."""
    want = _hash_file(path)
    if not path.is_file():
        raise CacheEntryError(f'its {path.suffix} is missing')
    if not want.is_file():
        raise CacheEntryError(f'its {path.suffix}.sha256 is missing')
    data = path.read_bytes()
    recorded = want.read_text(errors='replace').split()[:1]
    if recorded != [hashlib.sha256(data).hexdigest()]:
        raise CacheEntryError(f'its {path.suffix} does not match the sha256 beside it')
    return data


def _load(lib, side, key_functions, check):
    """The functions and metadata of a cache entry, once every check has passed."""
    try:
        meta = json.loads(_verified(side))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise CacheEntryError(f'its .json is not JSON: {e}') from None
    names = meta.get('functions') if isinstance(meta, dict) else None
    if not (isinstance(names, list) and all(isinstance(n, str) for n in names)):
        raise CacheEntryError('its .json holds no list of function names')
    missing = [f.name() for f in key_functions if f.name() not in names]
    if missing or len(set(names)) != len(names):
        raise CacheEntryError(f'the function list of its .json {names} misses {missing}')
    _verified(lib)  # before the library is opened: a truncated or foreign one is never mapped
    table = {n: ca.external(n, str(lib)) for n in names}
    for f in key_functions:
        _same_signature(table[f.name()], f)
    if check is not None:
        check(table, meta.get('metadata'))
    return table, meta.get('metadata')


def _same_signature(loaded, f):
    """Refuse a loaded function whose inputs or outputs differ from the key function's."""
    ins = [loaded.sparsity_in(i) for i in range(loaded.n_in())]
    outs = [loaded.sparsity_out(i) for i in range(loaded.n_out())]
    if len(ins) != f.n_in() or len(outs) != f.n_out():
        raise CacheEntryError(f'{f.name()} has {len(ins)} inputs and {len(outs)} outputs')
    for kind, got, want in (('input', ins, f.sparsity_in), ('output', outs, f.sparsity_out)):
        for i, sp in enumerate(got):
            if sp != want(i):
                raise CacheEntryError(f'{f.name()} {kind} {i} has another sparsity')


def _write_atomic(path, data):
    """Write bytes under a temporary name, rename them into place, then write their sha256."""
    for target, content in ((path, data), (_hash_file(path), None)):
        if content is None:
            content = f'{hashlib.sha256(data).hexdigest()}  {path.name}\n'.encode()
        tmp = target.with_name(f'.{target.name}.{os.getpid()}')
        tmp.write_bytes(content)
        os.replace(tmp, target)


def _build(text, name, cc, flags, lib):
    """Compile the source into ``lib`` (then its sha256), atomically (parallel runs may race)."""
    with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
        src = Path(tmp) / f'{name}.c'
        src.write_text(text)
        out = Path(tmp) / lib.name
        run = subprocess.run(
            [cc, *flags, str(src), '-o', str(out), '-lm'], capture_output=True, text=True
        )
        if run.returncode != 0:
            raise subprocess.SubprocessError(run.stderr.strip().splitlines()[-1:] or 'error')
        data = out.read_bytes()
        os.replace(out, lib)
        digest = Path(tmp) / 'sha256'
        digest.write_text(f'{hashlib.sha256(data).hexdigest()}  {lib.name}\n')
        os.replace(digest, _hash_file(lib))
