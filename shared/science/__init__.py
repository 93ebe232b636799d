"""The robot's shared science: the actions, egomotion from babyhood's model, the obstacle memory,
the curriculum."""
