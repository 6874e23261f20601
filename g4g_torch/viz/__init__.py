"""Pictures: headless drawings of hands and grasps, and TensorBoard logging of the game."""
