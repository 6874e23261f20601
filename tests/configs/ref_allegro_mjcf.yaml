# A user's own hand: a reference model from the reference folder, with a minimal point set.
# Used by the tests; they skip when the reference folder is absent.
name: ref_allegro_mjcf
model: $G4G_REFERENCE_DIR/hands/allegro/mjcf/right_hand.xml
spheres:
  - {frame: palm, radius: 0.012}
  - {frame: ff_proximal, radius: 0.012}
ellipsoids:
  - {frames: [ff_proximal, ff_medial], radius: 0.012}
contacts:
  - {frame: ff_medial, offset: [0, 0, 0.01], radius: 0.012}
  - {frame: th_tip, offset: [0, 0, 0.01], radius: 0.012}
