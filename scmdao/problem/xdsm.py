"""
The XDSM of a case's problem, read from the set-up OpenMDAO problem itself.

The diagram is the field's standard one (Lambe and Martins 2012): the driver and the model's
disciplines on the diagonal, in the order the model runs them; above the diagonal what a
discipline passes to a later one, below it what goes back; the driver's design variables in the
row of the driver, the objective and constraints in its column; the user's fixed inputs and the
start design in the top row. Nothing of it is written by hand:

- the disciplines are the model's top-level subsystems other than independent-variable
  components (``geometry``, ``cavity``, ``level_trim`` [, ``turn_trim``], ``performance`` [,
  ``maneuver``]), under their names in the model;
- every edge is a connection of the problem (`om.Group.get_source` of every input): from the
  driver when the source is a design variable (the trim unknowns are driver variables, so the
  level trim's thrust reaches ``performance`` from the driver, as in the reference's
  formulation), from the user when it is any other independent variable (the case's fixed
  design values), from the discipline that computes it otherwise; a connection inside one
  discipline is no edge;
- the objective and the constraints go from the discipline that computes them to the driver.

`xdsm_data` returns the XDSMjs data (its JSON format: ``nodes``, ``edges``, ``workflow``,
``optpb``); `write_xdsm` writes it into one HTML file that draws it with the XDSMjs viewer (the
``xdsmjs`` package's JavaScript and CSS, embedded: the file needs no network and no LaTeX).
"""

import html
import json

import numpy as np
import openmdao.api as om

from scmdao.core.errors import InputError, InputTypeError, shown
from scmdao.core.output import write_text_atomic
from scmdao.core.paths import check_name, inside

#: The XDSMjs node of the driver.
DRIVER = 'Opt'
#: XDSMjs's node of the user (the top row and the left column).
USER = '_U_'
#: The suffix of a start value (x^(0)) and of an optimum (x^*) in the user's edges.
START, OPTIMUM = '\u207d\u2070\u207e', '*'
#: A bound at least this large in magnitude is no bound (OpenMDAO's INF_BOUND is 1e30).
NO_BOUND = 1e20
#: The viewer's settings: names as they are (no sub/superscripts from underscores); a long edge
#: is cut short ("...", its first names: XDSMjs stops at five or at 100 px) and its tooltip
#: lists every name.
VIEWER_CONFIG = {
    'labelizer': {'ellipsis': 4, 'subSupScript': False, 'showLinkNbOnly': False},
    'layout': {'origin': {'x': 50, 'y': 20}, 'cellsize': {'w': 225, 'h': 60}, 'padding': 10},
    'withDefaultDriver': True,
    'withTitleTooltip': True,
}


def check_problem(key, value):
    """
    A set-up OpenMDAO problem (its ``final_setup`` done here if not yet), else `InputError`.

    Parameters
    ----------
    key : str
        The argument's name, for the message.
    value : object
        The value.

    Returns
    -------
    om.Problem
        The problem.

    Raises
    ------
    InputError
        If it is not an OpenMDAO problem (`InputTypeError`) or has not been set up.
    """
    from openmdao.core.constants import _SetupStatus

    if not isinstance(value, om.Problem):
        raise InputTypeError(f'{key} = {shown(value)} must be an openmdao Problem')
    status = (getattr(value, '_metadata', None) or {}).get('setup_status')
    if status is None or status < _SetupStatus.POST_SETUP:
        raise InputError(
            f'{key}: the problem has not been set up; allowed: a set-up problem '
            '(build_problem returns one; or call its setup() first)'
        )
    if status < _SetupStatus.POST_FINAL_SETUP:  # as om.n2 does: the sizes need it
        value.final_setup()
    return value


def disciplines(prob):
    """
    The disciplines of a problem: its model's top-level subsystems, in execution order.

    Parameters
    ----------
    prob : om.Problem
        A set-up problem.

    Returns
    -------
    list of om.System
        Every top-level subsystem of the model but the independent-variable components (the
        design IVC, the auto-IVC).
    """
    return [
        s
        for s in check_problem('prob', prob).model.system_iter(recurse=False)
        if not isinstance(s, om.IndepVarComp)
    ]


def _top(name):
    return name.split('.', 1)[0]


def _bound(meta, key):
    """A bound of a design variable or a constraint (``lower``, ``upper``, ``equals``) as text.

    OpenMDAO keeps them in the model's units (the driver scales them): a value, ``elementwise``
    for an array of different values, or None for no bound (OpenMDAO's INF_BOUND).
    """
    value = meta.get(key)
    if value is None:
        return None
    flat = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
    flat = flat[np.abs(flat) < NO_BOUND]
    if flat.size == 0:
        return None
    if np.all(flat == flat[0]):
        return f'{flat[0]:.6g}'
    return 'elementwise'


