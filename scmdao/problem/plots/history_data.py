"""
The arrays of the history plot, read from a recorder file alone.

The bounds, equality targets and scaling of every constraint and design variable come from the
metadata the `om.SqliteRecorder` stores (``CaseReader.problem_metadata['variables']`` for the
responses, ``['design_vars']`` for the design variables, all bounds unscaled).
"""

import numpy as np

from scmdao.core.recording import case_stage, driver_cases
from scmdao.core.violation import bound_array, constraint_margin


def _flat(value, meta):
    """A recorded value as a flat array of the response's size (applying its indices)."""
    v = np.asarray(value, dtype=float).ravel()
    size = int(meta.get('size') or v.size)
    if v.size != size and meta.get('indices') is not None:
        try:
            v = v[np.asarray(meta['indices'], dtype=int).ravel()]
        except (TypeError, ValueError, IndexError):
            pass
    return v


def _of_type(variables, kind):
    """The responses of a type ('obj' or 'con') in ``problem_metadata['variables']``."""
    return {k: m for k, m in variables.items() if isinstance(m, dict) and m.get('type') == kind}


def _label(name, i, size):
    return name if size == 1 else f'{name}[{i}]'


def _num(v):
    return f'{v:.4g}'


def _relation(eq, lo, hi):
    """The bound of one constraint entry as text ('= 0', '>= 0', 'in [a, b]'), or None."""
    if np.isfinite(eq):
        return f'= {_num(eq)}'
    if np.isfinite(lo) and np.isfinite(hi):
        return f'in [{_num(lo)}, {_num(hi)}]'
    if np.isfinite(hi):
        return f'<= {_num(hi)}'
    if np.isfinite(lo):
        return f'>= {_num(lo)}'
    return None


def _split(name):
    """'level_trim.fin_immersion' -> ('level_trim', 'fin_immersion'); 'mass' -> ('', 'mass')."""
    group, _, quantity = name.rpartition('.')
    return group, quantity


def subsystem_label(group):
    """A subsystem's name as the plots write it: 'level_trim' -> 'level trim'."""
    return group.replace('_', ' ')


def _families(g, relations, con_names, equality):
    """
    Group the constraint entries into families, one line of the history each.

    The equality constraints of a subsystem (a trim's residuals) are one family; every other
    constraint is a family of its own (its worst entry). Returns the families' worst ``g``, their
    entry labels and their (subsystem, quantity) keys, by family label.
    """
    fam = {}
    for label, name in con_names.items():
        group, quantity = _split(name)
        key = (group, '') if equality[label] and group else (group, quantity)
        fam.setdefault(key, []).append(label)
    out, members, keys = {}, {}, {}
    for (group, quantity), labels in fam.items():
        where = f'{subsystem_label(group)}: ' if group else ''
        if quantity == '':
            label = f'{where}residuals ({len(labels)}), max |r| / ref'
            targets = {relations[lb].split(',')[0] for lb in labels}
            text = targets.pop() if len(targets) == 1 else None
        else:
            label = f'{where}{quantity}'
            if len(labels) > 1:
                label += f', worst of {len(labels)}'
            texts = {relations[lb] for lb in labels}
            text = texts.pop() if len(texts) == 1 else 'bounds per entry'
        label = f'{label} ({text})' if text else label
        with np.errstate(invalid='ignore'):
            out[label] = np.max(np.vstack([g[lb] for lb in labels]), axis=0)
        members[label] = labels
        keys[label] = (group, quantity)
    return out, members, keys


