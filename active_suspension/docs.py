# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The README's generated parts: the parameter table of every node.

Each table sits between ``<!-- BEGIN params NODE -->`` and ``<!-- END params NODE -->`` in
README.md; ``suspension readme`` rewrites them from the parameter tables and
``suspension readme --check`` (and a test) fails when README has drifted.

"""

import re

from active_suspension import contract


def parameter_tables():
    """Return the parameter table of every node, by node name (from the contract)."""
    return contract.parameter_tables()


def _pattern(node):
    return re.compile(rf'(<!-- BEGIN params {node} -->\n)(.*?)(<!-- END params {node} -->)',
                      re.S)


def render(text):
    """
    Return ``text`` with every generated block brought up to date.

    Raises
    ------
    ValueError
        When a node's block markers are missing.

    """
    for node, table in parameter_tables().items():
        pattern = _pattern(node)
        if not pattern.search(text):
            raise ValueError(f'README has no block <!-- BEGIN params {node} --> ... '
                             f'<!-- END params {node} -->')
        text = pattern.sub(lambda m: m.group(1) + table.markdown() + '\n' + m.group(3), text)
    return text
