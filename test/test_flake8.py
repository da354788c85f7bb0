# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Code style of the package as ament_flake8 checks it in a ROS 2 build farm.

The ament configuration: 99 columns, single quotes, Google import order, flake8-docstrings,
flake8-builtins and flake8-comprehensions. Checked: the Python package, its tests, benchmarks,
launch files and ``setup.py`` (what ``ament_flake8 .`` in the package directory would check).

It runs in a process of its own: flake8 checks files in worker processes it forks, and a
fork of a pytest worker that an rclpy test left with threads can hang on a lock one of them
held (seen: test_contract, then this, waited for its timeout).

"""

from pathlib import Path
import subprocess
import sys


REPO_ROOT = Path(__file__).resolve().parents[1]
LINTED_PATHS = ('active_suspension', 'test', 'bench', 'launch', 'setup.py')


def test_flake8():
    # ament_flake8 looks for AMENT_IGNORE markers and hidden folders under the working
    # directory, so run it from the package root whatever directory pytest was started in.
    linted = [path for path in LINTED_PATHS if (REPO_ROOT / path).exists()]
    assert 'active_suspension' in linted, 'package directory not found in %s' % REPO_ROOT
    result = subprocess.run([sys.executable, '-m', 'ament_flake8.main', *linted],
                            cwd=REPO_ROOT, capture_output=True, text=True, timeout=240)
    assert result.returncode == 0, \
        'code style errors / warnings:\n' + result.stdout + result.stderr
