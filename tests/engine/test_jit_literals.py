"""The kernels are compiled for their arguments' types, not for constant values
(:func:`labriform.engine.fast.jit._plain_arguments`): one compile per function and type, except
for the arguments a kernel names in ``literals``."""
from numba import njit, types

from labriform.engine.fast.jit import _plain_arguments


def _callee(flag, k, coupled):
    return (1.0 if flag else 2.0) + k + (3.0 if coupled else 0.0)


def _signatures(keep):
    callee = _plain_arguments(njit(_callee), keep)

    @njit
    def caller(a):
        return (callee(True, 0, True) + callee(False, 1, False) + callee(a > 0, a, True)
                + callee(True, 0, False))

    assert caller(2) == (1.0 + 3.0) + (2.0 + 1.0) + (1.0 + 2.0 + 3.0) + 1.0
    return {tuple(s) for s in callee.signatures}


def test_constants_do_not_make_versions_of_their_own():
    # a plain njit callee would be compiled four times here (numba's literal dispatch)
    assert _signatures(()) == {(types.boolean, types.int64, types.boolean)}


def test_named_arguments_keep_their_constant_values():
    sigs = _signatures(("coupled",))
    assert {s[2] for s in sigs} == {types.literal(True), types.literal(False)}
    assert {s[:2] for s in sigs} == {(types.boolean, types.int64)}


def test_a_plain_callee_would_specialise():
    # the premise: numba compiles a version per constant value by default
    callee = njit(_callee)

    @njit
    def caller():
        return callee(True, 0, True) + callee(False, 0, True)

    caller()
    assert len(callee.signatures) == 2
