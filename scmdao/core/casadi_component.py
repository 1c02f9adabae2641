"""
An OpenMDAO explicit component whose outputs and exact, sparse partials come from CasADi.

A subclass declares its variables in ``setup`` (from the registry, with
`scmdao.config.variables.add_registered_input` / ``add_registered_output``) and implements
`casadi_outputs`, which receives a dict of CasADi symbols (one per input, shaped as
the input) and returns a dict of CasADi expressions (one per output). The component builds one
CasADi function for the values and one for the sparse Jacobian, declares exactly the nonzero
partials (``rows``/``cols``) in ``setup_partials``, and fills them in ``compute_partials``. The
physics stays in the plain functions of the discipline packages; the component is a thin shell.
"""

import casadi as ca
import numpy as np
import openmdao.api as om


class CasadiExplicitComponent(om.ExplicitComponent):
    """
    Base class of the scmdao components with CasADi automatic differentiation.

    Attributes
    ----------
    _ca_fun : casadi.Function or None
        Values of the outputs from the stacked inputs.
    _ca_jac : casadi.Function or None
        Sparse Jacobian of the stacked outputs with respect to the stacked inputs.
    _ca_blocks : dict
        (output, input) -> indices into the Jacobian nonzeros.
    _ca_in_sizes, _ca_out_sizes : list
        (name, flat size) of the inputs and outputs, in stacking order.
    """

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._ca_fun = None
        self._ca_jac = None
        self._ca_blocks = {}
        self._ca_in_sizes = []
        self._ca_out_sizes = []

    def casadi_outputs(self, inputs):
        """
        Return the output expressions for the given input symbols.

        Parameters
        ----------
        inputs : dict
            Input name -> CasADi SX column of the input's size.

        Returns
        -------
        dict
            Output name -> CasADi expression with the output's size.
        """
        raise NotImplementedError

    def _io_meta(self, iotype):
        meta = self.get_io_metadata(iotypes=iotype, metadata_keys=['shape'], return_rel_names=True)
        # discrete variables have no shape and no partials
        return [(n, int(np.prod(m['shape']))) for n, m in meta.items() if not m['discrete']]

    def setup_partials(self):
        """Build the CasADi functions and declare the nonzero partials."""
        ins = self._io_meta('input')
        outs = self._io_meta('output')
        x = ca.SX.sym('x', sum(s for _, s in ins))
        sym, start, in_slices = {}, 0, {}
        for name, size in ins:
            sym[name] = x[start : start + size]
            in_slices[name] = (start, start + size)
            start += size
        exprs = self.casadi_outputs(sym)
        missing = [n for n, _ in outs if n not in exprs]
        if missing:
            raise RuntimeError(f'{self.msginfo}: casadi_outputs did not return {missing}')
        y = ca.vertcat(*[ca.reshape(ca.SX(exprs[n]), -1, 1) for n, _ in outs])
        self._ca_fun = ca.Function(f'{self.name}_f', [x], [y])
        jac = ca.jacobian(y, x)
        self._ca_jac = ca.Function(f'{self.name}_j', [x], [jac])
        rows, cols = jac.sparsity().get_triplet()
        rows, cols = np.asarray(rows, dtype=int), np.asarray(cols, dtype=int)
        out_start = 0
        for oname, osize in outs:
            in_out = (rows >= out_start) & (rows < out_start + osize)
            for iname, _ in ins:
                a, b = in_slices[iname]
                mask = in_out & (cols >= a) & (cols < b)
                idx = np.nonzero(mask)[0]
                if idx.size:
                    r, c = rows[idx] - out_start, cols[idx] - a
                    self.declare_partials(oname, iname, rows=r, cols=c)
                    self._ca_blocks[oname, iname] = idx
            out_start += osize
        self._ca_out_sizes = outs
        self._ca_in_sizes = ins

    def _stack(self, inputs):
        x = np.concatenate(
            [np.asarray(inputs[n], dtype=float).ravel() for n, _ in self._ca_in_sizes]
        )
        if not np.all(np.isfinite(x)):
            bad = [n for n, _ in self._ca_in_sizes if not np.all(np.isfinite(inputs[n]))]
            raise om.AnalysisError(f'{self.msginfo}: non-finite input(s) {bad}')
        return x

    def compute(self, inputs, outputs):
        """
        Evaluate the outputs.

        Parameters
        ----------
        inputs : Vector
            Unscaled, dimensional input variables read via inputs[key].
        outputs : Vector
            Unscaled, dimensional output variables read via outputs[key].
        """
        y = np.asarray(self._ca_fun(self._stack(inputs))).ravel()
        if not np.all(np.isfinite(y)):
            raise om.AnalysisError(
                f'{self.msginfo}: non-finite outputs for inputs '
                f'{ {n: inputs[n].tolist() for n, _ in self._ca_in_sizes} }'
            )
        start = 0
        for name, size in self._ca_out_sizes:
            outputs[name] = y[start : start + size].reshape(outputs[name].shape)
            start += size

    def compute_partials(self, inputs, partials):
        """
        Evaluate the nonzero partials.

        Parameters
        ----------
        inputs : Vector
            Unscaled, dimensional input variables read via inputs[key].
        partials : Jacobian
            Sub-jac components written to partials[output_name, input_name].
        """
        nz = np.asarray(self._ca_jac(self._stack(inputs)).nonzeros())
        for key, idx in self._ca_blocks.items():
            partials[key] = nz[idx]
