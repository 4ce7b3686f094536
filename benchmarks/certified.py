"""How much of a reproduction's scenario 2 sweeps is certified: the gaps of the upper bounds.

For each scenario 2 sweep CSV of a ``frictionwrench reproduce`` output folder: the share of
configurations whose certified upper bound lies within ``1e-9`` (relative) of the value
(``Psi_max`` and ``Omega_max`` certified exact) and the median and largest gap
``(upper - value) / value``. Run: ``python benchmarks/certified.py [DIR]`` (default
``frictionwrench-reproduction``; ``frictionwrench reproduce --out DIR`` first). Prints only.
"""

import sys
from pathlib import Path

import numpy as np

from frictionwrench.studies import read_sweep


def main():
    folder = Path(sys.argv[1] if len(sys.argv) > 1 else "frictionwrench-reproduction")
    print(f"Scenario 2 sweeps of {folder}: certified share (gap <= 1e-9), median and largest gap")
    print("| sweep | configurations | metric | certified | median gap | largest gap |")
    print("|---|---|---|---|---|---|")
    for path in sorted((folder / "sweeps").glob("*_scenario2.csv")):
        cols = read_sweep(path)
        for metric in ("psi_max", "omega_max"):
            value, upper = cols[f"{metric}_W_per_s"], cols[f"{metric}_upper_W_per_s"]
            if np.all(np.isnan(value)):
                print(f"| {path.stem} | {len(value)} | {metric} | not computed | - | - |")
                continue
            gap = (upper - value) / value
            print(f"| {path.stem} | {len(value)} | {metric} | {100 * np.mean(gap <= 1e-9):.0f}% | "
                  f"{np.median(gap):.1e} | {gap.max():.1e} |")


if __name__ == "__main__":
    main()