def _bounds(meta):
    """``= 0``, ``>= 140``, ``in [0.04, 0.11]``, ``bounded elementwise`` or ``free``."""
    equals = _bound(meta, 'equals')
    if equals is not None:
        return f'= {equals}'
    lo, hi = _bound(meta, 'lower'), _bound(meta, 'upper')
    if 'elementwise' in (lo, hi):
        return 'bounded elementwise'
    if lo is not None and hi is not None:
        return f'in [{lo}, {hi}]'
    if lo is not None:
        return f'>= {lo}'
    if hi is not None:
        return f'<= {hi}'
    return 'free'


def _optimizer(driver):
    return driver.options['optimizer'] if 'optimizer' in driver.options else None


def _driver_name(driver):
    """The driver's class and its optimizer: ``RandomRestartDriver (SLSQP)``."""
    optimizer = _optimizer(driver)
    name = type(driver).__name__
    return name if optimizer is None else f'{name} ({optimizer})'


def _driver_label(driver):
    """The driver's node: ``RandomRestart (SLSQP)``; a plain SciPy optimizer run ``SLSQP``."""
    optimizer = _optimizer(driver)
    name = type(driver).__name__.removesuffix('Driver')
    if optimizer is None:
        return name
    return optimizer if 'ScipyOptimize' in name else f'{name} ({optimizer})'


class _Edges:
    """The edges of the diagram, in the order they are found, each with its names once."""

    def __init__(self):
        self.names = {}

    def add(self, frm, to, name):
        names = self.names.setdefault((frm, to), [])
        if name not in names:
            names.append(name)

    def data(self):
        return [{'from': f, 'to': t, 'name': ', '.join(n)} for (f, t), n in self.names.items()]


def _statement(prob, dvs, objectives, constraints, units):
    """The optimization problem in words, from the driver's variables (XDSMjs's ``optpb``)."""

    def unit(source):
        return f' {units[source]}' if units.get(source) else ''

    def size(meta):
        n = meta.get('size')
        return f' ({n})' if n and n > 1 else ''

    lines = [f'driver: {_driver_name(prob.driver)}']
    for name, meta in objectives.items():
        sign = '-' if (meta.get('total_scaler') or 1.0) < 0 else ''
        what = 'maximize' if sign else 'minimize'
        lines.append(f'{what} {name}{unit(meta["source"])} (the driver minimizes {sign}{name})')
    lines.append(f'with respect to {len(dvs)} design variables:')
    lines += [
        f'    {n}{size(m)} {_bounds(m)}{unit(m["source"])}'.replace(' free', ' (free)')
        for n, m in dvs.items()
    ]
    lines.append(f'subject to {len(constraints)} constraints:')
    lines += [f'    {n}{size(m)} {_bounds(m)}{unit(m["source"])}' for n, m in constraints.items()]
    return '\n'.join(lines)


def xdsm_data(prob):
    """
    The XDSM of a set-up problem, in XDSMjs's JSON format, read from the problem's connections.

    Parameters
    ----------
    prob : om.Problem
        A set-up problem (``final_setup`` is done if it was not), e.g. `build_problem`'s.

    Returns
    -------
    dict
        ``{'root': {'nodes': [...], 'edges': [...], 'workflow': [...], 'optpb': str}}``: a node
        per discipline (``id`` its name in the model, ``name`` the name and its class) after the
        driver's (``Opt``); an edge per pair of nodes that a connection joins, its ``name`` the
        promoted names it carries, comma-separated; ``_U_`` is the user (start design, fixed
        inputs, optimum); the workflow is the driver's loop over the disciplines in execution
        order; ``optpb`` states the problem (driver, objective, design variables and
        constraints with their bounds, in the model's units).
    """
    model = check_problem('prob', prob).model
    discs = disciplines(prob)
    names = {s.name for s in discs}
    meta = model.get_io_metadata(
        iotypes=('input', 'output'), metadata_keys=('units',), return_rel_names=False
    )
    outputs = set(model.get_io_metadata(iotypes=('output',), return_rel_names=False))
    units = {a: m.get('units') for a, m in meta.items()}
    dvs = model.get_design_vars(get_sizes=True)
    objectives = model.get_objectives(get_sizes=True)
    constraints = model.get_constraints(get_sizes=True)
    dv_of = {m['source']: n for n, m in dvs.items()}

    edges = _Edges()
    for n in dvs:
        edges.add(USER, DRIVER, f'{n}{START}')
    for target, tmeta in meta.items():
        if target in outputs or _top(target) not in names:
            continue
        source = model.get_source(target)
        if source in dv_of:
            frm, name = DRIVER, dv_of[source]
        elif _top(source) not in names:  # the design IVC or the auto-IVC: the user's values
            frm = USER
            name = tmeta['prom_name'] if _top(source) == '_auto_ivc' else meta[source]['prom_name']
        else:
            frm, name = _top(source), meta[source]['prom_name']
        if frm != _top(target):
            edges.add(frm, _top(target), name)
    for name, m in {**objectives, **constraints}.items():
        if _top(m['source']) in names:
            edges.add(_top(m['source']), DRIVER, name)
    for n in (*dvs, *objectives):
        edges.add(DRIVER, USER, f'{n}{OPTIMUM}')

    nodes = [{'id': DRIVER, 'name': _driver_label(prob.driver), 'type': 'optimization'}]
    nodes += [
        {'id': s.name, 'name': f'{s.name}: {type(s).__name__}', 'type': 'function'} for s in discs
    ]
    return {
        'root': {
            'nodes': nodes,
            'edges': edges.data(),
            'workflow': [DRIVER, [s.name for s in discs]],
            'optpb': _statement(prob, dvs, objectives, constraints, units),
        }
    }


