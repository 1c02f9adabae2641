"""
The benchmarks still run: each imports and parses its options (fast tier), and each runs on tiny
settings (integration tier), so that a change of the package that breaks one fails here.

A benchmark that no test runs is an experiment: its findings belong in the docs, and the script
in the history (docs/solver_notes.md, "Experiments removed from the tree"). `TINY` names the
tiny run of every script of ``benchmarks/``, or why it has none here.
"""

import contextlib
import importlib.util
import io
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / 'benchmarks'
SCRIPTS = sorted(p.name for p in BENCH.glob('*.py'))

#: A case of the turn and the maneuver that runs in seconds: B-relaxed with 3 SLSQP iterations
#: on 8 maneuver intervals.
TINY_CASE = """
name = "tiny_turn"
description = "B-relaxed, 3 SLSQP iterations, 8 maneuver intervals"

[design]
cavitator_diameter = 0.08
speed = 78.0

[design_variables.cavitator_diameter]
lower = 0.02
upper = 0.10

[design_variables.speed]
lower = 76.0
upper = 200.0

[constraints]
turn = { load_factor = 1.1 }
maneuver = { max_time = 40.0, heading_change_deg = 40.0, intervals = 8 }

[driver]
name = "SLSQP"
maxiter = 3
tol = 1e-10
"""

#: Script -> its test of tiny settings below, or why there is none in this file.
TINY = {
    'bench_cold_solves.py': 'test_cold_solve_worker_and_its_statistics (its git worktree of '
    'an earlier revision is not made here)',
    'bench_global.py': 'test_bench_global_runs_one_tiny_study',
    'bench_global_mpi.py': 'needs the MPI extra; test_bench_global_mpi_writes_a_valid_case',
    'bench_maneuver.py': 'test_bench_maneuver_on_8_intervals',
    'bench_map_mpi.py': 'needs the MPI extra; imported and its options parsed only',
    'bench_turn_time_rule.py': 'test_bench_turn_time_rule_on_a_tiny_case',
    'cold_solve_worker.py': 'test_cold_solve_worker_and_its_statistics',
    'identify_maneuver.py': 'test_identify_maneuver_main_candidate',
    'identify_spec12.py': 'test_identify_spec12_estimates',
}


def load(name):
    """A benchmark script as a module (``benchmarks/`` on the path, as when it is run)."""
    sys.path.insert(0, str(BENCH))
    try:
        spec = importlib.util.spec_from_file_location(f'bench_{Path(name).stem}', BENCH / name)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(BENCH))
    return module


def run(args, cwd, timeout=1800):
    """One benchmark command in a process of its own; its output, after checking its status."""
    env = dict(os.environ, OPENMDAO_REPORTS='0', MPLBACKEND='Agg')
    p = subprocess.run(
        [sys.executable, *map(str, args)],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert p.returncode == 0, f'{args} failed:\n{p.stdout[-2000:]}\n{p.stderr[-3000:]}'
    return p.stdout


def test_every_benchmark_has_a_tiny_run_or_a_reason():
    assert sorted(TINY) == SCRIPTS
    names = {n for n in dir(sys.modules[__name__]) if n.startswith('test_')}
    for script, test in TINY.items():
        first = test.split()[0]
        assert first in names or first.startswith('needs'), (script, test)


@pytest.mark.parametrize('script', SCRIPTS)
def test_benchmark_imports_and_parses_its_options(script, monkeypatch):
    module = load(script)
    assert callable(getattr(module, 'main', None)), f'{script} has no main()'
    if 'argparse' not in (BENCH / script).read_text():
        return
    monkeypatch.setattr(sys, 'argv', [str(BENCH / script), '--help'])
    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit) as exc:
        module.main()
    assert exc.value.code in (0, None)
    assert 'usage:' in out.getvalue()


def test_bench_global_run_specs_are_valid_cases():
    from scmdao.problem.case import case_from_dict

    bench = load('bench_global.py')
    for study, data in bench.studies().items():
        for method in bench.METHODS:
            case = case_from_dict(bench.run_spec(study, data, method, 1))
            assert case.driver['name'] == method


def test_bench_global_mpi_writes_a_valid_case(tmp_path):
    from scmdao.problem.case import load_case

    bench = load('bench_global_mpi.py')
    bench.write_case(ROOT / 'cases' / 'c_active.toml', tmp_path / 'case.toml')
    case = load_case(tmp_path / 'case.toml')
    assert case.driver['name'] == 'GlobalSearch'
    assert case.driver['n_starts'] == 1 and not case.driver['polish']


@pytest.mark.integration
def test_cold_solve_worker_and_its_statistics(tmp_path):
    designs = tmp_path / 'designs.json'
    designs.write_text(json.dumps({'designs': [{'speed': 78.0}]}))
    out = run([BENCH / 'cold_solve_worker.py', designs], tmp_path)
    rows = [json.loads(line) for line in out.splitlines()]
    assert len(rows) == 1 and rows[0]['trim'] and rows[0]['maneuver'], rows
    assert rows[0]['time_s'] == pytest.approx(4.9927, rel=1e-3)  # the nominal turn
    stats = load('bench_cold_solves.py')._stats(rows)
    assert stats['maneuver solved'] == 1


@pytest.mark.integration
def test_bench_turn_time_rule_on_a_tiny_case(tmp_path):
    case = tmp_path / 'tiny.toml'
    case.write_text(TINY_CASE)
    out = run([BENCH / 'bench_turn_time_rule.py', case], tmp_path)
    assert 'cold (main)' in out and '| cold / warm |' in out, out


@pytest.mark.integration
def test_bench_global_runs_one_tiny_study(tmp_path):
    import tomllib

    bench = load('bench_global.py')
    spec = bench.run_spec('tiny', tomllib.loads(TINY_CASE), 'SLSQP', 0)
    row = bench._one(spec, tmp_path, 'SLSQP', 'tiny', 0)
    assert row['status'] != 'error', row
    assert row['range_m'] > 0 and row['maneuver_solves'] > 0
    assert '| tiny |' in bench.table([row], 1e-4)


@pytest.mark.integration
def test_identify_spec12_estimates(tmp_path):
    out = run([BENCH / 'identify_spec12.py', '--estimates'], tmp_path)
    for design in ('nominal', 'A1', 'B_active', 'A2', 'C_active'):
        assert f'| {design} |' in out, out


@pytest.mark.integration
def test_bench_maneuver_on_8_intervals(tmp_path):
    out = run([BENCH / 'bench_maneuver.py', '--intervals', '8'], tmp_path)
    assert 'maneuver NLP, N = 8' in out and 'same answer' in out, out


@pytest.mark.integration
def test_identify_maneuver_main_candidate(tmp_path):
    out = run(
        [BENCH / 'identify_maneuver.py', '--only', 'main', '--jobs', '1', '--out', tmp_path],
        tmp_path,
    )
    rows = json.loads((tmp_path / 'identify.json').read_text())
    assert [r['what'] for r in rows] == ['the model on main'] and '| reference |' in out
