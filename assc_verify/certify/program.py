"""An SX function's instruction list read once and run on arb balls (:class:`Program`): the interpreter under
the enclosures of :mod:`assc_verify.certify.interval`, each operation by its rule
(:data:`~assc_verify.certify.operations.RULES`), recording the lifted operations' selectors and the guarded
operations whose set the balls may meet."""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
from flint import arb

from assc_verify.certify.operations import (
    BINARY,
    GUARDED,
    LIFTABLE,
    NON_SMOOTH,
    RULES,
    SUPPORTED,
    UNARY,
    _sign,
    _sq,
    bounds,
    interval,
)
from assc_verify.errors import OptionError


def _op_name(op: int) -> str:
    """CasADi's name of an operation code (``OP_CALL`` for 48: a call of another function, e.g. a lookup table)."""
    names = [k for k in dir(ca) if k.startswith("OP_") and getattr(ca, k) == op]
    return f"{names[0]} ({op})" if names else str(op)


@dataclass(frozen=True)
class Program:
    """An SX function's instruction list, read once: (op, outputs, inputs, constant) per instruction."""

    name: str
    n_in: int
    in_sizes: tuple[int, ...]
    out_sizes: tuple[int, ...]
    work: int
    steps: tuple[tuple[int, tuple[int, ...], tuple[int, ...], float], ...]
    smooth: bool
    liftable: bool = False
    """Every non-smooth operation is one of :data:`LIFTABLE` (and there is at least one)."""

    @staticmethod
    def of(f: ca.Function) -> Program:
        if not f.is_a("SXFunction"):
            raise OptionError("function", f.name(), "must be an SX function (expand an MX function first)")
        steps = []
        smooth, liftable = True, True
        for k in range(f.n_instructions()):
            op = f.instruction_id(k)
            if op not in SUPPORTED:
                why = RULES[op].where if op in RULES else "an operation code this CasADi does not name"
                raise OptionError(
                    "function", f.name(), f"uses CasADi operation {_op_name(op)}, which has no interval form here "
                    f"({why})"
                )  # fmt: skip
            smooth = smooth and op not in NON_SMOOTH
            liftable = liftable and (op not in NON_SMOOTH or op in LIFTABLE)
            const = f.instruction_constant(k) if op == ca.OP_CONST else 0.0
            steps.append((op, tuple(f.instruction_output(k)), tuple(f.instruction_input(k)), const))
        return Program(
            f.name(),
            f.n_in(),
            tuple(f.nnz_in(i) for i in range(f.n_in())),
            tuple(f.nnz_out(i) for i in range(f.n_out())),
            f.sz_w(),
            tuple(steps),
            smooth,
            liftable and not smooth,
        )

    @functools.cached_property
    def counts(self) -> dict[int, int]:
        """How many instructions use each operation (the instruction list's own inputs, outputs and constants
        left out)."""
        out: dict[int, int] = {}
        for op, *_ in self.steps:
            if op not in (ca.OP_CONST, ca.OP_INPUT, ca.OP_OUTPUT):
                out[op] = out.get(op, 0) + 1
        return out

    @functools.cached_property
    def guarded(self) -> bool:
        """Some instruction is a guarded operation (:data:`GUARDED`)."""
        return any(op in GUARDED for op in self.counts)

    @functools.cached_property
    def _code(self) -> list[tuple[int, Any, int, int, int]]:
        """The instruction list as (kind, operation or constant, output, first input, second input): kinds 0 a
        constant (its ball made once), 1 an input, 2 an output, 3 a binary operation, 4 a unary one, 5 a lifted
        binary one, 6 a lifted unary one (both record their selector), 7 a guarded binary one, 8 a guarded unary
        one (both test their arguments, :data:`GUARDED`)."""
        code: list[tuple[int, Any, int, int, int]] = []
        for op, o, i, c in self.steps:
            if op == ca.OP_CONST:
                code.append((0, arb(c), o[0], 0, 0))
            elif op == ca.OP_INPUT:
                code.append((1, None, o[0], i[0], i[1]))
            elif op == ca.OP_OUTPUT:
                code.append((2, None, o[0], o[1], i[0]))
            elif op in BINARY:
                # x * x of one work entry is a square (nonnegative), not a product of two independent intervals
                fn = _sq if op == ca.OP_MUL and i[0] == i[1] else BINARY[op]
                if op in LIFTABLE:
                    code.append((5, (fn, op), o[0], i[0], i[1]))
                elif op in GUARDED:
                    code.append((7, (fn, GUARDED[op], op), o[0], i[0], i[1]))
                else:
                    code.append((3, fn, o[0], i[0], i[1]))
            elif op in LIFTABLE:
                code.append((6, UNARY[op], o[0], i[0], 0))
            elif op in GUARDED:
                code.append((8, (UNARY[op], GUARDED[op], op), o[0], i[0], 0))
            else:
                code.append((4, UNARY[op], o[0], i[0], 0))
        return code

    def run(
        self,
        inputs: Sequence[Sequence[arb]],
        selectors: list[arb] | None = None,
        hazards: set[int] | None = None,
    ) -> list[list[arb]]:
        """The outputs (nonzeros of each) for inputs given as balls (nonzeros of each input).

        Args:
            selectors: if given, receives the enclosure of each lifted operation's selector, in the order of the
                instruction list (:class:`~assc_verify.certify.lifting.Lifted`).
            hazards: if given, receives each guarded operation whose arguments may meet its set
                (:attr:`Rule.where`) on these balls: the mean-value form does not hold there.
        """
        w: list[Any] = [None] * self.work
        out: list[list[arb]] = [[arb(0)] * n for n in self.out_sizes]
        for kind, fn, o, a, b in self._code:
            if kind == 3:
                w[o] = fn(w[a], w[b])
            elif kind == 4:
                w[o] = fn(w[a])
            elif kind == 0:
                w[o] = fn
            elif kind == 1:
                w[o] = inputs[a][b]
            elif kind == 2:
                out[o][a] = w[b]
            elif kind == 7:
                if hazards is not None and fn[1](w[a], w[b]):
                    hazards.add(fn[2])
                w[o] = fn[0](w[a], w[b])
            elif kind == 8:
                if hazards is not None and fn[1](w[a]):
                    hazards.add(fn[2])
                w[o] = fn[0](w[a])
            elif kind == 5:
                if selectors is not None:  # before the output overwrites an argument's slot
                    selectors.append(_choice(w[a], w[b], fn[1]))
                w[o] = fn[0](w[a], w[b])
            else:
                if selectors is not None:
                    selectors.append(_sign(w[a]))  # sign's own value, and |a|'s selector rho
                w[o] = fn(w[a])
        return out


def _choice(a: arb, b: arb, op: int) -> arb:
    """fmax's (fmin's) selector tau, with fmax(a, b) = b + tau (a - b): 1 where a >= b (a <= b) on the whole box,
    0 where the other, [0, 1] where undecided."""
    (alo, ahi), (blo, bhi) = bounds(a), bounds(b)
    first = alo >= bhi if op == ca.OP_FMAX else ahi <= blo
    second = ahi <= blo if op == ca.OP_FMAX else alo >= bhi
    return arb(1) if first else arb(0) if second else interval(0.0, 1.0)
