"""MPI without PETSc: one model copy per rank needs no distributed vector."""

import openmdao.api as om
import pytest

from scmdao.core import parallel
from scmdao.core.errors import InputError


def test_without_petsc_a_problem_gets_the_single_rank_vector_class(monkeypatch):
    seen = {}
    monkeypatch.setattr(parallel, 'have_petsc', lambda: False)
    prob = om.Problem(reports=False)
    prob.model.add_subsystem('c', om.ExecComp('y = 2 * x'))
    monkeypatch.setattr(prob, 'setup', lambda **kw: seen.update(kw))
    parallel.setup_problem(prob)
    assert seen['distributed_vector_class'] is parallel.SingleRankVector
    assert parallel.SingleRankVector.distributed


def test_the_single_rank_vector_refuses_to_be_built():
    with pytest.raises(InputError, match='needs PETSc'):
        parallel.SingleRankVector('nonlinear', 'output', None)


def test_model_copies_on_several_ranks_need_petsc(monkeypatch):
    monkeypatch.setattr(parallel, 'have_petsc', lambda: False)
    parallel.check_procs_per_model(1)
    with pytest.raises(InputError, match=r'procs_per_model = 2 .* needs PETSc'):
        parallel.check_procs_per_model(2)
    monkeypatch.setattr(parallel, 'have_petsc', lambda: True)
    parallel.check_procs_per_model(2)
