# A user's own hand: a reference model from the reference folder, with a minimal point set.
# Used by the tests; they skip when the reference folder is absent.
name: ref_leap_urdf
model: $G4G_REFERENCE_DIR/hands/leaphand/urdf/leap_hand_right.urdf
spheres:
  - {frame: palm_lower, radius: 0.012}
  - {frame: pip, radius: 0.012}
ellipsoids:
  - {frames: [pip, dip], radius: 0.012}
contacts:
  - {frame: dip, offset: [0, 0, 0.01], radius: 0.012}
  - {frame: thumb_tip_head, offset: [0, 0, 0.01], radius: 0.012}
