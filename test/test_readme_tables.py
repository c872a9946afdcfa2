"""The README's result tables are the benchmark files' numbers, not typed ones."""

import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_readme_tables_match_the_benchmark_files() -> None:
    result = subprocess.run([sys.executable, str(ROOT / 'benchmarks' / 'tables.py'), '--check'],
                            capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stderr


def test_every_generated_block_names_its_source() -> None:
    text = (ROOT / 'README.md').read_text()
    blocks = text.split('<!-- BEGIN generated:')[1:]
    assert blocks, 'the README has no generated tables'
    for block in blocks:
        body = block.split('<!-- END generated:')[0]
        if block.startswith('parameters'):
            continue   # generated from the parameter dataclasses
        assert 'Source: `benchmarks/' in body or '_Not measured yet' in body, body[:200]
