"""The lifting of an SX function's non-smooth operations for the mean-value form
(:mod:`assc_verify.certify.interval`, whose module docstring says why it is sound): each sign(a) becomes a
selector sigma, each fmax(a, b) and fmin(a, b) b + tau (a - b), each |a| rho a."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca

from assc_verify.certify.operations import BINARY, LIFTABLE
from assc_verify.certify.program import Program


@dataclass(frozen=True)
class Lifted:
    """A function with lifted non-smooth operations (module docstring): g(inputs..., selectors), smooth in the
    inputs, with g = f when every selector takes its value at the point.

    Attributes:
        function: g, an SX function of f's inputs and one more input, the selectors (one per lifted operation,
            in instruction order).
        kinds: the operation of each selector (``ca.OP_SIGN``, ``OP_FMAX``, ``OP_FMIN`` or ``OP_FABS``).
    """

    function: ca.Function
    kinds: tuple[int, ...]

    @staticmethod
    def of(f: ca.Function, program: Program) -> Lifted:
        """Replay ``program`` (``f``'s instruction list) on CasADi symbols, each lifted operation by its selector."""
        x = [ca.SX.sym(f"x{i}", f.sparsity_in(i)) for i in range(f.n_in())]
        kinds = tuple(op for op, *_ in program.steps if op in LIFTABLE)
        sel = ca.SX.sym("selectors", len(kinds))
        w: list[Any] = [None] * program.work
        out: list[list[Any]] = [[ca.SX(0)] * n for n in program.out_sizes]
        j = 0
        for op, o, i, c in program.steps:
            if op == ca.OP_CONST:
                w[o[0]] = ca.SX(c)
            elif op == ca.OP_INPUT:
                w[o[0]] = x[i[0]].nz[i[1]]
            elif op == ca.OP_OUTPUT:
                out[o[0]][o[1]] = w[i[0]]
            elif op in LIFTABLE:
                a = w[i[0]]
                if op == ca.OP_SIGN:
                    w[o[0]] = sel[j]
                elif op == ca.OP_FABS:
                    w[o[0]] = sel[j] * a
                else:
                    w[o[0]] = w[i[1]] + sel[j] * (a - w[i[1]])
                j += 1
            elif op in BINARY:
                w[o[0]] = ca.SX.binary(op, w[i[0]], w[i[1]])
            else:
                w[o[0]] = ca.SX.unary(op, w[i[0]])
        outs = [ca.vertcat(*v) if v else ca.SX(0, 1) for v in out]
        return Lifted(ca.Function(f"{f.name()}_lifted", [*x, sel], outs, {"cse": True}), kinds)
