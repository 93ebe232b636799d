"""A real camera in world_sim's place: frames from OpenCV's ``VideoCapture`` on
``camera/frame``."""
