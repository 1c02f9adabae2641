"""The one shared helper for component partial-derivative checks."""

import openmdao.api as om
from openmdao.utils.assert_utils import assert_check_partials


def check_component_partials(
    comp, values=None, method='fd', form='central', step=1e-6, atol=1e-5, rtol=1e-5, of=None
):
    """
    Put ``comp`` alone in a Problem, set ``values``, and assert its partials.

    ``of`` restricts the assertion to some outputs (diagnostic outputs such as a solver's wall
    time have no derivatives).
    """
    prob = om.Problem(reports=False)
    prob.model.add_subsystem('comp', comp, promotes=['*'])
    prob.setup(force_alloc_complex=(method == 'cs'))
    for name, val in (values or {}).items():
        prob.set_val(name, val)
    prob.run_model()
    kwargs = {'method': method, 'out_stream': None, 'compact_print': True}
    if method == 'fd':
        kwargs.update(form=form, step=step)
    data = prob.check_partials(**kwargs)
    assert data, 'check_partials returned no data'
    if of is not None:
        data = {c: {k: v for k, v in d.items() if k[0] in of} for c, d in data.items()}
        assert all(data.values()), f'no partials of {of} were checked'
    assert_check_partials(data, atol=atol, rtol=rtol)
    return prob
