"""The one pair of helpers that run the ``scmdao`` command in tests: in this process, or its own."""

import contextlib
import io
import logging
import os
import subprocess
import sys
import traceback
import warnings

from scmdao.cli import main

#: The environment of a command run in a process of its own.
ENV = dict(os.environ, OPENMDAO_REPORTS='0')


def run_process(*args, cwd=None, timeout=120):
    """``python -m scmdao.cli ARGS`` in a process of its own; the completed process."""
    return subprocess.run(
        [sys.executable, '-m', 'scmdao.cli', *map(str, args)],
        env=ENV,
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
    )


def run_here(*args, cwd=None):
    """
    ``scmdao ARGS`` in the test process: exit status, stdout and stderr as a process would give.

    The same entry point as ``python -m scmdao.cli``, without a new interpreter and with this
    process's NLPs already built. What a process would also print is put on stderr: an exception
    that escapes ``main`` (a traceback, status 1, as Python prints it), every warning and every
    log record (pytest would otherwise collect them), so that a check of stderr fails on them as
    on a subprocess.
    """
    out, err = io.StringIO(), io.StringIO()
    handler = logging.StreamHandler(err)
    root = logging.getLogger()
    root.addHandler(handler)
    try:
        with (
            contextlib.chdir(cwd or os.getcwd()),
            contextlib.redirect_stdout(out),
            contextlib.redirect_stderr(err),
            warnings.catch_warnings(record=True) as caught,
        ):
            warnings.simplefilter('always')
            try:
                code = main([str(a) for a in args])
            except SystemExit as stop:
                code = stop.code
                if code is not None and not isinstance(code, int):
                    print(code, file=sys.stderr)
                    code = 1
            except Exception:
                traceback.print_exc()
                code = 1
            for w in caught:
                print(warnings.formatwarning(w.message, w.category, w.filename, w.lineno), end='')
    finally:
        root.removeHandler(handler)
    return subprocess.CompletedProcess(list(args), code or 0, out.getvalue(), err.getvalue())
