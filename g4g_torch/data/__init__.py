"""Training data: the grasp-file schema, generation over many objects, the disturbance test of
grasp files, and :class:`GraspDataset`."""
