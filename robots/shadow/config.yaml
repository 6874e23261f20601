# Shadow Dexterous Hand E3M5 (right): the paper's point set for g4g_torch.
# Point set: generated from the collision geoms of shadow.xml and checked by
# g4g_torch/hand/envelope.py (tests/test_envelope.py). Each capsule is covered by spheres at its end
# points (and where a long capsule is split) and link ellipsoids between them, with foci at the
# segment end points; radius = capsule radius + margin, the segment lengths chosen so that the union
# never dips below the capsule. The palm (a box) is four rows of such capsules across its width,
# meeting 0.3 mm below its faces. Margins: palm 2.27 mm, distal links 1.0 mm, the rest 1.5 mm. So
# the envelope stands at most 2.3 mm outside the collision geometry on the grasping faces and covers
# all of it (within 2 mm; spheres contained in others and primitives whose removal leaves every
# sampled surface point as covered are left out).
name: shadow
model: shadow.xml
base: rh_forearm
spheres:
  # rh_forearm_c
  - {frame: rh_forearm, offset: [0, 0, 0.125], radius: 0.069}
  - {frame: rh_forearm, offset: [0, 0, 0.0675], radius: 0.069}
  # rh_wrist_c
  - {frame: rh_wrist, offset: [0.024, 0, 0.004], radius: 0.017}
  - {frame: rh_wrist, offset: [0.0025, 0, 0.004], radius: 0.017}
  - {frame: rh_wrist, offset: [-0.019, 0, 0.004], radius: 0.017}
  # rh_palm_c
  - {frame: rh_palm, offset: [-0.01257, 0, 0.00743], radius: 0.01327}
  - {frame: rh_palm, offset: [-0.01257, 0, 0.045], radius: 0.01327}
  - {frame: rh_palm, offset: [-0.01257, 0, 0.08257], radius: 0.01327}
  - {frame: rh_palm, offset: [0.00314, 0, 0.00743], radius: 0.01327}
  - {frame: rh_palm, offset: [0.00314, 0, 0.045], radius: 0.01327}
  - {frame: rh_palm, offset: [0.00314, 0, 0.08257], radius: 0.01327}
  - {frame: rh_palm, offset: [0.01886, 0, 0.00743], radius: 0.01327}
  - {frame: rh_palm, offset: [0.01886, 0, 0.045], radius: 0.01327}
  - {frame: rh_palm, offset: [0.01886, 0, 0.08257], radius: 0.01327}
  - {frame: rh_palm, offset: [0.03457, 0, 0.00743], radius: 0.01327}
  - {frame: rh_palm, offset: [0.03457, 0, 0.045], radius: 0.01327}
  - {frame: rh_palm, offset: [0.03457, 0, 0.08257], radius: 0.01327}
  # rh_palm_base_c
  - {frame: rh_palm, offset: [0.027, 0, 0], radius: 0.0165}
  - {frame: rh_palm, offset: [0.001, 0, 0], radius: 0.0165}
  - {frame: rh_palm, offset: [-0.025, 0, 0], radius: 0.0165}
  # rh_ffproximal_c
  - {frame: rh_ffproximal, offset: [0, 0, 0.045], radius: 0.0105}
  - {frame: rh_ffproximal, offset: [0, 0, 0.0225], radius: 0.0105}
  - {frame: rh_ffproximal, offset: [0, 0, 0], radius: 0.0105}
  # rh_ffmiddle_c
  - {frame: rh_ffmiddle, offset: [0, 0, 0.025], radius: 0.0105}
  # rh_ffdistal_c
  - {frame: rh_ffdistal, offset: [0, 0, 0.024], radius: 0.009}
  - {frame: rh_ffdistal, offset: [0, 0, 0.012], radius: 0.009}
  # rh_mfproximal_c
  - {frame: rh_mfproximal, offset: [0, 0, 0.045], radius: 0.0105}
  - {frame: rh_mfproximal, offset: [0, 0, 0.0225], radius: 0.0105}
  - {frame: rh_mfproximal, offset: [0, 0, 0], radius: 0.0105}
  # rh_mfmiddle_c
  - {frame: rh_mfmiddle, offset: [0, 0, 0.025], radius: 0.0105}
  # rh_mfdistal_c
  - {frame: rh_mfdistal, offset: [0, 0, 0.024], radius: 0.009}
  - {frame: rh_mfdistal, offset: [0, 0, 0.012], radius: 0.009}
  # rh_rfproximal_c
  - {frame: rh_rfproximal, offset: [0, 0, 0.045], radius: 0.0105}
  - {frame: rh_rfproximal, offset: [0, 0, 0.0225], radius: 0.0105}
  - {frame: rh_rfproximal, offset: [0, 0, 0], radius: 0.0105}
  # rh_rfmiddle_c
  - {frame: rh_rfmiddle, offset: [0, 0, 0.025], radius: 0.0105}
  # rh_rfdistal_c
  - {frame: rh_rfdistal, offset: [0, 0, 0.024], radius: 0.009}
  - {frame: rh_rfdistal, offset: [0, 0, 0.012], radius: 0.009}
  # rh_lfmetacarpal_c
  - {frame: rh_lfmetacarpal, offset: [0.002, 0, 0.047], radius: 0.013}
  - {frame: rh_lfmetacarpal, offset: [0.002, 0, 0.019], radius: 0.013}
  # rh_lfproximal_c
  - {frame: rh_lfproximal, offset: [0, 0, 0.045], radius: 0.0105}
  - {frame: rh_lfproximal, offset: [0, 0, 0.0225], radius: 0.0105}
  - {frame: rh_lfproximal, offset: [0, 0, 0], radius: 0.0105}
  # rh_lfmiddle_c
  - {frame: rh_lfmiddle, offset: [0, 0, 0.025], radius: 0.0105}
  # rh_lfdistal_c
  - {frame: rh_lfdistal, offset: [0, 0, 0.024], radius: 0.009}
  - {frame: rh_lfdistal, offset: [0, 0, 0.012], radius: 0.009}
  # rh_thbase_c
  - {frame: rh_thbase, offset: [0, 0, 0], radius: 0.0145}
  # rh_thproximal_c
  - {frame: rh_thproximal, offset: [0, 0, 0.038], radius: 0.0135}
  - {frame: rh_thproximal, offset: [0, 0, 0.019], radius: 0.0135}
  # rh_thmiddle_c
  - {frame: rh_thmiddle, offset: [0, 0, 0.032], radius: 0.012}
  - {frame: rh_thmiddle, offset: [0, 0, 0.016], radius: 0.012}
  # rh_thdistal_c
  - {frame: rh_thdistal, offset: [0, 0, 0.0255], radius: 0.0105}
  - {frame: rh_thdistal, offset: [0, 0, 0.01275], radius: 0.0105}
