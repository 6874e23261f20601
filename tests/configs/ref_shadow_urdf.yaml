# A user's own hand: a reference model from the reference folder, with a minimal point set.
# Used by the tests; they skip when the reference folder is absent.
name: ref_shadow_urdf
model: $G4G_REFERENCE_DIR/hands/shadowhand/urdf/shadow_hand_right.urdf
spheres:
  - {frame: palm, radius: 0.012}
  - {frame: ffproximal, radius: 0.012}
ellipsoids:
  - {frames: [ffproximal, ffmiddle], radius: 0.012}
contacts:
  - {frame: ffmiddle, offset: [0, 0, 0.01], radius: 0.012}
  - {frame: thtip, offset: [0, 0, 0.01], radius: 0.012}
