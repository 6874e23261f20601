# A user's own hand: a reference model from the reference folder, with a minimal point set.
# Used by the tests; they skip when the reference folder is absent.
name: ref_barrett_urdf
model: $G4G_REFERENCE_DIR/hands/barrett/urdf/bhand_model.urdf
spheres:
  - {frame: base_link, radius: 0.012}
  - {frame: finger_1_prox_link, radius: 0.012}
ellipsoids:
  - {frames: [finger_1_prox_link, finger_1_med_liink], radius: 0.012}
contacts:
  - {frame: finger_1_med_liink, offset: [0, 0, 0.01], radius: 0.012}
  - {frame: finger_3_dist_link, offset: [0, 0, 0.01], radius: 0.012}
