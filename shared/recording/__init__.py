"""Recording: the MCAP writer and reader, the recorder, replay, salvage, video and the exports
(Foxglove, ROS 2)."""
