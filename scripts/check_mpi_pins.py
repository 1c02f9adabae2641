#!/usr/bin/env python3
"""
Check that the MPI extra's install and PETSc build take only pinned versions.

    python scripts/check_mpi_pins.py [CONSTRAINTS]   (default scripts/mpi-constraints.txt)

The resolution step of scripts/install_mpi.sh, run against an empty download folder and without
building anything: starting from the packages the script names (mpich, mpi4py, petsc, petsc4py),
it downloads each with the constraints in force (as the script's ``PIP_CONSTRAINT`` does), reads
what each needs (a wheel's dependencies; an sdist's static build requirements and the dynamic
ones its build backend asks for, such as petsc4py's ``petsc>=3.26,<3.27``), and follows them to
the end. It fails, naming the package, when one is not pinned with ``==``, when the version the
constraints select is not its pin, or when a pin does not satisfy what a package needs. A warm
wheel cache cannot hide a new release from it: nothing is read from any cache.

Exit status 0 when everything resolves to its pin, 1 otherwise.
"""

import json
import os
import re
import subprocess
import sys
import tarfile
import tempfile
import tomllib
import venv
import zipfile
from pathlib import Path

from pip._vendor.packaging.requirements import Requirement
from pip._vendor.packaging.utils import (
    canonicalize_name,
    parse_sdist_filename,
    parse_wheel_filename,
)

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_PINS = ROOT / 'scripts' / 'mpi-constraints.txt'
#: what install_mpi.sh installs or builds by name
TOP = ('mpich', 'mpi4py', 'petsc', 'petsc4py')
HOOK = """
import json, sys
from pip._vendor.pyproject_hooks import BuildBackendHookCaller
print(json.dumps(BuildBackendHookCaller(sys.argv[1], sys.argv[2]).get_requires_for_build_wheel()))
"""


def read_pins(path):
    """Map each canonical name to its pinned version (lines ``name==version``)."""
    pins, loose = {}, []
    for line in Path(path).read_text().splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        m = re.fullmatch(r'([A-Za-z0-9_.\-]+)\s*==\s*([^\s;]+)', line)
        if m:
            pins[canonicalize_name(m[1])] = m[2]
        else:
            loose.append(line)
    return pins, loose


def download(python, name, pins_file, dest):
    """The file pip picks for NAME under the constraints (no dependencies, nothing built)."""
    before = set(dest.iterdir())
    env = {'PIP_CONSTRAINT': str(pins_file), 'PIP_DISABLE_PIP_VERSION_CHECK': '1'}
    p = subprocess.run(
        [
            python,
            '-m',
            'pip',
            'download',
            '-q',
            '--no-deps',
            '--no-build-isolation',
            '--no-cache-dir',
            '-d',
            str(dest),
            name,
        ],
        capture_output=True,
        text=True,
        env={**os.environ, **env},
    )
    if p.returncode != 0:
        raise SystemExit(f'check_mpi_pins: pip download {name} failed:\n{p.stderr[-2000:]}')
    new = sorted(set(dest.iterdir()) - before)
    if not new:  # already downloaded under another name
        new = [f for f in dest.iterdir() if _name_version(f)[0] == canonicalize_name(name)]
    return new[0]


def _name_version(path):
    if path.name.endswith('.whl'):
        n, v, _, _ = parse_wheel_filename(path.name)
    else:
        n, v = parse_sdist_filename(path.name)
    return canonicalize_name(n), str(v)


def needs(python, path, work):
    """What a downloaded file needs: its requirements (as strings)."""
    if path.name.endswith('.whl'):
        with zipfile.ZipFile(path) as z:
            meta = next(n for n in z.namelist() if n.endswith('.dist-info/METADATA'))
            text = z.read(meta).decode()
        return [
            line.split(':', 1)[1].strip()
            for line in text.splitlines()
            if line.startswith('Requires-Dist:') and 'extra ==' not in line
        ]
    src = work / path.name.removesuffix('.tar.gz')
    with tarfile.open(path) as t:
        t.extractall(work, filter='data')
    src = next(p for p in work.iterdir() if p.is_dir() and p.name.lower() == src.name.lower())
    build = tomllib.loads((src / 'pyproject.toml').read_text()).get('build-system', {})
    reqs = list(build.get('requires', ['setuptools']))
    backend = build.get('build-backend', 'setuptools.build_meta:__legacy__')
    p = subprocess.run([python, '-c', HOOK, str(src), backend], capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f'check_mpi_pins: the build backend of {path.name} failed:\n{p.stderr}')
    return reqs + json.loads(p.stdout.strip().splitlines()[-1])


def check(pins_file):
    """Resolve from `TOP`; return the list of problems (empty: everything is pinned)."""
    pins, loose = read_pins(pins_file)
    problems = [f'{line!r} is not a pin (name==version)' for line in loose]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        venv.create(tmp / 'venv', with_pip=True)
        python = str(tmp / 'venv' / 'bin' / 'python')
        # the backend hooks need setuptools and wheel, at their pins
        subprocess.run(
            [python, '-m', 'pip', 'install', '-q', '-c', str(pins_file), 'setuptools', 'wheel'],
            check=True,
            capture_output=True,
        )
        dest = tmp / 'downloads'
        dest.mkdir()
        queue = [(n, None, 'install_mpi.sh') for n in TOP]
        seen = {}
        while queue:
            name, spec, by = queue.pop(0)
            key = canonicalize_name(name)
            if key not in seen:
                f = download(python, name, pins_file, dest)
                got = _name_version(f)[1]
                seen[key] = (got, by)
                if key not in pins:
                    problems.append(f'{key} {got} (needed by {by}) is not pinned')
                elif pins[key] != got:
                    problems.append(
                        f'{key}: the constraints select {got}, the pin says {pins[key]}'
                    )
                work = tmp / 'src' / key
                work.mkdir(parents=True)
                for r in needs(python, f, work):
                    req = Requirement(r)
                    if req.marker is None or req.marker.evaluate():
                        queue.append((req.name, req.specifier, key))
            if spec is not None and key in pins and not spec.contains(pins[key], prereleases=True):
                problems.append(f'{by} needs {key}{spec}; the pin is {pins[key]}')
    for key, (got, by) in sorted(seen.items()):
        print(f'check_mpi_pins: {key:12s} {got:12s} pinned {pins.get(key, "NO"):12s} ({by})')
    return problems


def main(argv=None):
    """Run the check; exit 1 with one line a problem."""
    argv = sys.argv[1:] if argv is None else argv
    pins_file = Path(argv[0]) if argv else DEFAULT_PINS
    problems = check(pins_file)
    for p in problems:
        print(f'check_mpi_pins: {p}', file=sys.stderr)
    if problems:
        return 1
    print(f'check_mpi_pins: every package resolves to its pin in {pins_file.name}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
