"""Data: the dataset format and its episode reader, recipes, generation, ROS bags, and the
energy labels (CoT) every episode carries."""
