# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Design studies: a scenario file and what varies, run in batches on Dask, one table out.

* :mod:`.spec`: what varies (``--vary`` texts, a study file), the points, each validated
  against the nodes' parameter tables before anything runs, and each point's key;
* :mod:`.results`: a run's summary as a table row; the study directory (the batch files
  keyed by point, the final table in Parquet and CSV, the time series when asked);
* :mod:`.runner`: the points in batches on a Dask cluster (local by default, or a
  scheduler's address), each batch written as it completes, resumable;
* :mod:`.figures` and :mod:`.document`: the figures and ``report.md`` of a study.

"""
