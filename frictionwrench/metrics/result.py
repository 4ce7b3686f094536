"""The one result type of the maxima (eqs. 32-34): :class:`Maxima`, of one system or of a batch."""

from dataclasses import dataclass, replace

import numpy as np

#: the per-system fields of a batch (leading axis K)
_PER_SYSTEM = ("psi_max", "omega_max", "tau_psi_max", "tau_omega_max", "psi_max_upper", "omega_max_upper")


@dataclass
class Maxima:
    """``Psi_max``, ``Omega_max`` (W/s), the torques (N m) that attain them and certified upper bounds.

    One system: floats and (n_a,) torques; a batch of K (as a batch :class:`~frictionwrench.ContactSystem`
    gives): (K,) and (K, n_a) arrays, ``len(m)`` is K and ``m[k]`` the maxima of system k.
    ``psi_max_upper``, ``omega_max_upper`` are certified upper bounds of the true maxima: equal to
    the values where the method is exact (given as None), NaN where it gives no bound.
    ``evaluations``: box-LCP (or mixed) solves per configuration.
    """

    psi_max: object
    omega_max: object
    tau_psi_max: np.ndarray
    tau_omega_max: np.ndarray
    method: str
    evaluations: int = 0
    psi_max_upper: object = None
    omega_max_upper: object = None

    def __post_init__(self):
        for name, value in (("psi_max_upper", self.psi_max), ("omega_max_upper", self.omega_max)):
            if getattr(self, name) is None:          # exact: the bound is the value
                setattr(self, name, np.array(value, dtype=float) if np.ndim(value) else float(value))

    @property
    def is_batch(self):
        """True for the maxima of a batch (leading axis K)."""
        return np.ndim(self.psi_max) == 1

    def __len__(self):
        if not self.is_batch:
            raise TypeError("the Maxima of one system have no len(); a batch's have")
        return len(self.psi_max)

    def __getitem__(self, k):
        """``m[k]``: the maxima of system ``k`` of a batch (an index array or slice gives a batch)."""
        if not self.is_batch:
            raise TypeError("the Maxima of one system cannot be indexed; a batch's can")
        per = {f: getattr(self, f)[k] for f in _PER_SYSTEM}
        if np.ndim(self.evaluations):                          # solves of each configuration
            per["evaluations"] = self.evaluations[k]
        if isinstance(k, (int, np.integer)) and not isinstance(k, bool):
            per = {f: (float(v) if np.ndim(v) == 0 else v) for f, v in per.items()}
            per["evaluations"] = int(per.get("evaluations", self.evaluations))
        return replace(self, **per)

    @classmethod
    def empty(cls, K, n_a, method, evaluations=0):
        """A batch of ``K`` maxima of NaN (to be filled), with bounds."""
        nan = lambda *shape: np.full(shape, np.nan)  # noqa: E731
        return cls(nan(K), nan(K), nan(K, n_a), nan(K, n_a), method, evaluations, nan(K), nan(K))

    @classmethod
    def concatenate(cls, parts):
        """One batch of the batches ``parts``, in order (``method`` the first's, solves averaged)."""
        per = {f: np.concatenate([getattr(p, f) for p in parts]) for f in _PER_SYSTEM}
        sizes = [len(p) for p in parts]
        solves = sum(np.sum(p.evaluations) if np.ndim(p.evaluations) else p.evaluations * k
                     for p, k in zip(parts, sizes))
        return cls(method=parts[0].method, evaluations=int(solves) // max(1, sum(sizes)), **per)

    def put(self, rows, other):
        """Write the batch ``other`` into the systems ``rows`` of this batch (in place)."""
        for f in _PER_SYSTEM:
            getattr(self, f)[rows] = getattr(other, f)

    def to_dict(self):
        """JSON-ready dict of one system's maxima (NaN as None: strict JSON)."""
        number = lambda v: None if np.isnan(v) else float(v)  # noqa: E731
        return {"psi_max": number(self.psi_max), "omega_max": number(self.omega_max),
                "psi_max_upper": number(self.psi_max_upper), "omega_max_upper": number(self.omega_max_upper),
                "tau_psi_max": [number(v) for v in np.asarray(self.tau_psi_max, dtype=float)],
                "tau_omega_max": [number(v) for v in np.asarray(self.tau_omega_max, dtype=float)],
                "method": self.method, "evaluations": int(self.evaluations)}


#: the maxima of a batch are a :class:`Maxima` with a leading axis (the name stays for old code)
MaximaBatch = Maxima
