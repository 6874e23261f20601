# Shadow Dexterous Hand E3M5 (right): the paper's point set for g4g_torch.
# Spheres sit at the joint frames and fingertip sites; ellipsoids span the phalanges (foci at
# consecutive joint frames) and cover the forearm, wrist, palm and little-finger metacarpal
# (foci given as offsets in the body frame). Contact points sit in the fingertip pads.
# Radii follow the official code (0.013 / 0.011 / 0.009, touch 0.012), adapted to the links.
name: shadow
model: shadow.xml
base: rh_forearm
spheres:
  - {frame: rh_ffknuckle, offset: [0, 0, 0], radius: 0.0125}
  - {frame: rh_ffmiddle, offset: [0, 0, 0], radius: 0.0117}
  - {frame: rh_ffdistal, offset: [0, 0, 0], radius: 0.0108}
  - {frame: rh_fftip, offset: [0, 0, 0], radius: 0.0096}
  - {frame: rh_mfknuckle, offset: [0, 0, 0], radius: 0.0125}
  - {frame: rh_mfmiddle, offset: [0, 0, 0], radius: 0.0117}
  - {frame: rh_mfdistal, offset: [0, 0, 0], radius: 0.0108}
  - {frame: rh_mftip, offset: [0, 0, 0], radius: 0.0096}
  - {frame: rh_rfknuckle, offset: [0, 0, 0], radius: 0.0125}
  - {frame: rh_rfmiddle, offset: [0, 0, 0], radius: 0.0117}
  - {frame: rh_rfdistal, offset: [0, 0, 0], radius: 0.0108}
  - {frame: rh_rftip, offset: [0, 0, 0], radius: 0.0096}
  - {frame: rh_lfknuckle, offset: [0, 0, 0], radius: 0.0125}
  - {frame: rh_lfmiddle, offset: [0, 0, 0], radius: 0.0117}
  - {frame: rh_lfdistal, offset: [0, 0, 0], radius: 0.0108}
  - {frame: rh_lftip, offset: [0, 0, 0], radius: 0.0096}
  - {frame: rh_thbase, offset: [0, 0, 0], radius: 0.0156}
  - {frame: rh_thhub, offset: [0, 0, 0], radius: 0.015}
  - {frame: rh_thdistal, offset: [0, 0, 0], radius: 0.0131}
  - {frame: rh_thtip, offset: [0, 0, 0], radius: 0.0109}
ellipsoids:
  - {frames: [rh_forearm, rh_forearm], offsets: [[0, 0, 0.02495], [0, 0, 0.16755]], radius: 0.0755}
  - {frames: [rh_wrist, rh_wrist], offsets: [[-0.0329, 0, 0.004], [0.0379, 0, 0.004]], radius: 0.0201}
  - {frames: [rh_palm, rh_palm], offsets: [[-0.01225, 0, -0.02], [-0.01225, 0, 0.105]], radius: 0.016}
  - {frames: [rh_palm, rh_palm], offsets: [[0.00325, 0, -0.02], [0.00325, 0, 0.105]], radius: 0.016}
  - {frames: [rh_palm, rh_palm], offsets: [[0.01875, 0, -0.02], [0.01875, 0, 0.105]], radius: 0.016}
  - {frames: [rh_palm, rh_palm], offsets: [[0.03425, 0, -0.02], [0.03425, 0, 0.105]], radius: 0.016}
  - {frames: [rh_palm, rh_palm], offsets: [[-0.0385, 0, 0], [0.0405, 0, 0]], radius: 0.0205}
  - {frames: [rh_ffproximal, rh_ffmiddle], radius: 0.0108}
  - {frames: [rh_ffmiddle, rh_ffdistal], radius: 0.0099}
  - {frames: [rh_ffdistal, rh_fftip], radius: 0.0088}
  - {frames: [rh_mfproximal, rh_mfmiddle], radius: 0.0108}
  - {frames: [rh_mfmiddle, rh_mfdistal], radius: 0.0099}
  - {frames: [rh_mfdistal, rh_mftip], radius: 0.0088}
  - {frames: [rh_rfproximal, rh_rfmiddle], radius: 0.0108}
  - {frames: [rh_rfmiddle, rh_rfdistal], radius: 0.0099}
  - {frames: [rh_rfdistal, rh_rftip], radius: 0.0088}
  - {frames: [rh_lfproximal, rh_lfmiddle], radius: 0.0108}
  - {frames: [rh_lfmiddle, rh_lfdistal], radius: 0.0099}
  - {frames: [rh_lfdistal, rh_lftip], radius: 0.0088}
  - {frames: [rh_lfmetacarpal, rh_lfmetacarpal], offsets: [[0.002, 0, 0.0086], [0.002, 0, 0.0574]], radius: 0.0146}
  - {frames: [rh_thproximal, rh_thhub], radius: 0.0138}
  - {frames: [rh_thmiddle, rh_thdistal], radius: 0.0121}
  - {frames: [rh_thdistal, rh_thtip], radius: 0.0109}
