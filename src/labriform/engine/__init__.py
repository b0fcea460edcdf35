"""How states are advanced: the reference path (scipy) and the fast batched kernel (numba)."""
