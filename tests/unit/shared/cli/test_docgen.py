"""docs/cli.md, docs/streams.md and the README's stream diagram are what the code says now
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
    from roboinfant.messages import topics
    for s in topics.STREAMS:
        assert f"| `{s.name}` |" in pages["streams.md"]


def test_a_missing_docs_directory_is_one_line(tmp_path, capsys):
    assert docgen.main([str(tmp_path / "nowhere")]) == 1
    assert "no directory" in capsys.readouterr().err


def test_the_readme_diagram_is_the_stream_tables():
    with open(os.path.join(os.path.dirname(DOCS), "README.md"), encoding="utf-8") as f:
        text = f.read()
    assert docgen.readme_with_diagram(text) == text, (
        "README.md's stream diagram is stale: run `.venv/bin/python -m roboinfant.cli.docgen`")
    from roboinfant.messages import topics
    diagram = docgen.stream_diagram()
    for s in topics.STREAMS:  # every data stream on an arrow from its publisher
        if s.kind == "data":
            assert s.name in diagram, s.name
            for reader in s.subscribers:
                assert any(ln.lstrip().startswith(s.publisher) and s.name in ln
                           and reader in ln.split("-->")[-1] for ln in diagram.splitlines())
    assert "motor/wheels" not in next(ln for ln in diagram.splitlines() if "--> tracker" in ln)


def test_a_new_reader_in_the_table_is_a_new_arrow(monkeypatch):
    import dataclasses

    from roboinfant.messages import topics
    rows = tuple(dataclasses.replace(s, subscribers=(*s.subscribers, "tracker"))
                 if s.name == "sim/event" else s for s in topics.STREAMS)
    monkeypatch.setattr(topics, "STREAMS", rows)
    assert '-- "camera/frame, sim/event" --> tracker' in docgen.stream_diagram()
    with pytest.raises(ValueError, match="no stream diagram markers"):
        docgen.readme_with_diagram("# a README without one\n")
