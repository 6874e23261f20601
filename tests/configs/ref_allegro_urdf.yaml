# A user's own hand: a reference model from the reference folder, with a minimal point set.
# Used by the tests; they skip when the reference folder is absent.
name: ref_allegro_urdf
model: $G4G_REFERENCE_DIR/hands/allegro/urdf/allegro_hand_right.urdf
spheres:
  - {frame: palm, radius: 0.012}
  - {frame: link_1.0, radius: 0.012}
ellipsoids:
  - {frames: [link_1.0, link_2.0], radius: 0.012}
contacts:
  - {frame: link_2.0, offset: [0, 0, 0.01], radius: 0.012}
  - {frame: link_15.0_tip, offset: [0, 0, 0.01], radius: 0.012}
