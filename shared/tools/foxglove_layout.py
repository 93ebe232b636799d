"""The Foxglove layout of a run (``compose/foxglove_layout.json`` is ``layout("r0")``): the robot's
eye with the flow, target and obstacle annotations; the top view from sim/truth; the wheel
commands, the behaviour in control, and the world's events. Built with foxglove-sdk's layouts."""

from __future__ import annotations

import json

from foxglove import layouts as fl

from roboinfant.tools.foxglove_view import topic


def layout(robot: str = "r0") -> fl.Layout:
    """The layout for ``robot``'s topics as ``foxglove_view`` names them."""
    t = lambda name: topic(robot, name)  # noqa: E731
    eye = fl.ImagePanel(title="robot's eye: flow (green), target (yellow), obstacles (red)",
                        config=fl.ImageConfig(image_mode=fl.ImageModeConfig(
                            image_topic=t("camera"),
                            annotations={t(n): fl.ImageAnnotationSettings(visible=True)
                                         for n in ("camera/flow", "camera/target",
                                                   "camera/obstacles")})))
    top = fl.ThreeDeePanel(title="top view (sim/truth)", config=fl.ThreeDeeConfig(
        follow_tf="world",
        camera_state=fl.ThreeDeeCameraState(perspective=False, distance=3.0, phi=0.0,
                                            theta_offset=0.0, target=(0.4, 0.0, 0.0)),
        topics={t("scene"): fl.BaseRendererSceneUpdateTopicSettings(visible=True)}))
    wheels = fl.PlotPanel(title="wheel commands (motor/wheels)", config=fl.PlotConfig(paths=[
        fl.PlotSeries(value=f"{t('motor/wheels')}.omega_r", label="omega_r", enabled=True),
        fl.PlotSeries(value=f"{t('motor/wheels')}.omega_l", label="omega_l", enabled=True)]))
    control = fl.StateTransitionsPanel(title="behaviour in control (arbiter/action)",
                                       config=fl.StateTransitionsConfig(paths=[
                                           fl.StateTransitionsSeries(
                                               value=f"{t('arbiter/action')}.source",
                                               label="source", enabled=True)]))
    events = fl.LogPanel(title="world events", config=fl.LogConfig(topic_to_render=t("log")))

    def split(direction: str, *parts: tuple[float, object]) -> fl.SplitContainer:
        return fl.SplitContainer(direction=direction, items=[
            fl.SplitItem(proportion=p, content=c) for p, c in parts])

    return fl.Layout(content=split(
        "column",
        (0.62, split("row", (0.55, eye), (0.45, top))),
        (0.38, split("row", (0.4, wheels), (0.3, control), (0.3, events)))))


def layout_json(robot: str = "r0") -> str:
    """The layout as the JSON Foxglove imports (Layouts -> Import from file), indented."""
    return json.dumps(json.loads(layout(robot).to_json()), indent=2) + "\n"


# python -m roboinfant.tools.foxglove_layout > compose/foxglove_layout.json
if __name__ == "__main__":
    print(layout_json(), end="")
