# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Reports of runs: bags and offline runs in, numbers and the seed paper's figures out.

* :mod:`.runs`: the inputs (bags, offline run directories, delay sweeps) in one shape;
* :mod:`.bag`: a rosbag2 bag of the node graph into a run's columns, loop latency (below
  :mod:`.runs`; CDR is decoded by :mod:`active_suspension.ros.deserialize`);
* :mod:`.metrics`: a run's measures, :func:`active_suspension.metrics.summary.summarize` as
  for ``suspension simulate``, and the comparison of an active run with a passive one;
* :mod:`.figures`: the paper's Figs. 6-9 and the delay sweep (matplotlib);
* :mod:`.document`: ``report.md`` and ``metrics.json``.

Nothing here imports rclpy when imported (``suspension report`` runs without ROS).

"""
