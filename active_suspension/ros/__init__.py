# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""ROS-side helpers that are not nodes; only nodes/ and ros/ use rclpy (docs/architecture.md)."""
