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
