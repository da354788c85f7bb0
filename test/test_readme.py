# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""README and docs/ stay true: generated parameter tables, commands, files and links."""

from pathlib import Path
import re

from active_suspension.docs import parameter_tables, render
import pytest

REPO = Path(__file__).resolve().parents[1]
README = (REPO / 'README.md').read_text()
#: Every page of the documentation, by its path in the repository.
PAGES = {'README.md': README, **{f'docs/{path.name}': path.read_text()
                                 for path in sorted((REPO / 'docs').glob('*.md'))}}
#: The pages the README links, each holding what moved out of it.
LINKED_PAGES = ('docs/architecture.md', 'docs/performance.md', 'docs/faults.md',
                'docs/validation.md', 'docs/networks.md', 'docs/vehicle_stack.md')
#: Lines of the README outside its generated blocks at most: the door stays short.
README_PROSE_LINES = 318
_BLOCK = re.compile(r'<!-- BEGIN params (\S+) -->\n(.*?)<!-- END params \1 -->', re.S)


def test_parameter_tables_are_current():
    assert render(README) == README, 'README parameter tables drifted: run `suspension readme`'


@pytest.mark.parametrize('node', parameter_tables())
def test_every_parameter_is_documented(node):
    block = README.split(f'<!-- BEGIN params {node} -->')[1].split('<!-- END params')[0]
    for param in parameter_tables()[node]:
        assert f'| `{param.name}` |' in block


def test_render_refuses_a_readme_without_the_markers():
    with pytest.raises(ValueError, match='README has no block <!-- BEGIN params'):
        render('no tables here')


def outside_generated_blocks(text):
    """Return ``[(line number, line)]`` of ``text`` outside its generated blocks."""
    lines, inside = [], False
    for number, line in enumerate(text.splitlines(), 1):
        if line.startswith('<!-- BEGIN params '):
            inside = True
        elif line.startswith('<!-- END params '):
            inside = False
        elif not inside:
            lines.append((number, line))
    return lines


def repeats_of_generated_blocks(text, generated=README):
    """
    Return the lines of ``text`` outside the generated blocks that repeat what they hold.

    A line identical to a generated one (but a table's separator row), or a table row whose
    first cell names a parameter of a node's table (as the generated rows do: `` `name` ``).

    """
    parameters = {param.name for table in parameter_tables().values() for param in table}
    generated_lines = {line for _, block in _BLOCK.findall(generated)
                       for line in block.splitlines() if not re.fullmatch(r'[|:\s-]*', line)}
    found = []
    for number, line in outside_generated_blocks(text):
        first = line.strip().strip('|').split('|')[0].strip() if line.startswith('|') else ''
        if line in generated_lines or (re.fullmatch(r'`[\w.]+`', first) and
                                       first.strip('`') in parameters):
            found.append(f'{number}: {line[:80]}')
    return found


@pytest.mark.parametrize('page', PAGES)
def test_no_text_outside_the_generated_blocks_repeats_them(page):
    found = repeats_of_generated_blocks(PAGES[page])
    assert not found, f'{page} repeats its parameter tables outside the generated blocks ' \
        '(they are generated: `suspension readme`):\n' + '\n'.join(found)


def test_a_stray_parameter_row_is_caught():
    row = '| `preview.lead` | float | `0.0` | [0, 1] | yes | lead [s] |'
    tail = README.split('<!-- END params suspension_controller -->')[1]
    assert repeats_of_generated_blocks(tail.replace('\n', f'\n\n{row}\n', 1))
    copied = next(line for line in README.splitlines() if line.startswith('| `law` |'))
    assert repeats_of_generated_blocks(f'text\n{copied}\n')
    assert not repeats_of_generated_blocks('| method | wall time |\n|---|---|---|---|---|---|\n'
                                           '| `speed` of light | c |\n')


@pytest.mark.parametrize('page', PAGES)
def test_files_named_exist(page):
    text, base = PAGES[page], (REPO / page).parent
    for name in re.findall(r'`((?:config|docs|bench|test)/[\w./-]+)`', text):
        assert (REPO / name).exists(), name
    for name in re.findall(r'\b(test_\w+\.py)\b', text):
        assert any((REPO / 'test').rglob(name)), name
    for target in re.findall(r'\]\(([^)#\s]+)(?:#[^)]*)?\)', text):
        if not re.match(r'\w+://', target):
            assert (base / target).exists(), target


@pytest.mark.parametrize('page', PAGES)
def test_links_to_sections_find_them(page):
    for target, anchor in re.findall(r'\]\(([^)#\s]*)#([^)]+)\)', PAGES[page]):
        linked = PAGES[str(((REPO / page).parent / target).resolve().relative_to(REPO))] \
            if target else PAGES[page]
        anchors = {re.sub(r'[^\w -]', '', heading).strip().lower().replace(' ', '-')
                   for heading in re.findall(r'^#+ (.*)$', linked, re.M)}
        assert anchor in anchors, f'{page}: #{anchor} is no heading of {target or page}'


def test_the_readme_is_a_door():
    for page in LINKED_PAGES:
        assert f']({page}' in README, f'README does not link {page}'
    prose = outside_generated_blocks(README)
    assert len(prose) <= README_PROSE_LINES, \
        f'README has {len(prose)} lines besides its parameter tables: move detail to docs/'


def test_the_two_commands_come_first():
    first_block = README.split('```')[1]
    assert 'make demo' in first_block and 'make test' in first_block
    makefile = (REPO / 'Makefile').read_text()
    assert re.search(r'^test: ', makefile, re.M) and re.search(r'^demo: ', makefile, re.M)
    assert 'make test' in (REPO / '.ci' / 'run').read_text()
