# A user's own hand: a reference model from the reference folder, with a minimal point set.
# Used by the tests; they skip when the reference folder is absent.
name: ref_shadow_mjcf
model: $G4G_REFERENCE_DIR/hands/shadowhand/mjcf/right_hand.xml
spheres:
  - {frame: rh_palm, radius: 0.012}
  - {frame: rh_ffproximal, radius: 0.012}
ellipsoids:
  - {frames: [rh_ffproximal, rh_ffmiddle], radius: 0.012}
contacts:
  - {frame: rh_ffmiddle, offset: [0, 0, 0.01], radius: 0.012}
  - {frame: rh_thdistal, offset: [0, 0, 0.01], radius: 0.012}
