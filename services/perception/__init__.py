"""Perception: from Kinect frames to tracked objects and the thesis's feature vector."""