ellipsoids:
  # rh_forearm_c
  - {frames: [rh_forearm, rh_forearm], offsets: [[0, 0, 0.125], [0, 0, 0.0675]], radius: 0.069}
  # rh_wrist_c
  - {frames: [rh_wrist, rh_wrist], offsets: [[0.024, 0, 0.004], [0.0025, 0, 0.004]], radius: 0.017}
  - {frames: [rh_wrist, rh_wrist], offsets: [[0.0025, 0, 0.004], [-0.019, 0, 0.004]], radius: 0.017}
  # rh_palm_c
  - {frames: [rh_palm, rh_palm], offsets: [[-0.01257, 0, 0.00743], [-0.01257, 0, 0.045]], radius: 0.01327}
  - {frames: [rh_palm, rh_palm], offsets: [[-0.01257, 0, 0.045], [-0.01257, 0, 0.08257]], radius: 0.01327}
  - {frames: [rh_palm, rh_palm], offsets: [[0.00314, 0, 0.00743], [0.00314, 0, 0.045]], radius: 0.01327}
  - {frames: [rh_palm, rh_palm], offsets: [[0.00314, 0, 0.045], [0.00314, 0, 0.08257]], radius: 0.01327}
  - {frames: [rh_palm, rh_palm], offsets: [[0.01886, 0, 0.00743], [0.01886, 0, 0.045]], radius: 0.01327}
  - {frames: [rh_palm, rh_palm], offsets: [[0.01886, 0, 0.045], [0.01886, 0, 0.08257]], radius: 0.01327}
  - {frames: [rh_palm, rh_palm], offsets: [[0.03457, 0, 0.00743], [0.03457, 0, 0.045]], radius: 0.01327}
  - {frames: [rh_palm, rh_palm], offsets: [[0.03457, 0, 0.045], [0.03457, 0, 0.08257]], radius: 0.01327}
  # rh_palm_base_c
  - {frames: [rh_palm, rh_palm], offsets: [[0.027, 0, 0], [0.001, 0, 0]], radius: 0.0165}
  - {frames: [rh_palm, rh_palm], offsets: [[0.001, 0, 0], [-0.025, 0, 0]], radius: 0.0165}
  # rh_ffproximal_c
  - {frames: [rh_ffproximal, rh_ffproximal], offsets: [[0, 0, 0.045], [0, 0, 0.0225]], radius: 0.0105}
  - {frames: [rh_ffproximal, rh_ffproximal], offsets: [[0, 0, 0.0225], [0, 0, 0]], radius: 0.0105}
  # rh_ffmiddle_c
  - {frames: [rh_ffmiddle, rh_ffmiddle], offsets: [[0, 0, 0.025], [0, 0, 0]], radius: 0.0105}
  # rh_ffdistal_c
  - {frames: [rh_ffdistal, rh_ffdistal], offsets: [[0, 0, 0.024], [0, 0, 0.012]], radius: 0.009}
  # rh_mfproximal_c
  - {frames: [rh_mfproximal, rh_mfproximal], offsets: [[0, 0, 0.045], [0, 0, 0.0225]], radius: 0.0105}
  - {frames: [rh_mfproximal, rh_mfproximal], offsets: [[0, 0, 0.0225], [0, 0, 0]], radius: 0.0105}
  # rh_mfmiddle_c
  - {frames: [rh_mfmiddle, rh_mfmiddle], offsets: [[0, 0, 0.025], [0, 0, 0]], radius: 0.0105}
  # rh_mfdistal_c
  - {frames: [rh_mfdistal, rh_mfdistal], offsets: [[0, 0, 0.024], [0, 0, 0.012]], radius: 0.009}
  - {frames: [rh_mfdistal, rh_mfdistal], offsets: [[0, 0, 0.012], [0, 0, 0]], radius: 0.009}
  # rh_rfproximal_c
  - {frames: [rh_rfproximal, rh_rfproximal], offsets: [[0, 0, 0.045], [0, 0, 0.0225]], radius: 0.0105}
  - {frames: [rh_rfproximal, rh_rfproximal], offsets: [[0, 0, 0.0225], [0, 0, 0]], radius: 0.0105}
  # rh_rfmiddle_c
  - {frames: [rh_rfmiddle, rh_rfmiddle], offsets: [[0, 0, 0.025], [0, 0, 0]], radius: 0.0105}
  # rh_rfdistal_c
  - {frames: [rh_rfdistal, rh_rfdistal], offsets: [[0, 0, 0.024], [0, 0, 0.012]], radius: 0.009}
  - {frames: [rh_rfdistal, rh_rfdistal], offsets: [[0, 0, 0.012], [0, 0, 0]], radius: 0.009}
  # rh_lfmetacarpal_c
  - {frames: [rh_lfmetacarpal, rh_lfmetacarpal], offsets: [[0.002, 0, 0.047], [0.002, 0, 0.019]], radius: 0.013}
  # rh_lfproximal_c
  - {frames: [rh_lfproximal, rh_lfproximal], offsets: [[0, 0, 0.045], [0, 0, 0.0225]], radius: 0.0105}
  - {frames: [rh_lfproximal, rh_lfproximal], offsets: [[0, 0, 0.0225], [0, 0, 0]], radius: 0.0105}
  # rh_lfmiddle_c
  - {frames: [rh_lfmiddle, rh_lfmiddle], offsets: [[0, 0, 0.025], [0, 0, 0]], radius: 0.0105}
  # rh_lfdistal_c
  - {frames: [rh_lfdistal, rh_lfdistal], offsets: [[0, 0, 0.024], [0, 0, 0.012]], radius: 0.009}
  - {frames: [rh_lfdistal, rh_lfdistal], offsets: [[0, 0, 0.012], [0, 0, 0]], radius: 0.009}
  # rh_thproximal_c
  - {frames: [rh_thproximal, rh_thproximal], offsets: [[0, 0, 0.038], [0, 0, 0.019]], radius: 0.0135}
  - {frames: [rh_thproximal, rh_thproximal], offsets: [[0, 0, 0.019], [0, 0, 0]], radius: 0.0135}
  # rh_thmiddle_c
  - {frames: [rh_thmiddle, rh_thmiddle], offsets: [[0, 0, 0.032], [0, 0, 0.016]], radius: 0.012}
  - {frames: [rh_thmiddle, rh_thmiddle], offsets: [[0, 0, 0.016], [0, 0, 0]], radius: 0.012}
  # rh_thdistal_c
  - {frames: [rh_thdistal, rh_thdistal], offsets: [[0, 0, 0.0255], [0, 0, 0.01275]], radius: 0.0105}
  - {frames: [rh_thdistal, rh_thdistal], offsets: [[0, 0, 0.01275], [0, 0, 0]], radius: 0.0105}
