"""The lab: what works with the robot rather than being it. Trainers and studies on the
geometric world, their figures, the off-line fit's driver, the one-process pipelines
(``pixel_pursuit``, ``pixel_youth``, ``geometric_youth``, ``babble_model``), evaluation over the
bus (``bus_eval``), the bring-up and its report. The services never import from here."""
