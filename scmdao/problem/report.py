"""
The report of a study (``report.md``): its summary's tables as Markdown.

`report_text` writes, from the summary alone (`scmdao.problem.summary.summarize`): the result,
the optimal design against its bounds, the level-trim (and turning-trim) controls, the
performance against the nominal design's (`performance_lines`, which ``scmdao run`` prints),
the constraints at the optimum, the post-optimal sensitivities and the standalone trim check.
"""

from scmdao.core.output import write_text_atomic
from scmdao.geometry.design import DESIGN_VARIABLES, nominal_design


def _pct(new, old):
    if new is None or old in (None, 0):
        return 'n/a'
    return f'{100.0 * (new - old) / old:+.2f} %'


def fmt(v, spec='.4f'):
    """A number in a table: formatted with ``spec``, or ``n/a`` for None."""
    return 'n/a' if v is None else format(v, spec)


def write_report(summary, path):
    """
    Write the study's tables as Markdown (whole or not at all).

    Parameters
    ----------
    summary : dict
        Output of `summarize`.
    path : str or Path
        The ``report.md`` to write.
    """
    write_text_atomic(path, report_text(summary))


def report_text(summary):
    """
    The study's tables as Markdown: the text of ``report.md``.

    Parameters
    ----------
    summary : dict
        Output of `summarize`.

    Returns
    -------
    str
        The report.
    """
    s = summary
    nom = dict(nominal_design())
    lines = [
        f'# {s["case"]}',
        '',
        s.get('description', ''),
        '',
        f'Result: **{"success" if s["success"] else "FAILED"}** '
        f'(converged: {s["converged"]}, feasible: {s["feasible"]}, '
        f'max constraint violation {s["max_constraint_violation"]:.2e}); '
        f'{s["n_driver_iterations"]} driver iterations, {s["n_model_evals"]} model '
        f'evaluations, {s["wall_s"]:.1f} s.',
        '',
        *([f'The run stopped on a failed analysis: {s["error"]}', ''] if 'error' in s else []),
        '## Optimal design against its bounds',
        '',
        '| variable | nominal | lower | optimum | upper | at bound |',
        '|---|---:|---:|---:|---:|:---:|',
    ]
    for n, v in s['design'].items():
        lo, hi = s['bounds'].get(n, (None, None))
        unit = DESIGN_VARIABLES[n][1]
        lines.append(
            f'| {n} ({unit}) | {nom[n]:.4f} | {fmt(lo)} | {v:.4f} | {fmt(hi)} | '
            f'{"yes" if n in s["active_bounds"] else ""} |'
        )
    c = s['controls']
    lines += [
        '',
        '## Level-trim controls at the optimum',
        '',
        '| thrust delta_T (N) | cavitator delta_N (deg) | delta_F1 | delta_F2 | delta_F3 | '
        'delta_F4 (deg) | pitch (deg) |',
        '|---:|---:|---:|---:|---:|---:|---:|',
        f'| {c["thrust_N"]:.1f} | {c["cavitator_deg"]:.4f} | '
        + ' | '.join(f'{a:.4f}' for a in c['fin_deg'])
        + f' | {c["attitude_deg"][1]:.4f} |',
    ]
    if 'turn_controls' in s:
        t = s['turn_controls']
        lines += [
            '',
            f'## Turning-trim controls (n = {s["turn_load_factor"]})',
            '',
            '| thrust (N) | cavitator (deg) | delta_F1 | delta_F2 | delta_F3 | delta_F4 | '
            'roll (deg) | pitch (deg) |',
            '|---:|---:|---:|---:|---:|---:|---:|---:|',
            f'| {t["thrust_N"]:.1f} | {t["cavitator_deg"]:.4f} | '
            + ' | '.join(f'{a:.4f}' for a in t['fin_deg'])
            + f' | {t["attitude_deg"][0]:.3f} | {t["attitude_deg"][1]:.4f} |',
        ]
    lines += ['', *performance_lines(s)]
    lines += ['', '## Constraints at the optimum', '', '| constraint | value |', '|---|---|']
    for n, v in s['constraints'].items():
        val = ', '.join(f'{x:.4g}' for x in v) if isinstance(v, list) else f'{v:.4g}'
        lines.append(f'| {n} | {val} |')
    lines += _sensitivity_lines(s.get('sensitivities'))
    tc = s['trim_check']
    lines += [
        '',
        f'Standalone lowest-thrust trim of the optimum: thrust '
        f"{fmt(tc['thrust_N'], '.2f')} N (relative difference to the optimizer's "
        f'trim {fmt(tc["relative_difference"], ".2e")}).',
        '',
    ]
    return '\n'.join(lines)


#: The rows of the performance table: label, summary key, format.
PERFORMANCE_ROWS = (
    ('range D (m)', 'range_m', '.1f'),
    ('maneuver time T_mocp (s)', 'maneuver_time_s', '.3f'),
    ('speed V (m/s)', 'speed_mps', '.2f'),
    ('thrust delta_T (N)', 'thrust_N', '.1f'),
    ('mass m (kg)', 'mass_kg', '.2f'),
)


def performance_lines(summary):
    """
    The report's performance table: the nominal design against the optimum.

    Parameters
    ----------
    summary : dict
        Output of `summarize`.

    Returns
    -------
    list of str
        The section's lines, from its heading to its last row.
    """
    p, q = summary['performance'], summary['nominal']
    lines = [
        '## Performance, nominal against optimal',
        '',
        '| quantity | nominal | optimal | change |',
        '|---|---:|---:|---:|',
    ]
    for label, key, spec in PERFORMANCE_ROWS:
        lines.append(
            f'| {label} | {fmt(q.get(key), spec)} | {fmt(p.get(key), spec)} | '
            f'{_pct(p.get(key), q.get(key))} |'
        )
    return lines


#: The post-optimal sensitivities of the report: summary key, label, units.
SENSITIVITY_ROWS = (
    ('dD_dTmax_m_per_s', 'maneuver time limit T_max', 'm/s'),
    ('dD_dn_m', 'turn load factor n', 'm'),
    ('dD_dmass_upper_m_per_kg', 'upper mass bound', 'm/kg'),
    ('dD_dmass_lower_m_per_kg', 'lower mass bound', 'm/kg'),
)


def _sensitivity_lines(sens):
    """The report's section on the post-optimal sensitivities."""
    if not sens:
        return []
    lines = ['', '## Post-optimal sensitivities of the range', '']
    if 'error' in sens:
        return lines + [f'Not computed: {sens["error"]}']
    lines += [
        'From the KKT multipliers at the optimum (scmdao.problem.sensitivity): the change of the '
        'optimal range per unit change of each limit, to first order; zero where the limit is '
        'not active.',
        '',
        '| limit | dD*/d(limit) |',
        '|---|---:|',
    ]
    for key, label, units in SENSITIVITY_ROWS:
        if sens.get(key) is not None:
            lines.append(f'| {label} | {sens[key]:.4g} {units} |')
    lines += [
        '',
        f'Relative KKT residual at the optimum: {sens["kkt_residual"]:.1e} (a converged local '
        'optimum has about 1e-10 or less; a larger value means the optimizer stopped short and '
        'the multipliers are estimates).',
    ]
    return lines
