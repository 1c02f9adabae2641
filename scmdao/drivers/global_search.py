"""
GlobalSearchDriver: sample the whole design box, screen the cheap-feasible, optimize locally.

A second strategy for a disconnected feasible set, next to RandomRestart (docs/drivers.md).
RandomRestart follows one path (the optimum without the operational constraints) and looks for
a feasible point near its end; GlobalSearch looks at the whole design box first, so that it can
find a better island far from that path, and spends its expensive evaluations (named by
``expensive_constraints``, in scmdao the maneuver time) on the few samples worth it:

1. ``sample``: ``n_samples`` points of the normalized design box (each design variable mapped
   to [0, 1] by its bounds) from a scrambled, seeded quasi-random sequence (``sampler``:
   ``scipy.stats.qmc`` Sobol' or Latin hypercube); each is set, ``sample_hook`` is called, the
   model evaluated and recorded, and judged on the violation of its cheap (non-expensive)
   constraints. The stage hook (called with ``'sample'``) is where a problem switches off the
   analyses that only the expensive constraints need: the driver cannot skip a component;
2. ``screen``: the cheap-feasible samples (if there are none, the ``n_screen`` with the least
   cheap violation), best objective first; the best ``n_screen`` are evaluated again with every
   constraint. Those feasible overall are the candidates; if none is, every screened sample is,
   least violation first;
3. ``local``: with ``include_initial`` (the default) the first local run starts from the
   design the driver started from (``local0``, ``sample`` None in its row). Then the candidates
   are clustered greedily (best first; one within ``cluster_distance``, in the normalized max
   norm over the sampled variables, of a kept one is dropped), and a local optimization (the
   driver's own optimizer, the full bounds) runs from each of the first ``n_starts``, recorded
   under ``local<j>`` (j from 1 with ``include_initial``). With ``cheap_first`` (the default)
   and expensive constraints, each run is the reference strategy from that start: optimize
   without the expensive constraints (``local<j>_cheap``, stage hook ``'local_cheap'``),
   evaluate that optimum with every constraint (``local<j>_check``), and optimize with every
   constraint from it (``local<j>``) only if it violates one. With ``polish`` (the default)
   each run that ended well is improved from its end (`_polish`): a relaxed pass optimizes
   without the expensive and the ``relaxed_constraints`` and checks that optimum with every
   constraint after ``sample_hook`` has re-set the state there (``local<j>_relaxed_*``); if it
   is not feasible, the run is made once more from its end (``local<j>_polish``);
4. ``final``: the best feasible design evaluated in the screen and local stages is set,
   evaluated and recorded (if there is none, the least-violating, and the run fails).

A failed analysis (``om.AnalysisError``) is recorded with ``success=0`` and its message, and
counts as an infeasible point; in a local run it ends that run, and the driver goes on with the
next start. Under MPI with ``run_parallel`` the samples of the sample and screen stages are
spread over the model copies as RandomRestart spreads its search (`StagedDriver._spread`: every
sample has its own case number, results are gathered on every rank), so that a run on K ranks
records the cases of a serial run. The local runs are not spread: the first model copy makes
them, one after the other, and records them, while the other copies wait for its results (their
models hold the state of other samples, from which the same run could take another path; a local
run from each copy at once would need case numbers that do not depend on how long the other runs
are). Every copy then evaluates the final design.
"""

import math
import time

import numpy as np
from scipy.stats import qmc

from scmdao.drivers.restart_options import GLOBAL_DESCRIPTIONS, GLOBAL_OPTIONS, SAMPLERS
from scmdao.drivers.staged import StagedDriver