def _script_json(value):
    """JSON safe inside a <script> element (no ``</script>``, no HTML comment)."""
    text = json.dumps(value, indent=1)
    return text.replace('<', '\\u003c').replace('>', '\\u003e').replace('&', '\\u0026')


def _legend(prob):
    rows = []
    for s in disciplines(prob):
        doc = (type(s).__doc__ or '').strip().split('\n')[0]
        rows.append(
            f'<tr><td><code>{html.escape(s.name)}</code></td>'
            f'<td><code>{html.escape(type(s).__module__)}.{html.escape(type(s).__name__)}</code>'
            f'</td><td>{html.escape(doc)}</td></tr>'
        )
    return '\n'.join(rows)


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
{css}
body {{ font-family: sans-serif; margin: 1em; }}
.notes {{ max-width: 70em; }}
.notes td {{ padding: 0.1em 0.8em 0.1em 0; vertical-align: top; }}
pre.statement {{ background: #f6f6f6; padding: 0.6em; }}
</style>
</head>
<body>
<h2>{title}</h2>
<p class="notes">XDSM generated from the OpenMDAO problem by <code>scmdao xdsm</code> (or
<code>scmdao n2</code>): the driver and the disciplines on the diagonal, in execution order;
above the diagonal the variables a discipline passes to a later one; the driver's design
variables in its row, the objective and the constraints in its column; the user's fixed
inputs and the start design in the top row. An edge lists its first names; hover over it for
all of them. Click the driver for the problem statement.</p>
<div class="xdsm-toolbar"></div>
<div class="xdsm2"></div>
<div class="notes">
<h3>Problem</h3>
<pre class="statement">{statement}</pre>
<h3>Disciplines</h3>
<table>
{legend}
</table>
</div>
<script type="application/json" id="xdsm-data">
{data}
</script>
<script type="application/json" id="xdsm-config">
{config}
</script>
<script>
{js}
</script>
<script>
xdsmjs.XDSMjs(JSON.parse(document.getElementById('xdsm-config').textContent))
  .createXdsm(JSON.parse(document.getElementById('xdsm-data').textContent));
</script>
</body>
</html>
"""


def xdsm_html(prob, title):
    """
    A standalone HTML page that draws a set-up problem's XDSM (`xdsm_data`) with XDSMjs.

    Parameters
    ----------
    prob : om.Problem
        A set-up problem.
    title : str
        The page's title.

    Returns
    -------
    str
        The page: the XDSMjs data in ``<script id="xdsm-data">``, the viewer's JavaScript and
        CSS embedded, the problem statement and the disciplines' classes as text.
    """
    import xdsmjs

    data = xdsm_data(prob)
    return _PAGE.format(
        title=html.escape(title),
        css=xdsmjs.css(),
        statement=html.escape(data['root']['optpb']),
        legend=_legend(prob),
        data=_script_json(data),
        config=_script_json(VIEWER_CONFIG),
        js=xdsmjs.bundlejs().replace('</script', '<\\/script'),
    )


def write_xdsm(prob, out_dir, name):
    """
    Write the XDSM of a set-up problem to ``out_dir/<name>_xdsm.html``, beside its N2 diagram.

    Parameters
    ----------
    prob : om.Problem
        A set-up problem (``final_setup`` is done if it was not), e.g. `build_problem`'s.
    out_dir : str or Path
        Output directory (created).
    name : str
        File stem and title (a case's name).

    Returns
    -------
    Path
        The file written (under MPI by rank 0 of the problem's communicator; call it on every
        rank).
    """
    target = inside(out_dir, f'{check_name("name", name)}_xdsm.html', option='--out')
    page = xdsm_html(prob, f'scmdao: {name} (XDSM)')
    if prob.comm.rank == 0:
        target.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(target, page)
    return target