contacts:                     # in the distal pads, near the capsule ends (pad side is -y); r'
                              # reaches 3 mm beyond the pad surface
  - {frame: rh_fftip, offset: [0, -0.002, -0.003], radius: 0.0105}
  - {frame: rh_mftip, offset: [0, -0.002, -0.003], radius: 0.0105}
  - {frame: rh_rftip, offset: [0, -0.002, -0.003], radius: 0.0105}
  - {frame: rh_lftip, offset: [0, -0.002, -0.003], radius: 0.0105}
  - {frame: rh_thtip, offset: [0, -0.003, -0.003], radius: 0.011}
  # palm touch point (as the official code's palm/finger-base touch points): 5 mm inside the palm
  # face, r' reaches 3 mm beyond it, so J also pulls the palm onto the object (a power grasp)
  - {frame: rh_palm, offset: [0.011, -0.0089, 0.05], radius: 0.008}
self_collision:
  exclude:
    - [rh_ffknuckle, rh_mfknuckle]
    - [rh_mfknuckle, rh_rfknuckle]
    - [rh_rfknuckle, rh_lfknuckle]
    - [rh_ffproximal, rh_mfknuckle]
    - [rh_mfproximal, rh_ffknuckle]
    - [rh_mfproximal, rh_rfknuckle]
    - [rh_rfproximal, rh_mfknuckle]
    - [rh_rfproximal, rh_lfknuckle]
    - [rh_lfproximal, rh_rfknuckle]
    - [rh_palm, rh_ffproximal]
    - [rh_palm, rh_mfproximal]
    - [rh_palm, rh_rfproximal]
    - [rh_palm, rh_lfproximal]
    - [rh_palm, rh_lfknuckle]
    - [rh_palm, rh_thproximal]
    - [rh_palm, rh_thhub]
    - [rh_lfmetacarpal, rh_lfproximal]
    - [rh_lfmetacarpal, rh_rfknuckle]
    - [rh_lfmetacarpal, rh_rfproximal]
    - [rh_thproximal, rh_thmiddle]
palm:
  frame: rh_palm
  offset: [0.011, -0.011, 0.05]   # centre of the palm face
  axes: [x, z, -y]               # across the palm on PCA 1, finger direction on PCA 2, palm normal on PCA 3
  approach: -y                   # the palm faces -y; the fingers close towards it
init:
  joints: {rh_FFJ4: -0.1, rh_FFJ3: 0.3, rh_FFJ2: 0.3, rh_FFJ1: 0.2, rh_MFJ4: 0, rh_MFJ3: 0.3, rh_MFJ2: 0.3, rh_MFJ1: 0.2, rh_RFJ4: -0.1, rh_RFJ3: 0.3, rh_RFJ2: 0.3, rh_RFJ1: 0.2, rh_LFJ5: 0.1, rh_LFJ4: -0.2, rh_LFJ3: 0.3, rh_LFJ2: 0.3, rh_LFJ1: 0.2, rh_THJ5: 0.6, rh_THJ4: 1, rh_THJ3: 0, rh_THJ2: 0, rh_THJ1: 0.2}
  rotation_window: 3.14159265
  translation_window: 0.05
  standoff: 0.01
spread_joints: [rh_WRJ2, rh_WRJ1]
reference:
  model: hands/shadowhand/mjcf/right_hand.xml
  base: rh_forearm
  joints: {}
