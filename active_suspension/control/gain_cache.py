# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Steady-state filter gains kept on disk, so that each machine computes a model's gain once.

The sedan's observer gain (:func:`~active_suspension.control.estimators.steady_state_gain`)
takes 200,000 Riccati iterations, about 6 s of CPU here, at every estimator start, in every
process of a study and in every ``suspension simulate`` of the sedan. A gain computed once
is kept in :func:`cache_directory` under a key of everything it is computed from: the
matrices (shapes, types, bytes), the iteration's settings, the compiled code of the
function that computed it (its bytecode, constants and names), :data:`GAIN_VERSION` and
numpy's version. So a changed model, tolerance or algorithm
computes afresh, and a gain read back is the one computed by the same code from the same
inputs (test_observer.py).

A file is read only if it holds a float64 array of the expected shape, finite, whose
SHA-256 is the one stored beside it in the file; anything else (cut short, changed,
another format) is computed again and written anew. A directory that cannot be written
keeps nothing: every process computes the gain, as without a cache.

``ACTIVE_SUSPENSION_CACHE`` names the directory, ``off`` keeps none; unset, it is
``$XDG_CACHE_HOME/active_suspension`` (``~/.cache/active_suspension``).

"""

import hashlib
import os
from pathlib import Path
import tempfile
import zipfile

import numpy as np

#: The environment variable that names the cache directory (``off``: none).
CACHE_VARIABLE = 'ACTIVE_SUSPENSION_CACHE'
#: Part of every key: raise it when what computes a gain changes in a way its own compiled
#: code does not show (a function it calls, a library's behaviour).
GAIN_VERSION = 1


def cache_directory(environment=None):
    """Return the directory gains are kept in (a Path), or None when none is kept."""
    environment = os.environ if environment is None else environment
    chosen = environment.get(CACHE_VARIABLE, '').strip()
    if chosen.lower() == 'off':
        return None
    if chosen:
        return Path(chosen)
    base = environment.get('XDG_CACHE_HOME', '').strip()
    if not os.path.isabs(base):     # unset or relative: ignored, as the XDG spec says
        base = os.path.join(os.path.expanduser('~'), '.cache')
    return Path(base) / 'active_suspension'


def cache_key(function, arrays, settings):
    """Return the key of a gain ``function`` computes from ``arrays`` with ``settings``."""
    digest = hashlib.sha256(f'gain {GAIN_VERSION}'.encode())
    code = function.__code__
    # the bytecode refers to names and constants by index: all three make the code
    for part in (code.co_code, repr(code.co_consts).encode(), repr(code.co_names).encode(),
                 repr(code.co_varnames).encode()):
        digest.update(part)
    digest.update(np.__version__.encode())
    for array in arrays:
        array = np.ascontiguousarray(array)
        digest.update(repr((array.shape, array.dtype.str)).encode())
        digest.update(array.tobytes())
    digest.update(repr(settings).encode())
    return digest.hexdigest()


def _checksum(gain):
    return hashlib.sha256(np.ascontiguousarray(gain).tobytes()).hexdigest()


def _path(directory, key):
    return directory / f'gain-{key}.npz'


def load_gain(directory, key, shape):
    """Return the gain kept under ``key`` if it is whole and of ``shape``, else None."""
    if directory is None:
        return None
    try:
        with np.load(_path(directory, key), allow_pickle=False) as kept:
            gain, check = kept['gain'], str(kept['check'])
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        return None
    if gain.dtype != np.float64 or gain.shape != tuple(shape) or \
            not np.all(np.isfinite(gain)) or _checksum(gain) != check:
        return None
    return gain


def store_gain(directory, key, gain):
    """Keep ``gain`` under ``key`` (written whole, then renamed); False if it cannot be."""
    if directory is None:
        return False
    name = None
    try:
        directory.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=directory, prefix='.gain-', suffix='.npz',
                                         delete=False) as file:
            name = file.name
            np.savez(file, gain=gain, check=np.array(_checksum(gain)))
        os.replace(name, _path(directory, key))
    except OSError:
        if name is not None and os.path.exists(name):
            os.unlink(name)
        return False
    return True
