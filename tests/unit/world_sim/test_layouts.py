"""The parents' rooms: the passing rooms (Fig. 13) show the ball past one obstacle that a
straight drive would hit, with room to go round on either side."""

import numpy as np

from roboinfant.lab.geometric_youth import geometric_youth
from roboinfant.world_sim import envs, layouts


def test_passing_rooms_show_the_ball_and_block_the_straight_way():
    env = envs.load("youth-passing")
    seeds = list(range(40))
    rooms = [layouts.draw(env, s) for s in seeds]
    assert all(len(r.obstacles) == 1 for r in rooms)
    assert rooms[0] == layouts.draw(env, 0) and rooms[0] != rooms[1]  # seeded
    world = geometric_youth("youth-passing")(seeds)
    assert world.observe().found.all()  # the ball shows past the obstacle at the start
    hit = np.zeros(len(seeds), bool)
    for _ in range(400):  # drive straight at the ball's bearing: the obstacle is in the way
        ob = world.observe()
        turn = np.where(ob.found & (ob.x < 150), 5, np.where(ob.found & (ob.x > 170), 1, 0))
        hit |= world.step(turn)
    assert hit.mean() >= 0.7


def test_every_body_sees_the_ball_of_its_rooms_at_the_start(sensorimotor_file):
    """The parents draw each youth room with the ball wholly in view of the body's camera, so
    the operator can point at it (§4.2.1): on a camera tilted 46° (heavy's) a quarter of the
    rooms drawn for today's camera had the ball above the image's top edge (15 of these 60).
    Today's rooms are the same rooms as before the rule."""
    import dataclasses

    from roboinfant.lab import childhood
    from roboinfant.lab.pixel_youth import PixelYouth
    from roboinfant.world_sim.body import Body
    steep = dataclasses.replace(envs.load("youth"), body=Body(camera_height=0.27,
                                                               camera_tilt_deg=46.0,
                                                               focal_px=180.0))
    seeds = list(range(100, 160))
    for env in (steep, dataclasses.replace(envs.load("youth-passing"), body=steep.body)):
        assert all(layouts.ball_in_view(env, layouts.draw(env, s).ball) for s in seeds)
    real = layouts.ball_in_view
    try:  # without the rule: the same seeds, today's camera's rooms
        layouts.ball_in_view = lambda env, ball: True
        blind = [layouts.draw(steep, s) for s in seeds]
        today_then = [layouts.draw(envs.load("youth"), s) for s in seeds]
    finally:
        layouts.ball_in_view = real
    assert sum(not real(steep, r.ball) for r in blind) >= 10  # measured: 15 of 60
    assert today_then == [layouts.draw(envs.load("youth"), s) for s in seeds]
    # through pixels, the operator points at the ball of every room at the start
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        path = f"{d}/steep.toml"
        open(path, "w").write(envs.to_toml(steep))
        seen = PixelYouth(seeds[:12], childhood.wheel_table(), path, sensorimotor_file).seen
    assert all(s.found for s in seen)