class GlobalSearchDriver(StagedDriver):
    """
    Quasi-random samples of the design box, screened, then local optimizations from the best.

    Parameters
    ----------
    **kwargs : dict
        Driver options.

    Attributes
    ----------
    stage_summary : dict
        Stage name -> dict with ``evaluations``, ``failures``, ``feasible`` (how many),
        ``objective`` (the best feasible one), ``max_violation`` (the worst over the stage's
        evaluated points), for ``sample`` and ``screen`` (the stages spread over model copies)
        ``wall_s``, and for ``local`` ``runs`` (one row per start), after a run.
    candidates : list of dict
        The screened samples kept as candidates (``sample``, ``objective``, ``violation``,
        ``x``), best first, and whether each started a local run (``start``).
    """

    STAGES = ('sample', 'screen', 'local', 'final')
    SPREAD_STAGES = ('sample', 'screen')
    SAMPLE_BUDGETS = {'sample': ('n_samples', True), 'screen': ('n_screen', False)}
    NAME = 'GlobalSearch'
    SEARCH_VARIABLES_DESC = (
        'design variables sampled (default: all); the others keep their values or are set by '
        'sample_hook'
    )

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.candidates = []
        self._best = None
        self._least = None
        self._local_run = None

    def declare_options(self):
        """Declare the options of the stages, the samples and the model copies."""
        super().declare_options()
        for name, (kind, default, _) in GLOBAL_OPTIONS.items():
            # a choice is checked by its values (OpenMDAO takes values or types, not both)
            types = (
                None if kind == 'choice' else {'nonnegative': float, 'bool': bool}.get(kind, int)
            )
            self.options.declare(
                name,
                types=types,
                default=default,
                values=SAMPLERS if kind == 'choice' else None,
                lower={'count': 1, 'nonnegative': 0.0}.get(kind),
                desc=GLOBAL_DESCRIPTIONS[name],
            )
        self.options.declare(
            'relaxed_constraints',
            types=list,
            default=[],
            desc='names of constraints that the relaxed pass of polish leaves out besides the '
            "expensive ones (in scmdao, the turn trim's, as RandomRestart's first stage): from "
            'the end of a run, optimize without them, then check that optimum with every '
            'constraint after sample_hook has re-set the state there',
        )
        self.options.declare(
            'expensive_constraints',
            types=list,
            default=[],
            desc='names of the constraints that are expensive to evaluate (in scmdao, the '
            'maneuver time): the sample stage judges a sample without them, and only the '
            'n_screen best cheap-feasible samples are evaluated with them',
        )

    # --------------------------------------------------------------------------------------
    # evaluation

    def on_evaluation(self, failure):
        """
        Count the evaluation; in a local run, keep the best feasible point.

        Parameters
        ----------
        failure : bool
            True if the analysis failed.
        """
        self._count(failure)
        if failure or self._stage != 'local':
            return
        violation, objective = self._judge_all()
        self._consider(violation, objective, self._normalized())
        row = self._local_run
        row['evaluations'] += 1
        if violation <= self.options['feasibility_tol']:
            if row['objective'] is None or objective < row['objective']:
                row['objective'] = objective

    def _judge_all(self):
        return float(self._violation()), self._objective()

    def _consider(self, violation, objective, x):
        """Keep the best feasible and the least-violating point evaluated with everything."""
        if violation <= self.options['feasibility_tol']:
            if self._best is None or objective < self._best[1]:
                self._best = (violation, objective, np.array(x))
        if self._least is None or (violation, objective) < self._least[:2]:
            self._least = (violation, objective, np.array(x))

    def _draw(self, n, d):
        """``n`` points of [0, 1]^d from the seeded, scrambled sampler."""
        seed = self.options['seed']
        if self.options['sampler'] == 'sobol':
            engine = qmc.Sobol(d, scramble=True, rng=seed)
            # the first n points of a sequence of 2^m (its balance needs a power of 2)
            return engine.random_base2(max(0, math.ceil(math.log2(n))))[:n]
        return qmc.LatinHypercube(d, scramble=True, rng=seed).random(n)

    def _expensive(self):
        for option in ('expensive_constraints', 'relaxed_constraints'):
            unknown = [n for n in self.options[option] if n not in self._all_cons]
            if unknown:
                raise RuntimeError(
                    f'{self.msginfo}: {option} {unknown} are not constraints; '
                    f'constraints: {list(self._all_cons)}'
                )
        return self.options['expensive_constraints']

    def _row(self, stage, rows, evaluations=None):
        """The stage's summary row from its gathered ``(k, ran, (violation, objective), x)``."""
        tol = self.options['feasibility_tol']
        ran = [r for r in rows if r[1]]
        feasible = [r for r in ran if r[2][0] <= tol]
        best = min(feasible, key=lambda r: (_key(r[2][1]), r[0])) if feasible else None
        row = self.stage_summary.setdefault(stage, {})
        row.update(
            {
                'evaluations': len(rows) if evaluations is None else evaluations,
                'failures': len(rows) - len(ran),
                'feasible': len(feasible),
                'objective': None if best is None else best[2][1],
                'max_violation': max((r[2][0] for r in ran), default=None),
                'x': None if best is None else [float(v) for v in best[3]],
            }
        )

    # --------------------------------------------------------------------------------------
    # stages

    def run(self):
        """
        Run the four stages.

        Returns
        -------
        bool
            Failure flag: True if no feasible design was found.
        """
        self.stage_summary, self.candidates = {}, []
        self._best = self._least = None
        self._setup_design_space()
        tol = self.options['feasibility_tol']
        expensive = set(self._expensive())
        cheap = [n for n in self._all_cons if n not in expensive]
        hook = self.options['sample_hook']
        mask = self._search_mask()
        if not mask.any():
            raise RuntimeError(f'{self.msginfo}: no design variable to sample')
        x0 = self._normalized()
        # the start design as given (not through the normalization, whose round-off would
        # change the path of a long local run from it)
        start = {
            n: np.array(v) for n, v in self.get_design_var_values(driver_scaling=False).items()
        }

        # 1. sample: the design box, judged on the cheap constraints
        self._enter('sample')
        self._record_here = True
        points = []
        for p in self._draw(self.options['n_samples'], int(mask.sum())):
            x = x0.copy()
            x[mask] = p
            points.append(x)
        t0 = time.perf_counter()
        samples, _ = self._spread(
            points,
            hook,
            lambda: (float(self._violation(cheap)), self._objective()),
            self.iter_count,
        )
        self._row('sample', samples)
        self.stage_summary['sample']['wall_s'] = time.perf_counter() - t0

        # 2. screen: the best cheap-feasible samples, evaluated with every constraint
        self._enter('screen')
        n_screen = self.options['n_screen']
        ran = [r for r in samples if r[1]]
        pool = [r for r in ran if r[2][0] <= tol]
        if not pool:
            pool = sorted(ran, key=lambda r: (_key(r[2][0]), r[0]))[:n_screen]
        pool = sorted(pool, key=lambda r: (_key(r[2][1]), r[0]))[:n_screen]
        t0 = time.perf_counter()
        screened, _ = self._spread([r[3] for r in pool], hook, self._judge_all, self.iter_count)
        self._row('screen', screened)
        self.stage_summary['screen']['wall_s'] = time.perf_counter() - t0
        found = []
        for (k, _, _, _), (_, ok, judged, x) in zip(pool, screened, strict=True):
            if ok:
                self._consider(*judged, x)
                found.append({'sample': k, 'violation': judged[0], 'objective': judged[1], 'x': x})
        feasible = [c for c in found if c['violation'] <= tol]
        if feasible:
            cands = sorted(feasible, key=lambda c: (_key(c['objective']), c['sample']))
        else:
            cands = sorted(found, key=lambda c: (_key(c['violation']), _key(c['objective'])))
        self.stage_summary['screen']['screened_samples'] = [r[0] for r in pool]

        # 3. local: one optimization from the best candidate of each distinct basin
        starts = self._distinct(cands, mask)[: self.options['n_starts']]
        if self.options['include_initial']:
            # the design the driver started from first, as MATLAB's GlobalSearch runs its local
            # solver from x0 first: the reference strategy's first two stages from there
            starts.insert(0, {'sample': None, 'violation': None, 'objective': None, 'x': x0})
        error = None
        if self._copy_index == 0:
            try:
                runs = self._local_stage(starts, hook, expensive, cheap, start)
            except Exception as err:
                if self._n_copies == 1:
                    raise
                # the other copies wait in the broadcast below: raise everywhere, not here only
                runs, error = [], f'{type(err).__name__}: {err}'
            shared = (runs, self._best, self._least, self.stage_summary.get('local'), error)
        if self._n_copies > 1:
            # only the first model copy makes the local runs: the others' models hold the
            # state of other samples (maneuver warm starts, trim branches), from which the same
            # run could take another path. They receive its results and case count.
            shared = self._whole_comm.bcast(
                (shared, self.iter_count, [c.get('start') for c in starts])
                if self._copy_index == 0
                else None,
                root=0,
            )
            (runs, self._best, self._least, local_row, error), self.iter_count, numbers = shared
            if error is not None:
                raise RuntimeError(f'{self.msginfo}: the local stage stopped: {error}')
            if local_row is not None:
                self.stage_summary['local'] = local_row
            for c, j in zip(starts, numbers, strict=True):
                c['start'] = j
        self.candidates = [
            {**c, 'x': [float(v) for v in c['x']], 'start': c.get('start')} for c in cands
        ]
        if runs:
            row = self.stage_summary['local']
            local_best = [r['objective'] for r in runs if r['objective'] is not None]
            row.update(
                {
                    'runs': runs,
                    'success': all(r['success'] for r in runs),
                    'objective': min(local_best) if local_best else None,
                }
            )

        # 4. final: the best feasible design seen with every constraint
        self._enter('final')
        chosen = self._best or self._least
        if chosen is None:  # every sample failed or no sample was screened
            self._set_normalized(x0)
            self._stage = None
            return True
        ok = self._evaluate(chosen[2])
        if ok:
            self._note('final', chosen[2])
        final = self.stage_summary['final']
        final['feasible'] = bool(ok and final['max_violation'] <= tol)
        if self._n_copies > 1:
            # the other copies' models hold other maneuver warm starts: the first copy's
            # evaluation (the recorded one) is the run's
            self.stage_summary['final'] = final = self._whole_comm.bcast(final, root=0)
        self._stage = None
        return not final['feasible']

    def _local_stage(self, starts, hook, expensive, cheap, start):
        """The local runs from ``starts`` (the first model copy only); their rows."""
        runs = []
        for j, c in enumerate(starts):
            c['start'] = j
            self._local_run = {
                'start': j,
                'sample': c['sample'],
                'evaluations': 0,
                'objective': None,
            }
            # every start from a cold state (the hook resets what the last run left warm)
            # the run from the driver's start is the reference strategy's: without the
            # relaxed constraints either in its first part
            initial = c['sample'] is None
            ok = self._one_run(
                f'local{j}',
                c['x'],
                hook,
                expensive,
                cheap,
                relaxed=initial,
                exact=start if initial else None,
            )
            if ok and self.options['polish']:
                self._polish(f'local{j}', hook, expensive, cheap)
            self._local_run['success'] = ok
            self._local_run.setdefault('error', None)
            runs.append(self._local_run)
        return runs

    def _one_run(self, tag, x, hook, expensive, cheap, relaxed=False, exact=None, key=''):
        """
        One local run from normalized x, its cases under ``tag``; True if it ended well.

        With ``relaxed`` its cheap part leaves the relaxed constraints out as well (the run is
        then the reference strategy's first two stages, and more if its check fails). ``exact``
        (design variable name -> value) sets the start instead of x. The run's row gets
        ``<key>cheap_success``, ``<key>cheap_error`` and ``<key>error`` (``key`` 'polish_' for
        the polish's run again, so that the first run's fields stay).
        """
        self._stage = 'local'
        if exact is None:
            self._set_normalized(self._prepare(x, hook))
        else:
            for name, value in exact.items():
                self.set_design_var_value(name, value)
            if hook is not None:
                hook(self.problem)
        left_out = set(expensive)
        if relaxed:
            left_out |= set(self.options['relaxed_constraints'])
            cheap = [n for n in self._all_cons if n not in left_out]
        if left_out and self.options['cheap_first']:
            if self._cheap_optimum(tag, cheap, hook, key=f'{key}cheap'):
                return True  # its optimum without the left-out constraints meets them all
        ok = self._local('local', list(self._all_cons), prefix=tag)
        self._local_run[f'{key}error'] = self.stage_summary['local'].pop('error')
        self._local_run[f'{key}message'] = self.stage_summary['local'].pop('message', None)
        self.stage_summary['local'].pop('success')
        return ok

    def _polish(self, tag, hook, expensive, cheap):
        """
        Improve a run that ended well: a relaxed pass, then the run again, from its end.

        The relaxed pass (cases ``<tag>_relaxed_cheap``, ``<tag>_relaxed_check``; only with
        relaxed constraints, or with expensive ones when ``cheap_first`` is off: otherwise the run
        again starts with the same optimization) is RandomRestart's first two stages from the
        run's end:
        optimize without the expensive and the relaxed constraints (stage hook ``'local_cheap'``),
        re-set the state there with the sample hook and evaluate every constraint. If that point
        is feasible the polish is done (the best feasible point seen is kept, whichever it is).
        Otherwise the run is made again from its end (``<tag>_polish``), with the state the hook
        sets there (scmdao: the standalone trims, which may lie on a better branch than the run's
        own).
        """
        row = self._local_run
        x_end = self._normalized()
        left_out = set(expensive) | set(self.options['relaxed_constraints'])
        if left_out - (set(expensive) if self.options['cheap_first'] else set()):
            self._stage = 'local'
            self._set_normalized(self._prepare(x_end, hook))
            kept = [n for n in self._all_cons if n not in left_out]
            row['relaxed'] = self._cheap_optimum(f'{tag}_relaxed', kept, hook, key='relaxed')
            if row['relaxed']:
                return
        row['polished'] = self._one_run(
            f'{tag}_polish', x_end, hook, expensive, cheap, key='polish_'
        )

    def _cheap_optimum(self, tag, kept, hook, key='cheap'):
        """
        A local run (cases ``<tag>_cheap``) with the constraints ``kept``, then its check.

        The stage hook gets ``'local_cheap'`` (where a problem switches its expensive analyses
        off), then ``'local'`` for the check (``<tag>_check``): the optimum, with the state the
        sample hook sets there (as RandomRestart's check), evaluated with every constraint,
        recorded and considered like any point of a local run. True if that point is feasible
        and the run was not stopped by a failed analysis (the run is done, as RandomRestart is
        after a feasible check, whether or not the optimizer reported convergence); otherwise the
        design is left at it, for the run with every constraint. The run's row gets
        ``<key>_success``, ``<key>_error`` and ``<key>_message`` (the optimizer's).
        """
        ok = self._local('local_cheap', kept, prefix=f'{tag}_cheap')
        row = self.stage_summary.pop('local_cheap')
        self._local_run[f'{key}_success'] = ok
        self._local_run[f'{key}_error'] = row.get('error')
        self._local_run[f'{key}_message'] = row.get('message')
        self._enter('local')  # the check counts as a point of this local run
        if not self._evaluate(self._prepare(self._normalized(), hook), prefix=f'{tag}_check'):
            return False
        # as RandomRestart's check: a feasible optimum ends the run even if the optimizer
        # stopped on its iteration limit; one stopped by a failed analysis did not reach it
        stopped = row.get('error') is not None
        return not stopped and self._violation() <= self.options['feasibility_tol']

    def _distinct(self, cands, mask):
        """The candidates, best first, without those within cluster_distance of a better one."""
        dist = self.options['cluster_distance']
        kept = []
        for c in cands:
            x = np.asarray(c['x'])[mask]
            near = [np.max(np.abs(x - np.asarray(k['x'])[mask])) for k in kept]
            if all(d >= dist and d > 0.0 for d in near):
                kept.append(c)
        return kept


def _key(v):
    """A sort key of a number that puts NaN last."""
    return math.inf if v is None or not math.isfinite(v) else v
