# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Run every benchmark ``bench/bench_*.py`` in turn and print its tables (``make bench``).

The soak (``bench_soak.py``, about 20 minutes) is left out: run it on its own.

Each script is loaded from its file and its ``main()`` called with the script as the only
command-line argument, so each runs with its defaults. The exit status is 1 if a benchmark
raised or returned non-zero (a benchmark returns non-zero when its methods disagree).

"""

import importlib.util
from pathlib import Path
import sys
import time
import traceback

BENCH_DIR = Path(__file__).resolve().parent
#: Benchmarks run on their own, not by ``make bench``: the soak takes about 20 minutes.
LEFT_OUT = ('bench_soak.py',)


def benchmark_scripts(directory=BENCH_DIR):
    """Return the ``bench_*.py`` files of ``directory`` but :data:`LEFT_OUT`, by name."""
    return sorted(path for path in directory.glob('bench_*.py') if path.name not in LEFT_OUT)


def run_script(path):
    """Load ``path`` as a module and call its ``main()``; return its exit status."""
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    saved_argv = sys.argv
    sys.argv = [str(path)]
    try:
        spec.loader.exec_module(module)
        status = module.main()
    except Exception:
        traceback.print_exc()
        return 1
    finally:
        sys.argv = saved_argv
    return int(status or 0)


def main():
    """Run every benchmark; return 1 if any failed."""
    failed = []
    for path in benchmark_scripts():
        print(f'# {path.name}\n', flush=True)
        start = time.perf_counter()
        status = run_script(path)
        print(f'\n({path.name}: {time.perf_counter() - start:.1f} s, exit status {status})\n',
              flush=True)
        if status:
            failed.append(path.name)
    if failed:
        print('failed: ' + ', '.join(failed))
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