contacts:                     # in the distal pads, near the capsule ends (pad side is -y), 6 mm
                              # (thumb 6.5 mm) below the pad surface; r' reaches 1.9 mm beyond the real
                              # pad (<= 2 mm, tests/test_envelope.py), 0.9 mm beyond the envelope
  - {frame: rh_fftip, offset: [0, -0.002, -0.003], radius: 0.00790}
  - {frame: rh_mftip, offset: [0, -0.002, -0.003], radius: 0.00790}
  - {frame: rh_rftip, offset: [0, -0.002, -0.003], radius: 0.00790}
  - {frame: rh_lftip, offset: [0, -0.002, -0.003], radius: 0.00790}
  - {frame: rh_thtip, offset: [0, -0.003, -0.003], radius: 0.00840}
  # palm touch point (as the official code's palm/finger-base touch points): 5 mm inside the palm
  # face (y = -0.011), in the groove between the palm box's middle rows of primitives (the envelope
  # lies 0.3 mm inside the face there); r' = 6.9 mm reaches 1.9 mm beyond the real face and 2.2 mm
  # beyond the envelope, so J also pulls the palm onto the object (a power grasp)
  - {frame: rh_palm, offset: [0.011, -0.006, 0.05], radius: 0.00690}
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
  # as `g4g robots fit` sets them: flexion joints a fifth of the way closed, abduction at rest, the
  # thumb opposed where its pad faces the other fingers' pads best (THJ4 at its limit, THJ5 0.26);
  # on the validate split this start held 92.5 % ('dro') where the earlier one (THJ5 0.6, THJ4 1.0,
  # fingers 0.2 to 0.3, abduction spread) held 70 % (experiments/shadow_init/)
  joints: {rh_FFJ3: 0.3142, rh_FFJ2: 0.3142, rh_FFJ1: 0.3142, rh_MFJ3: 0.3142, rh_MFJ2: 0.3142, rh_MFJ1: 0.3142, rh_RFJ3: 0.3142, rh_RFJ2: 0.3142, rh_RFJ1: 0.3142, rh_LFJ5: 0.1571, rh_LFJ3: 0.3142, rh_LFJ2: 0.3142, rh_LFJ1: 0.3142, rh_THJ5: 0.2618, rh_THJ4: 1.2217, rh_THJ2: 0.1396, rh_THJ1: 0.3142}
  rotation_window: 3.14159265
  translation_window: 0.05
  standoff: 0.01
spread_joints: [rh_WRJ2, rh_WRJ1]
reference:
  model: hands/shadowhand/mjcf/right_hand.xml
  base: rh_forearm
  joints: {}
