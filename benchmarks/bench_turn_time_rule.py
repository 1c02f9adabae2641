"""
What one turn time per design costs: a study with the maneuver solved cold at every design
(the rule on main: the faster of two converged cold starts) against warm starts from the
previous design, side by side in one run.

For each study it builds the case's problem twice, the Maneuver component's ``warm_start``
False (main) and True, runs the driver, and prints the maneuver solves, their IPOPT iterations,
the wall time of the run, the range and T_mocp found, and the ratios cold / warm.

Run:  .venv/bin/python benchmarks/bench_turn_time_rule.py [CASE ...]   (default B-active)
"""

import os
import sys
import time

os.environ.setdefault('OPENMDAO_REPORTS', '0')

from scmdao.problem.builder import build_problem  # noqa: E402
from scmdao.problem.case import load_case  # noqa: E402


def run(path, warm):
    """One driver run; its counts."""
    case = load_case(path)
    prob = build_problem(case, recorder=None, name=f'{case.name}_{"warm" if warm else "cold"}')
    comp = prob.model.maneuver
    comp.options['warm_start'] = warm
    iterations = [0]
    compute = comp.compute

    def counted(inputs, outputs):
        before = comp.n_solves
        compute(inputs, outputs)
        if comp.n_solves > before and comp.result is not None:
            iterations[0] += comp.result.iterations_total

    comp.compute = counted
    t0 = time.perf_counter()
    prob.run_driver()
    return {
        'solves': comp.n_solves,
        'iterations': iterations[0],
        'wall_s': time.perf_counter() - t0,
        'range_m': float(prob.get_val('range')[0]),
        'T_s': float(prob.get_val('maneuver_time')[0]),
    }


def main(paths):
    """Print the table."""
    print(
        '| case | rule | maneuver solves | IPOPT iterations | wall (s) | range (m) | T_mocp (s) |'
    )
    print('|---|---|---:|---:|---:|---:|---:|')
    for path in paths:
        cold, warm = run(path, False), run(path, True)
        for rule, r in (('cold (main)', cold), ('warm', warm)):
            print(
                f'| {path} | {rule} | {r["solves"]} | {r["iterations"]} | {r["wall_s"]:.1f} | '
                f'{r["range_m"]:.3f} | {r["T_s"]:.4f} |'
            )
        print(
            f'| {path} | cold / warm | {cold["solves"] / warm["solves"]:.2f} | '
            f'{cold["iterations"] / max(warm["iterations"], 1):.2f} | '
            f'{cold["wall_s"] / warm["wall_s"]:.2f} | | |'
        )


if __name__ == '__main__':
    main(sys.argv[1:] or ['cases/b_active.toml'])
