# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""Health levels of a node's ``/diagnostics`` status, as diagnostic_msgs numbers them."""

#: ``diagnostic_msgs/DiagnosticStatus`` levels (the nodes send them as that message's bytes).
OK, WARN, ERROR, STALE = 0, 1, 2, 3
