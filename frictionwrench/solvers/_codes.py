"""Status codes of the ``exact`` box-LCP kernel (:mod:`._kernel`, :mod:`._freeblock`): an int8
per problem, an index into :data:`STATUS_TEXT`."""

SOLVED, MAX_ITER, UNBOUNDED, INFEASIBLE, NOT_FINITE, NOT_CONVEX, ILL_CONDITIONED, RESCALE, COMPLETE = range(9)
#: message of each status code (index = code)
STATUS_TEXT = (
    "solved",
    "iteration limit reached",
    "unbounded: D is (numerically) singular and c is not in its range on the free set",
    "infeasible bounds: lo > hi",
    "non-finite data or result",
    "D is not positive semidefinite",
    "inaccurate: D is ill-conditioned on the free set (estimated forward error of lam above tolerance)",
    "data beyond 2^+-500: to be solved again scaled",
    "needs the complete kernel (a singular or ill-conditioned free block): to be solved again by it",
)
