"""
CasADi functions compiled to a shared library once, cached on disk, loaded on later runs.

`compiled` generates the C code of a set of CasADi functions (``casadi.CodeGenerator``), compiles
it with the system C compiler and loads each function back with ``casadi.external``. The library
is cached in `cache_dir` under a name keyed by a hash of the functions (their serialized
expression graphs), the CasADi version,
the compiler's identity and its flags: a problem structure that was compiled once, by any run on
this machine, is loaded in milliseconds; any change of the functions, of CasADi or of the compiler
gives a new key. The cache is safe to delete at any time and is never part of the project.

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

#: Compiler flags. For the maneuver's derivative blocks (N = 40, this 2-core machine): -O0
#: builds in 9 s and evaluates the Hessian in 4.3 ms; -O1 in 25 s and 1.5 ms; -O2 in 40 s and
#: 2.1 ms (docs/model.md 12.7).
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
    for part in (text, ca.__version__, compiler_id, ' '.join(flags)):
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


def compiled_from(key_functions, name, build, flags=DEFAULT_FLAGS, directory=None, tag=''):
    """
    A library keyed by some functions, whose contents are made only when it is not cached.

    Parameters
    ----------
    key_functions : sequence of casadi.Function
        The functions whose serialized graphs, with ``tag``, key the library. ``build`` must
        make its functions from these alone (``tag`` names the code that does, so that a
        change of that code changes the key).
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
    if lib.exists() and side.exists():
        meta = json.loads(side.read_text())
    else:
        functions, extra = build()
        meta = {'functions': [f.name() for f in functions], 'metadata': extra}
        try:
            folder.mkdir(parents=True, exist_ok=True)
            _build(source(functions, name), name, cc[0], flags, lib)
            _write_atomic(side, json.dumps(meta))
        except (OSError, subprocess.SubprocessError) as e:
            _say_once(f"compiling {name} failed ({e}): using CasADi's virtual machine")
            return None
    table = {n: ca.external(n, str(lib)) for n in meta['functions']}
    return table, meta['metadata']


def _write_atomic(path, text):
    tmp = path.with_name(f'.{path.name}.{os.getpid()}')
    tmp.write_text(text)
    os.replace(tmp, path)


def _build(text, name, cc, flags, lib):
    """Compile the source into ``lib``, atomically (parallel runs may build the same one)."""
    with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
        src = Path(tmp) / f'{name}.c'
        src.write_text(text)
        out = Path(tmp) / lib.name
        run = subprocess.run(
            [cc, *flags, str(src), '-o', str(out), '-lm'], capture_output=True, text=True
        )
        if run.returncode != 0:
            raise subprocess.SubprocessError(run.stderr.strip().splitlines()[-1:] or 'error')
        os.replace(out, lib)
