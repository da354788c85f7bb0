# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Steady-state gains kept on disk (``active_suspension.control.gain_cache``).

A gain read back from the cache is the gain the iteration computes (in another process
too); a kept file that is cut short, changed or of another shape is computed again; a
changed model or setting computes afresh; ``off`` keeps nothing. The gain itself is held
to scipy's DARE solution on a system where the recursion converges, so that what is kept
is right, not only the same.

"""

import os
from pathlib import Path
import subprocess
import sys

from active_suspension.control import estimators
from active_suspension.control.gain_cache import (
    cache_directory, cache_key, CACHE_VARIABLE, load_gain, store_gain)
import numpy as np
import pytest
from scipy.linalg import solve_discrete_are

ROOT = Path(__file__).resolve().parents[1]

#: A damped oscillator sampled at 1 kHz, its position measured: the recursion converges.
DT = 1e-3
F = np.array([[1.0, DT], [-40.0 * DT, 1.0 - 0.8 * DT]])
H = np.array([[1.0, 0.0]])
Q = np.diag([1e-8, 1e-6])
R = np.array([[1e-4]])


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """Give the test a cache directory of its own and an empty in-process cache."""
    directory = tmp_path / 'cache'
    monkeypatch.setenv(CACHE_VARIABLE, str(directory))
    monkeypatch.setattr(estimators, '_GAINS', {})
    return directory


def kept_files(directory):
    return sorted(directory.glob('gain-*.npz')) if directory.exists() else []


def test_the_gain_kept_is_the_dare_gain_and_is_read_back_unchanged(cache):
    gain = estimators.steady_state_gain(F, H, Q, R)
    # truth: the filter gain of the DARE's prediction covariance
    P = solve_discrete_are(F.T, H.T, Q, R)
    truth = P @ H.T @ np.linalg.inv(H @ P @ H.T + R)
    np.testing.assert_allclose(gain, truth, rtol=1e-7)
    (path,) = kept_files(cache)
    estimators._GAINS.clear()
    again = estimators.steady_state_gain(F, H, Q, R)
    assert again.tobytes() == gain.tobytes()
    assert kept_files(cache) == [path]                  # read, not written again


def test_another_process_reads_the_same_gain(cache):
    gain = estimators.steady_state_gain(F, H, Q, R)
    (path,) = kept_files(cache)
    os.utime(path, (1.0, 1.0))      # a read leaves the file as it is
    script = (
        'import numpy as np, sys\n'
        'from active_suspension.control import estimators\n'
        'from test_gain_cache import F, H, Q, R\n'
        'sys.stdout.write(estimators.steady_state_gain(F, H, Q, R).tobytes().hex())\n')
    result = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True,
                            cwd=ROOT / 'test', check=True,
                            env=dict(os.environ, **{CACHE_VARIABLE: str(cache)}))
    assert bytes.fromhex(result.stdout) == gain.tobytes()
    assert os.stat(path).st_mtime == 1.0 and kept_files(cache) == [path]


@pytest.mark.parametrize('damage', ['cut', 'changed', 'shape', 'not a file of numpy'])
def test_a_damaged_file_is_computed_again(cache, damage):
    gain = estimators.steady_state_gain(F, H, Q, R)
    (path,) = kept_files(cache)
    data = path.read_bytes()
    if damage == 'cut':
        path.write_bytes(data[:len(data) // 2])
    elif damage == 'changed':
        kept = dict(np.load(path))
        kept['gain'] = kept['gain'] * 2.0           # its checksum no longer fits
        np.savez(path, **kept)
    elif damage == 'shape':
        store_gain(cache, path.stem[len('gain-'):], np.zeros((3, 3)))
    else:
        path.write_text('gain')
    estimators._GAINS.clear()
    again = estimators.steady_state_gain(F, H, Q, R)
    assert again.tobytes() == gain.tobytes()
    np.testing.assert_array_equal(load_gain(cache, path.stem[len('gain-'):], gain.shape), gain)


def test_a_changed_model_or_setting_is_computed_afresh(cache):
    estimators.steady_state_gain(F, H, Q, R)
    other = estimators.steady_state_gain(F, H, Q, 4.0 * R)
    assert len(kept_files(cache)) == 2
    estimators._GAINS.clear()
    coarse = estimators.steady_state_gain(F, H, Q, R, tolerance=1e-3)
    assert len(kept_files(cache)) == 3
    assert not np.array_equal(other, coarse)
    key = cache_key(estimators._iterated_gain, (F, H, Q, R), (1e-11, 200000))
    assert key != cache_key(estimators._iterated_gain, (F, H, Q, R), (1e-11, 100000))
    assert key != cache_key(estimators.steady_state_gain, (F, H, Q, R), (1e-11, 200000))
    assert key != cache_key(estimators._iterated_gain, (F.astype(np.float32), H, Q, R),
                            (1e-11, 200000))
    # the in-process cache tells the settings apart too
    assert estimators.steady_state_gain(F, H, Q, R, tolerance=1e-3) is coarse
    assert estimators.steady_state_gain(F, H, Q, R) is not coarse


def test_code_that_differs_only_in_a_name_it_calls_has_another_key():
    def largest(values):
        return np.max(values)

    def smallest(values):
        return np.min(values)

    assert largest.__code__.co_code == smallest.__code__.co_code
    assert cache_key(largest, (F,), ()) != cache_key(smallest, (F,), ())


def test_off_keeps_nothing_and_an_unwritable_directory_keeps_nothing(tmp_path, monkeypatch):
    monkeypatch.setattr(estimators, '_GAINS', {})
    assert cache_directory({CACHE_VARIABLE: 'off'}) is None
    monkeypatch.setenv(CACHE_VARIABLE, 'off')
    gain = estimators.steady_state_gain(F, H, Q, R)
    blocked = tmp_path / 'file'
    blocked.write_text('not a directory')
    assert store_gain(blocked / 'cache', 'key', gain) is False
    assert list(tmp_path.iterdir()) == [blocked]
    monkeypatch.setattr(estimators, '_GAINS', {})
    monkeypatch.setenv(CACHE_VARIABLE, str(blocked / 'cache'))
    assert estimators.steady_state_gain(F, H, Q, R).tobytes() == gain.tobytes()


def test_the_default_directory_is_the_users_cache():
    assert cache_directory({'XDG_CACHE_HOME': '/x'}) == Path('/x/active_suspension')
    assert cache_directory({}) == Path(os.path.expanduser('~')) / '.cache' / \
        'active_suspension'
    assert cache_directory({CACHE_VARIABLE: '/y'}) == Path('/y')
    assert cache_directory({CACHE_VARIABLE: 'OFF'}) is None
    assert cache_directory({'XDG_CACHE_HOME': 'relative'}) == \
        Path(os.path.expanduser('~')) / '.cache' / 'active_suspension'   # ignored