def history_data(cases_sql):
    """
    The arrays `plot_history` draws, read from a recorder file alone.

    Parameters
    ----------
    cases_sql : str or Path
        An `om.SqliteRecorder` file with driver cases (design variables, objectives and
        constraints recorded).

    Returns
    -------
    dict
        ``iteration`` (N,) index of each driver case in the order of the recorder's counter;
        ``counter`` (N,), ``names`` and ``stages`` (the case-name prefix, '' without one);
        ``success`` (N,) bool; ``failed`` indices of the cases with ``success == 0`` and
        ``n_failed``; ``objective_name``, ``objective_units`` and ``objective`` (N,), NaN at failed
        cases; ``constraints`` label -> (N,) normalized violation ``g`` of every constraint entry
        (feasible where ``g <= 0``; `scmdao.core.violation.constraint_margin` divided by the
        constraint's driver scaling ``1 / |total_scaler|``), NaN at failed cases, with
        ``constraint_relations`` label -> text of its bound and ``constraint_names`` label ->
        response name; ``families`` family label -> (N,) the largest ``g`` of its entries (the
        equality constraints of a subsystem, a trim's residuals, are one family; any other
        constraint is one; NaN where an entry is NaN), ``family_members`` family label -> its entry
        labels and ``family_keys`` family label -> (subsystem, quantity); ``design`` label -> (N,)
        normalized design variable ``(x - lower) / (upper - lower)``, NaN at failed cases, and
        ``failed_design`` label -> (n_failed,) the normalized design each failed case tried (a
        failed case's design variables are those of the attempted point; its outputs are not);
        ``design_names`` label -> design-variable name; ``unknown_groups`` label -> subsystem, for
        the design variables that are unknowns of a subsystem (named ``group.name``, the trim
        unknowns), which `plot_history` draws apart.
    """
    cr, cases = driver_cases(cases_sql)
    pm = cr.problem_metadata
    variables = pm.get('variables', {})
    n = len(cases)
    success = np.array([bool(c.success) for c in cases])
    failed = np.flatnonzero(~success)
    out = {
        'iteration': np.arange(n),
        'counter': np.array([c.counter for c in cases]),
        'names': [c.name for c in cases],
        'stages': [case_stage(c.name) for c in cases],
        'success': success,
        'failed': failed,
        'n_failed': int(failed.size),
    }

    # objective
    obj_meta = _of_type(variables, 'obj')
    objs = [c.get_objectives(scaled=False) for c in cases]
    obj_name = next(iter(obj_meta), None) or next(iter(objs[0]), None)
    obj = np.full(n, np.nan)
    units = None
    if obj_name is not None:
        for k, vals in enumerate(objs):
            if success[k] and obj_name in vals:
                obj[k] = float(np.ravel(vals[obj_name])[0])
        units = obj_meta.get(obj_name, {}).get('units')
        if units is None:
            try:
                io = cases[-1].get_io_metadata(
                    iotypes='output', metadata_keys=['units'], includes=[obj_name]
                )
                units = next((m['units'] for m in io.values() if m['prom_name'] == obj_name), None)
            except Exception:  # older readers: units are only a label
                units = None
    out.update({'objective_name': obj_name, 'objective_units': units, 'objective': obj})

    # constraints: normalized violation, feasible <= 0
    con_meta = _of_type(variables, 'con')
    cons = [c.get_constraints(scaled=False) for c in cases]
    g, relations, con_names, equality = {}, {}, {}, {}
    for name, meta in con_meta.items():
        size = int(meta.get('size') or np.size(cons[0].get(name, 1)))
        eq, lo, hi = (bound_array(meta.get(k), size) for k in ('equals', 'lower', 'upper'))
        sc = meta.get('total_scaler')
        sc = np.ones(size) if sc is None else np.abs(np.broadcast_to(np.ravel(sc), (size,)))
        vals = np.full((n, size), np.nan)
        for k, cv in enumerate(cons):
            if success[k] and name in cv:
                vals[k] = _flat(cv[name], meta)[:size]
        margin = constraint_margin(
            vals.ravel(), np.tile(lo, n), np.tile(hi, n), np.tile(eq, n)
        ).reshape(n, size)
        for i in range(size):
            rel = _relation(eq[i], lo[i], hi[i])
            if rel is None:
                continue
            scale = 1.0 / sc[i] if sc[i] > 0 else 1.0
            label = _label(name, i, size)
            g[label] = margin[:, i] / scale
            relations[label] = f'{rel}, /{_num(scale)}' if scale != 1.0 else rel
            con_names[label] = name
            equality[label] = bool(np.isfinite(eq[i]))
    families, members, keys = _families(g, relations, con_names, equality)
    out.update(
        {
            'constraints': g,
            'constraint_relations': relations,
            'constraint_names': con_names,
            'families': families,
            'family_members': members,
            'family_keys': keys,
        }
    )

    # design variables: (x - lower) / (upper - lower)
    dvs = [c.get_design_vars(scaled=False) for c in cases]
    design, failed_design, dv_names, groups = {}, {}, {}, {}
    for meta in pm.get('design_vars', {}).values():
        name = meta['name']
        size = int(meta.get('size') or np.size(dvs[0].get(name, 1)))
        lo, hi = bound_array(meta.get('lower'), size), bound_array(meta.get('upper'), size)
        vals = np.full((n, size), np.nan)
        for k, dv in enumerate(dvs):
            if name in dv:
                vals[k] = np.asarray(dv[name], dtype=float).ravel()[:size]
        for i in range(size):
            v = vals[:, i]
            a, b = lo[i], hi[i]
            if not (np.isfinite(a) and np.isfinite(b) and b > a):
                # no finite bounds: normalize by the range of the history instead
                a, b = np.nanmin(v), np.nanmax(v)
                b = a + 1.0 if not b > a else b
            x = (v - a) / (b - a)
            label = _label(name, i, size)
            failed_design[label] = x[failed]
            design[label] = np.where(success, x, np.nan)
            dv_names[label] = name
            group, _ = _split(name)
            if group:
                groups[label] = group
    out.update(
        {
            'design': design,
            'failed_design': failed_design,
            'design_names': dv_names,
            'unknown_groups': groups,
        }
    )
    return out
