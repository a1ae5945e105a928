"""analytic.jit's trims of numba's typing (``_typing_trimmed``) give numba's answers.

The flags' hash and equality are checked against numba's definitions written out
here (a dict of every option read through its property), and numpy's operator rules
against their own untrimmed method, on argument types with and without an array.
"""

import itertools
import operator

import numpy as np
import pytest
from numba.core import targetconfig, types
from numba.core.compiler import Flags
from numba.core.registry import cpu_target
from numba.core.typing import npydecl

from analytic import contact  # noqa: F401  (defines kernels: the trims are made)


def numba_values(flags) -> dict:
    """numba's ``TargetConfig.values``: every option, read through its property."""
    return {k: getattr(flags, k) for k in flags.options}


def _flag_sets() -> list:
    out = []
    for nrt, wrapper, boundscheck in itertools.product((None, False, True), repeat=3):
        f = Flags()
        pairs = (("nrt", nrt), ("no_cpython_wrapper", wrapper), ("boundscheck", boundscheck))
        for name, value in pairs:
            if value is not None:
                setattr(f, name, value)
        out.append(f)
    return out


def test_the_trims_are_made():
    """Made on this numba (a version whose internals moved would leave them out, and
    this test says so)."""
    assert targetconfig.TargetConfig.__eq__.__module__ == "analytic.jit"
    assert npydecl.NumpyRulesArrayOperator.generic.__module__ == "analytic.jit"


def test_flags_hash_and_equality_are_numbas():
    flags = _flag_sets()
    for a in flags:
        assert hash(a) == hash(tuple(sorted(numba_values(a))))
        assert a.values() == numba_values(a)
        for b in flags:
            assert (a == b) == (numba_values(a) == numba_values(b)), (a, b)
    # a set option equal to its default is equal to the option left unset
    unset, default = Flags(), Flags()
    default.nrt = Flags.options["nrt"].default
    assert unset == default and unset._values != default._values
    assert (Flags() == object()) is False


@pytest.mark.parametrize(
    "args",
    [
        (types.float64, types.float64),
        (types.int64, types.float64),
        (types.Array(types.float64, 1, "C"), types.float64),
        (types.float64, types.Array(types.float64, 2, "C")),
        (types.Array(types.int64, 1, "A"), types.Array(types.float64, 1, "C")),
    ],
)
@pytest.mark.parametrize("op", [operator.add, operator.mul, operator.lt])
def test_numpy_operator_rules_answer_as_before(op, args):
    ctx = cpu_target.typing_context
    ctx.refresh()
    rules = npydecl.NumpyRulesArrayOperator.__subclasses__()
    template = next(t for t in rules if vars(t).get("key") is op)(ctx)
    trimmed = template.generic(args, {})
    untrimmed = npydecl.NumpyRulesArrayOperator.generic.__wrapped__(template, args, {})
    assert trimmed == untrimmed
    assert (trimmed is None) == (not any(isinstance(a, types.Array) for a in args))


def test_a_kernel_still_types_mixed_arithmetic():
    """Scalar and array operators in a kernel after the trims (numpy's rules still
    type the array ones)."""
    from analytic.jit import kernel

    @kernel
    def mixed(a, x):
        return (a * x + 1.0)[0] + (x < 2.0) * 3

    assert mixed(np.array([2.0]), 1.5) == 2.0 * 1.5 + 1.0 + 3
