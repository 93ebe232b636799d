"""The Foxglove layout: the committed file is the generated one, and its panels show the topics
the live view and the export publish."""

import json

from roboinfant.tools.foxglove_layout import layout_json

ROOT = __file__.rsplit("/tests/", 1)[0]


def test_the_layout_file_is_the_generated_one():
    with open(f"{ROOT}/compose/foxglove_layout.json") as fh:
        text = fh.read()
    assert text == layout_json("r0"), "regenerate: python -m roboinfant.tools.foxglove_layout"
    panels = json.dumps(json.loads(text))
    for t in ("/r0/camera", "/r0/camera/flow", "/r0/scene", "/r0/log", "/r0/motor/wheels"):
        assert f'"{t}' in panels
