# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The node graph's step protocol in plain Python: what each node waits for, sends and resends.

The rclpy nodes only convert messages and call these objects; tests drive them over an
in-process bus. The protocol is described in docs/architecture.md.

"""
