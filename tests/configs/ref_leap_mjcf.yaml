# A user's own hand: a reference model from the reference folder, with a minimal point set.
# Used by the tests; they skip when the reference folder is absent.
name: ref_leap_mjcf
model: $G4G_REFERENCE_DIR/hands/leaphand/mjcf/right_hand.xml
spheres:
  - {frame: palm, radius: 0.012}
  - {frame: if_px, radius: 0.012}
ellipsoids:
  - {frames: [if_px, if_md], radius: 0.012}
contacts:
  - {frame: if_md, offset: [0, 0, 0.01], radius: 0.012}
  - {frame: th_ds, offset: [0, 0, 0.01], radius: 0.012}
