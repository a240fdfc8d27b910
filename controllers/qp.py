"""Small dense QPs  min 1/2 u^T P u + g^T u  s.t.  l <= A u <= b,  solved again every control step
with new numbers on the same shape and warm-started from the last solution: OSQP (operator
splitting, a sparse LDL^T of the KKT system) or ProxSuite's dense ProxQP (proximal augmented
Lagrangian). ``QPSolver.solve`` never raises for a hard problem: it reports whether the solver
converged within its iteration cap.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

SolverName = Literal["osqp", "proxsuite"]
SOLVER_NAMES: tuple[SolverName, ...] = ("osqp", "proxsuite")


@dataclass(frozen=True)
class QPResult:
    """u: the primal solution (n,); y: the constraint multipliers (m,); solved: converged to the
    tolerance within the iteration cap; iterations: what the solver took."""

    u: np.ndarray
    y: np.ndarray
    solved: bool
    iterations: int


class QPSolver:
    """One solver instance for QPs of n variables and m two-sided constraints, whose P is dense
    and whose A has the nonzero pattern ``a_pattern`` (bool (m, n); dense when None).

    Args:
        tolerance: the solver's absolute and relative residual tolerance.
        max_iterations: the iteration cap, in the iterations ``QPResult.iterations`` counts
            (OSQP's ADMM iterations, ProxSuite's inner ones): a solve that needs more is not
            ``solved``. ProxSuite's outer (augmented-Lagrangian) iterations and the inner ones of
            each are capped at the same number, so its solve stops too.
    """

    def __init__(
        self,
        solver: SolverName,
        n: int,
        m: int,
        tolerance: float,
        max_iterations: int,
        a_pattern: np.ndarray | None = None,
    ) -> None:
        if solver not in SOLVER_NAMES:
            raise ValueError(f"solver must be one of {', '.join(SOLVER_NAMES)}, got {solver!r}")
        self.solver, self.n, self.m = solver, n, m
        self.tolerance, self.max_iterations = tolerance, max_iterations
        self._pattern = np.ones((m, n), dtype=bool) if a_pattern is None else np.asarray(a_pattern, dtype=bool)
        self._backend: object | None = None  # built on the first solve (the first numbers)

    def __getstate__(self) -> dict:
        """Without the solver's own object: neither OSQP's nor ProxSuite's survives a copy or a
        pickle (a copied ProxSuite QP crashes the process on its next update), so a copy builds
        its own on its next solve."""
        return {**self.__dict__, "_backend": None}

    # --- OSQP: P's upper triangle and A's pattern in CSC order, fixed; values updated ---

    def _osqp_setup(self, p: np.ndarray, g: np.ndarray, a: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
        import osqp
        from scipy import sparse

        rows, cols = np.triu_indices(self.n)
        order = np.lexsort((rows, cols))  # CSC: by column, then row
        self._p_index = (rows[order], cols[order])
        a_cols, a_rows = np.nonzero(self._pattern.T)  # column-major order
        self._a_index = (a_rows, a_cols)
        p_csc = sparse.csc_matrix((p[self._p_index], self._p_index), shape=(self.n, self.n))
        a_csc = sparse.csc_matrix((a[self._a_index], self._a_index), shape=(self.m, self.n))
        solver = osqp.OSQP()
        solver.setup(
            p_csc, g, a_csc, lower, upper, eps_abs=self.tolerance, eps_rel=self.tolerance,
            max_iter=self.max_iterations, warm_starting=True, polishing=False, verbose=False,
        )  # fmt: skip
        self._backend = solver
        self._solved_status = osqp.SolverStatus.OSQP_SOLVED

    def _osqp_solve(
        self, p: np.ndarray, g: np.ndarray, a: np.ndarray, lower: np.ndarray, upper: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, bool, int]:
        solver = self._backend
        solver.update(q=g, l=lower, u=upper, Px=p[self._p_index], Ax=a[self._a_index])  # type: ignore[attr-defined]
        solver.warm_start(x=self._start[0], y=self._start[1])  # type: ignore[attr-defined]
        result = solver.solve(raise_error=False)  # type: ignore[attr-defined]
        solved = result.info.status_val == self._solved_status
        return result.x, result.y, solved, int(result.info.iter)

    # --- ProxSuite's dense ProxQP: the matrices as they are ---

    def _proxsuite_setup(self) -> None:
        import proxsuite

        solver = proxsuite.proxqp.dense.QP(self.n, 0, self.m)
        solver.settings.eps_abs = self.tolerance
        solver.settings.eps_rel = self.tolerance
        solver.settings.max_iter = self.max_iterations  # outer iterations
        solver.settings.max_iter_in = self.max_iterations  # inner ones of each
        solver.settings.verbose = False
        solver.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START
        self._backend = solver
        self._solved_status = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
        self._initialized = False

    def _proxsuite_solve(
        self, p: np.ndarray, g: np.ndarray, a: np.ndarray, lower: np.ndarray, upper: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, bool, int]:
        solver = self._backend
        if not self._initialized:
            solver.init(p, g, None, None, a, lower, upper)  # type: ignore[attr-defined]
            self._initialized = True
        else:
            solver.update(H=p, g=g, C=a, l=lower, u=upper)  # type: ignore[attr-defined]
        solver.solve(self._start[0], None, self._start[1])  # type: ignore[attr-defined]
        results = solver.results  # type: ignore[attr-defined]
        iterations = int(results.info.iter)  # the inner ones, over every outer iteration
        solved = results.info.status == self._solved_status and iterations <= self.max_iterations
        return np.array(results.x), np.array(results.z), solved, iterations

    def solve(
        self,
        p: np.ndarray,
        g: np.ndarray,
        a: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        warm: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> QPResult:
        """Solve with P (n, n) symmetric positive definite, g (n,), A (m, n) (zero outside its
        pattern), bounds (m,); ``warm``: a guess (u, y) to start from (None: a cold start from zero,
        whatever the last solve left)."""
        self._start = (np.zeros(self.n), np.zeros(self.m)) if warm is None else warm
        if self.solver == "osqp":
            if self._backend is None:
                self._osqp_setup(p, g, a, lower, upper)
            u, y, solved, iterations = self._osqp_solve(p, g, a, lower, upper)
        else:
            if self._backend is None:
                self._proxsuite_setup()
            u, y, solved, iterations = self._proxsuite_solve(p, g, a, lower, upper)
        u, y = np.asarray(u, dtype=float), np.asarray(y, dtype=float)
        solved = solved and bool(np.isfinite(u).all() and np.isfinite(y).all())
        return QPResult(u, y, solved, iterations)
