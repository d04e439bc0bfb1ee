"""Compare the data variables of two result folders' results.nc, study by study.

Used to show that a refactoring changes no result: run the shipped studies with the old and
the new code into OLD/<study> and NEW/<study>, then

    python tests/support/compare_results.py OLD NEW

prints, per study, the number of runs and variables and whether every data variable and
coordinate is identical (bit for bit; NaN equal to NaN). Exit code 1 if any differs.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import xarray as xr


def compare(old: Path, new: Path) -> list[str]:
    """The names of the variables that differ between two results.nc files."""
    with xr.open_dataset(old) as a, xr.open_dataset(new) as b:
        names = sorted(set(a.variables) | set(b.variables))
        return [
            name
            for name in names
            if name not in a.variables
            or name not in b.variables
            or not np.array_equal(
                a[name].values, b[name].values, equal_nan=a[name].dtype.kind == "f"
            )
        ]


def main(old_root: str, new_root: str) -> int:
    failures = 0
    for old in sorted(Path(old_root).glob("*/results.nc")):
        new = Path(new_root) / old.parent.name / "results.nc"
        with xr.open_dataset(old) as ds:
            size, count = ds.sizes["sample"], len(ds.data_vars)
        differing = compare(old, new) if new.is_file() else ["<missing>"]
        failures += bool(differing)
        print(
            f"{old.parent.name:14s} {size:6d} runs {count:3d} variables: "
            + ("identical" if not differing else f"DIFFER in {differing}")
        )
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
