"""docs/cli.md and docs/streams.md are what the code says now
(`python -m roboinfant.cli.docgen`)."""

import os

import pytest

from roboinfant.cli import docgen

DOCS = os.path.join(__file__.rsplit("/tests/", 1)[0], "docs")


@pytest.mark.parametrize("name", sorted(docgen.pages()))
def test_generated_page_is_current(name):
    with open(os.path.join(DOCS, name), encoding="utf-8") as f:
        on_disk = f.read()
    assert on_disk == docgen.pages()[name], (
        f"docs/{name} is stale: run `.venv/bin/python -m roboinfant.cli.docgen`")


def test_every_subcommand_and_stream_is_documented():
    pages = docgen.pages()
    from roboinfant.cli import build_parser
    for name in docgen._subparsers(build_parser()):
        assert f"## roboinfant {name}\n" in pages["cli.md"]
    from roboinfant import topics
    for s in topics.STREAMS:
        assert f"| `{s.name}` |" in pages["streams.md"]


def test_a_missing_docs_directory_is_one_line(tmp_path, capsys):
    assert docgen.main([str(tmp_path / "nowhere")]) == 1
    assert "no directory" in capsys.readouterr().err
