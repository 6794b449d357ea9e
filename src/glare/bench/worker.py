"""Child process of ``glare bench``: ``python -m glare.bench.worker JOB RESULT READY``.

Reads a pickled ``(Case, BenchOptions)`` from JOB, applies the memory limit before
anything heavy is imported, imports glare's stages and touches READY (the parent starts
the assembly's clock then), runs :func:`glare.bench.case.run_case`, and writes the
pickled record to RESULT (through a temporary name, so a half-written record is never
read). The exit code is 0 whenever a record was written, whatever the assembly did.
"""

import os
import pickle
import sys

__all__ = ["main"]


def main(argv=None) -> int:
    job, result, ready = (argv or sys.argv[1:])[:3]
    with open(job, "rb") as f:
        case, options = pickle.load(f)
    from .isolation import _limit_memory

    _limit_memory(options.memory_mb)
    # Imported before the clock starts, so no assembly's time includes them: the readers
    # (glare.io imports them on first use) and relation extraction.
    from .. import relations  # noqa: F401
    from ..io import meshes, step  # noqa: F401
    from .case import run_case

    with open(ready, "w"):
        pass
    record = run_case(case, options)
    partial = result + ".part"
    with open(partial, "wb") as f:
        pickle.dump(record, f)
    os.replace(partial, result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
