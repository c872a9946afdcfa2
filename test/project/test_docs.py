"""The README and docs/: generated tables equal to their files, links that lead somewhere.

The result tables are the stamped benchmark files' numbers (benchmarks/results/), the
parameter tables the parameter declarations', never typed ones; the README stays a front
door, and the documents say what is measured now, not how it came to be.
"""

import pathlib
import re
from typing import List

from benchmarks import tables
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DOCUMENTS = tables.documents()
#: [text](target) and ![alt](target); the target ends at the first space or ')'
LINK = re.compile(r'!?\[[^\]]*\]\(([^)\s]+)\)')
#: words of a changelog, not of a document: what was measured before, in which stage
HISTORY = re.compile(r'before this|this stage|previous stage|the run before|this session'
                     r'|\bwas \S+, now\b|\(now:|, now \d', re.I)


def _names(path: pathlib.Path) -> str:
    return str(path.relative_to(ROOT))


def test_the_documents_are_the_readme_and_docs() -> None:
    names = [_names(p) for p in DOCUMENTS]
    assert names[0] == 'README.md'
    assert {'docs/results.md', 'docs/robustness.md', 'docs/beyond_the_paper.md',
            'docs/campaigns.md', 'docs/parameters.md', 'docs/interfaces.md',
            'docs/paper_notes.md'} <= set(names)


@pytest.mark.parametrize('path', DOCUMENTS, ids=_names)
def test_generated_tables_match_their_files(path: pathlib.Path) -> None:
    text = path.read_text()
    assert tables.render(text, tables.TABLES) == text, (
        f'{_names(path)}: run python -m benchmarks.tables')


def test_the_check_command_agrees() -> None:
    assert tables.main(['--check']) == 0


def test_every_generator_has_a_block_and_every_block_names_its_source() -> None:
    used: List[str] = []
    for path in DOCUMENTS:
        for match in tables.BLOCK.finditer(path.read_text()):
            name, body = match.group('name'), match.group(3)
            used.append(name)
            if name != 'parameters':   # generated from the parameter declarations
                assert (('Source: `benchmarks/results/' in body
                         and 'Re-measure: `python -m benchmarks.' in body)
                        or '_Not measured yet' in body), (name, body[:200])
    assert sorted(used) == sorted(tables.TABLES), 'a table is generated twice or never'


def test_a_block_without_a_generator_is_an_error() -> None:
    with pytest.raises(KeyError, match='nonsense'):
        tables.render('<!-- BEGIN generated:nonsense -->\nx\n<!-- END generated:nonsense -->',
                      tables.TABLES)


def test_a_stale_table_is_found() -> None:
    text = (ROOT / 'docs' / 'robustness.md').read_text()
    block = tables.BLOCK.search(text)
    stale = text[:block.end(1)] + '| typed | by hand |\n' + text[block.start(4):]
    assert tables.render(stale, tables.TABLES) == text


def test_every_parameter_is_in_the_parameter_tables() -> None:
    from vfo_avoid_ros.app.docs import node_parameter_sets

    text = (ROOT / 'docs' / 'parameters.md').read_text()
    for node, classes in node_parameter_sets():
        assert f'## `{node}`' in text
        for cls in classes:
            for field in cls.__dataclass_fields__.values():
                if field.init:
                    assert f'| `{field.name}` |' in text, (node, field.name)


@pytest.mark.parametrize('path', DOCUMENTS, ids=_names)
def test_every_relative_link_leads_to_a_file(path: pathlib.Path) -> None:
    targets = LINK.findall(path.read_text())
    for target in targets:
        if re.match(r'[a-z]+:', target) or target.startswith('#'):
            continue
        file = (path.parent / target.split('#')[0]).resolve()
        assert file.exists(), f'{_names(path)} links to {target}, which does not exist'


def test_the_docs_are_linked_from_the_readme() -> None:
    readme = (ROOT / 'README.md').read_text()
    for path in DOCUMENTS[1:]:
        assert f'({_names(path)})' in readme, _names(path)


@pytest.mark.parametrize('path', DOCUMENTS, ids=_names)
def test_no_stage_history(path: pathlib.Path) -> None:
    found = [m.group(0) for m in HISTORY.finditer(path.read_text())]
    assert not found, f'{_names(path)}: {found}'


def test_the_readme_is_a_front_door() -> None:
    text = (ROOT / 'README.md').read_text()
    assert len(text.splitlines()) <= 300
    headings = re.findall(r'^## (.+)$', text, re.M)
    for heading in ('Quickstart', 'What it is', 'Running on a robot', 'Interfaces in brief',
                    'Architecture', 'Where to read more'):
        assert heading in headings, heading
    quickstart = text.split('## Quickstart\n', 1)[1]
    first_block = re.search(r'```\n(.*?)```', quickstart, re.S).group(1)
    assert first_block == 'make experiment\nmake test\n'


def test_the_architecture_table_names_every_room() -> None:
    text = (ROOT / 'README.md').read_text().split('## Architecture', 1)[1]
    rooms = sorted(p.name for p in (ROOT / 'vfo_avoid_ros').iterdir()
                   if (p / '__init__.py').exists())
    for room in rooms:
        assert f'| `vfo_avoid_ros/{room}/` |' in text, room
