"""Perception: from an episode's frames to point clouds, terrain features and descriptors,
and their (descriptor, CoT) pairs along a walk."""
