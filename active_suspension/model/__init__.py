# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""The vehicle plant: its discrete model, physical limits, sensors and parameters."""
