# Point set fitted by `g4g robots fit shadow.xml` to the model's collision geometry.
# Schema: robots/README.md (installed as g4g_torch/robots/README.md). Check it with
# `g4g robots check THIS.yaml`; edit freely, the fit is a starting point.
name: shadow_fitted
model: ../../../../../robots/shadow/shadow.xml
base: rh_forearm
spheres:                      # joint spheres at the hinges, one in each fingertip, round parts
  - {frame: rh_forearm, offset: [0.0, 0.0, 0.125], radius: 0.0687}   # capsules
  - {frame: rh_forearm, offset: [0.0, 0.0, 0.09625], radius: 0.0687}   # capsules
  - {frame: rh_forearm, offset: [0.0, 0.0, 0.0675], radius: 0.0687}   # capsules
  - {frame: rh_wrist, offset: [0.024, 0.0, 0.004], radius: 0.0167}   # capsules
  - {frame: rh_wrist, offset: [0.0025, 0.0, 0.004], radius: 0.0167}   # capsules
  - {frame: rh_wrist, offset: [-0.019, 0.0, 0.004], radius: 0.0167}   # capsules
  - {frame: rh_palm, offset: [0.027, 0.0, 0.0], radius: 0.0162}   # capsules
  - {frame: rh_palm, offset: [0.001, 0.0, 0.0], radius: 0.0162}   # capsules
  - {frame: rh_palm, offset: [-0.025, 0.0, 0.0], radius: 0.0162}   # capsules
  - {frame: rh_palm, offset: [-0.01483, 0.0, 0.00107], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [-0.01483, 0.0, 0.02304], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [-0.01483, 0.0, 0.045], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [-0.01483, 0.0, 0.06696], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [-0.01483, 0.0, 0.08893], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [-0.0045, 0.0, 0.00107], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [-0.0045, 0.0, 0.02304], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [-0.0045, 0.0, 0.045], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [-0.0045, 0.0, 0.06696], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [-0.0045, 0.0, 0.08893], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [0.00583, 0.0, 0.00107], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [0.00583, 0.0, 0.02304], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [0.00583, 0.0, 0.045], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [0.00583, 0.0, 0.06696], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [0.00583, 0.0, 0.08893], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [0.01617, 0.0, 0.00107], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [0.01617, 0.0, 0.02304], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [0.01617, 0.0, 0.045], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [0.01617, 0.0, 0.06696], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [0.01617, 0.0, 0.08893], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [0.0265, 0.0, 0.02304], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [0.0265, 0.0, 0.045], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [0.0265, 0.0, 0.06696], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [0.0265, 0.0, 0.08893], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [0.03683, 0.0, 0.00107], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [0.03683, 0.0, 0.02304], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [0.03683, 0.0, 0.045], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [0.03683, 0.0, 0.06696], radius: 0.0122}   # box
  - {frame: rh_palm, offset: [0.03683, 0.0, 0.08893], radius: 0.0122}   # box
  - {frame: rh_ffproximal, offset: [0.0, 0.0, 0.045], radius: 0.0102}   # capsules
  - {frame: rh_ffproximal, offset: [0.0, 0.0, 0.0225], radius: 0.0102}   # capsules
  - {frame: rh_ffproximal, offset: [0.0, 0.0, 0.0], radius: 0.0102}   # capsules
  - {frame: rh_ffmiddle, offset: [0.0, 0.0, 0.025], radius: 0.0102}   # capsules
  - {frame: rh_ffmiddle, offset: [0.0, 0.0, 0.0125], radius: 0.0102}   # capsules
  - {frame: rh_ffdistal, offset: [0.0, 0.0, 0.024], radius: 0.0092}   # capsules
  - {frame: rh_mfproximal, offset: [0.0, 0.0, 0.045], radius: 0.0102}   # capsules
  - {frame: rh_mfproximal, offset: [0.0, 0.0, 0.0225], radius: 0.0102}   # capsules
  - {frame: rh_mfproximal, offset: [0.0, 0.0, 0.0], radius: 0.0102}   # capsules
  - {frame: rh_mfmiddle, offset: [0.0, 0.0, 0.025], radius: 0.0102}   # capsules
  - {frame: rh_mfmiddle, offset: [0.0, 0.0, 0.0125], radius: 0.0102}   # capsules
  - {frame: rh_mfdistal, offset: [0.0, 0.0, 0.024], radius: 0.0092}   # capsules
  - {frame: rh_rfproximal, offset: [0.0, 0.0, 0.045], radius: 0.0102}   # capsules
  - {frame: rh_rfproximal, offset: [0.0, 0.0, 0.0225], radius: 0.0102}   # capsules
  - {frame: rh_rfproximal, offset: [0.0, 0.0, 0.0], radius: 0.0102}   # capsules
  - {frame: rh_rfmiddle, offset: [0.0, 0.0, 0.025], radius: 0.0102}   # capsules
  - {frame: rh_rfmiddle, offset: [0.0, 0.0, 0.0125], radius: 0.0102}   # capsules
  - {frame: rh_rfdistal, offset: [0.0, 0.0, 0.024], radius: 0.0092}   # capsules
  - {frame: rh_lfmetacarpal, offset: [0.002, 0.0, 0.047], radius: 0.0127}   # capsules
  - {frame: rh_lfmetacarpal, offset: [0.002, 0.0, 0.033], radius: 0.0127}   # capsules
  - {frame: rh_lfmetacarpal, offset: [0.002, 0.0, 0.019], radius: 0.0127}   # capsules
  - {frame: rh_lfproximal, offset: [0.0, 0.0, 0.045], radius: 0.0102}   # capsules
  - {frame: rh_lfproximal, offset: [0.0, 0.0, 0.0225], radius: 0.0102}   # capsules
  - {frame: rh_lfproximal, offset: [0.0, 0.0, 0.0], radius: 0.0102}   # capsules
  - {frame: rh_lfmiddle, offset: [0.0, 0.0, 0.025], radius: 0.0102}   # capsules
  - {frame: rh_lfmiddle, offset: [0.0, 0.0, 0.0125], radius: 0.0102}   # capsules
  - {frame: rh_lfdistal, offset: [0.0, 0.0, 0.024], radius: 0.0092}   # capsules
  - {frame: rh_thbase, offset: [0.0, 0.0, 0.0], radius: 0.0142}   # capsules
  - {frame: rh_thproximal, offset: [0.0, 0.0, 0.038], radius: 0.0132}   # capsules
  - {frame: rh_thproximal, offset: [0.0, 0.0, 0.019], radius: 0.0132}   # capsules
  - {frame: rh_thmiddle, offset: [0.0, 0.0, 0.032], radius: 0.0117}   # capsules
  - {frame: rh_thmiddle, offset: [0.0, 0.0, 0.016], radius: 0.0117}   # capsules
  - {frame: rh_thmiddle, offset: [0.0, 0.0, 0.0], radius: 0.0117}   # capsules
  - {frame: rh_thdistal, offset: [0.0, 0.0, 0.0255], radius: 0.0107}   # capsules
  - {frame: rh_thdistal, offset: [0.0, 0.0, 0.01275], radius: 0.0107}   # capsules
ellipsoids:                   # enclosing each link's collision geometry (foci in the link frame)
  - {frames: [rh_forearm, rh_forearm], offsets: [[0.0, 0.0, 0.125], [0.0, 0.0, 0.09625]], radius: 0.0687}   # capsules
  - {frames: [rh_forearm, rh_forearm], offsets: [[0.0, 0.0, 0.09625], [0.0, 0.0, 0.0675]], radius: 0.0687}   # capsules
  - {frames: [rh_wrist, rh_wrist], offsets: [[0.024, 0.0, 0.004], [0.0025, 0.0, 0.004]], radius: 0.0167}   # capsules
  - {frames: [rh_wrist, rh_wrist], offsets: [[0.0025, 0.0, 0.004], [-0.019, 0.0, 0.004]], radius: 0.0167}   # capsules
  - {frames: [rh_palm, rh_palm], offsets: [[0.027, 0.0, 0.0], [0.001, 0.0, 0.0]], radius: 0.0162}   # capsules
  - {frames: [rh_palm, rh_palm], offsets: [[0.001, 0.0, 0.0], [-0.025, 0.0, 0.0]], radius: 0.0162}   # capsules
  - {frames: [rh_palm, rh_palm], offsets: [[-0.01483, 0.0, 0.00107], [-0.01483, 0.0, 0.02304]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[-0.01483, 0.0, 0.02304], [-0.01483, 0.0, 0.045]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[-0.01483, 0.0, 0.045], [-0.01483, 0.0, 0.06696]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[-0.01483, 0.0, 0.06696], [-0.01483, 0.0, 0.08893]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[-0.0045, 0.0, 0.00107], [-0.0045, 0.0, 0.02304]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[-0.0045, 0.0, 0.02304], [-0.0045, 0.0, 0.045]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[-0.0045, 0.0, 0.045], [-0.0045, 0.0, 0.06696]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[-0.0045, 0.0, 0.06696], [-0.0045, 0.0, 0.08893]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[0.00583, 0.0, 0.00107], [0.00583, 0.0, 0.02304]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[0.00583, 0.0, 0.02304], [0.00583, 0.0, 0.045]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[0.00583, 0.0, 0.045], [0.00583, 0.0, 0.06696]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[0.00583, 0.0, 0.06696], [0.00583, 0.0, 0.08893]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[0.01617, 0.0, 0.00107], [0.01617, 0.0, 0.02304]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[0.01617, 0.0, 0.02304], [0.01617, 0.0, 0.045]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[0.01617, 0.0, 0.045], [0.01617, 0.0, 0.06696]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[0.01617, 0.0, 0.06696], [0.01617, 0.0, 0.08893]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[0.0265, 0.0, 0.00107], [0.0265, 0.0, 0.02304]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[0.0265, 0.0, 0.02304], [0.0265, 0.0, 0.045]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[0.0265, 0.0, 0.045], [0.0265, 0.0, 0.06696]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[0.0265, 0.0, 0.06696], [0.0265, 0.0, 0.08893]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[0.03683, 0.0, 0.00107], [0.03683, 0.0, 0.02304]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[0.03683, 0.0, 0.02304], [0.03683, 0.0, 0.045]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[0.03683, 0.0, 0.045], [0.03683, 0.0, 0.06696]], radius: 0.0122}   # box
  - {frames: [rh_palm, rh_palm], offsets: [[0.03683, 0.0, 0.06696], [0.03683, 0.0, 0.08893]], radius: 0.0122}   # box
  - {frames: [rh_ffproximal, rh_ffproximal], offsets: [[0.0, 0.0, 0.045], [0.0, 0.0, 0.0225]], radius: 0.0102}   # capsules
  - {frames: [rh_ffproximal, rh_ffproximal], offsets: [[0.0, 0.0, 0.0225], [0.0, 0.0, 0.0]], radius: 0.0102}   # capsules
  - {frames: [rh_ffmiddle, rh_ffmiddle], offsets: [[0.0, 0.0, 0.025], [0.0, 0.0, 0.0125]], radius: 0.0102}   # capsules
  - {frames: [rh_ffmiddle, rh_ffmiddle], offsets: [[0.0, 0.0, 0.0125], [0.0, 0.0, 0.0]], radius: 0.0102}   # capsules
  - {frames: [rh_ffdistal, rh_ffdistal], offsets: [[0.0, 0.0, 0.024], [0.0, 0.0, 0.0]], radius: 0.0092}   # capsules
  - {frames: [rh_mfproximal, rh_mfproximal], offsets: [[0.0, 0.0, 0.045], [0.0, 0.0, 0.0225]], radius: 0.0102}   # capsules
  - {frames: [rh_mfproximal, rh_mfproximal], offsets: [[0.0, 0.0, 0.0225], [0.0, 0.0, 0.0]], radius: 0.0102}   # capsules
  - {frames: [rh_mfmiddle, rh_mfmiddle], offsets: [[0.0, 0.0, 0.025], [0.0, 0.0, 0.0125]], radius: 0.0102}   # capsules
  - {frames: [rh_mfmiddle, rh_mfmiddle], offsets: [[0.0, 0.0, 0.0125], [0.0, 0.0, 0.0]], radius: 0.0102}   # capsules
  - {frames: [rh_mfdistal, rh_mfdistal], offsets: [[0.0, 0.0, 0.024], [0.0, 0.0, 0.0]], radius: 0.0092}   # capsules
  - {frames: [rh_rfproximal, rh_rfproximal], offsets: [[0.0, 0.0, 0.045], [0.0, 0.0, 0.0225]], radius: 0.0102}   # capsules
  - {frames: [rh_rfproximal, rh_rfproximal], offsets: [[0.0, 0.0, 0.0225], [0.0, 0.0, 0.0]], radius: 0.0102}   # capsules
  - {frames: [rh_rfmiddle, rh_rfmiddle], offsets: [[0.0, 0.0, 0.025], [0.0, 0.0, 0.0125]], radius: 0.0102}   # capsules
  - {frames: [rh_rfmiddle, rh_rfmiddle], offsets: [[0.0, 0.0, 0.0125], [0.0, 0.0, 0.0]], radius: 0.0102}   # capsules
  - {frames: [rh_rfdistal, rh_rfdistal], offsets: [[0.0, 0.0, 0.024], [0.0, 0.0, 0.0]], radius: 0.0092}   # capsules
  - {frames: [rh_lfmetacarpal, rh_lfmetacarpal], offsets: [[0.002, 0.0, 0.047], [0.002, 0.0, 0.033]], radius: 0.0127}   # capsules
  - {frames: [rh_lfmetacarpal, rh_lfmetacarpal], offsets: [[0.002, 0.0, 0.033], [0.002, 0.0, 0.019]], radius: 0.0127}   # capsules
  - {frames: [rh_lfproximal, rh_lfproximal], offsets: [[0.0, 0.0, 0.045], [0.0, 0.0, 0.0225]], radius: 0.0102}   # capsules
  - {frames: [rh_lfproximal, rh_lfproximal], offsets: [[0.0, 0.0, 0.0225], [0.0, 0.0, 0.0]], radius: 0.0102}   # capsules
  - {frames: [rh_lfmiddle, rh_lfmiddle], offsets: [[0.0, 0.0, 0.025], [0.0, 0.0, 0.0125]], radius: 0.0102}   # capsules
  - {frames: [rh_lfmiddle, rh_lfmiddle], offsets: [[0.0, 0.0, 0.0125], [0.0, 0.0, 0.0]], radius: 0.0102}   # capsules
  - {frames: [rh_lfdistal, rh_lfdistal], offsets: [[0.0, 0.0, 0.024], [0.0, 0.0, 0.0]], radius: 0.0092}   # capsules
  - {frames: [rh_thproximal, rh_thproximal], offsets: [[0.0, 0.0, 0.038], [0.0, 0.0, 0.019]], radius: 0.0132}   # capsules
  - {frames: [rh_thproximal, rh_thproximal], offsets: [[0.0, 0.0, 0.019], [0.0, 0.0, 0.0]], radius: 0.0132}   # capsules
  - {frames: [rh_thmiddle, rh_thmiddle], offsets: [[0.0, 0.0, 0.032], [0.0, 0.0, 0.016]], radius: 0.0117}   # capsules
  - {frames: [rh_thmiddle, rh_thmiddle], offsets: [[0.0, 0.0, 0.016], [0.0, 0.0, 0.0]], radius: 0.0117}   # capsules
  - {frames: [rh_thdistal, rh_thdistal], offsets: [[0.0, 0.0, 0.0255], [0.0, 0.0, 0.01275]], radius: 0.0107}   # capsules
  - {frames: [rh_thdistal, rh_thdistal], offsets: [[0.0, 0.0, 0.01275], [0.0, 0.0, 0.0]], radius: 0.0107}   # capsules
contacts:                     # just inside the fingertip pads and the palm face; r' reaches 1.8 mm beyond
  - {frame: rh_ffdistal, offset: [0.00059, -0.00192, 0.0217], radius: 0.00775}   # pad, 6.0 mm inside
  - {frame: rh_mfdistal, offset: [-0.00023, -0.00197, 0.02155], radius: 0.00775}   # pad, 6.0 mm inside
  - {frame: rh_rfdistal, offset: [0.00019, -0.00198, 0.02157], radius: 0.00775}   # pad, 6.0 mm inside
  - {frame: rh_lfdistal, offset: [0.00076, -0.0019, 0.02162], radius: 0.0077}   # pad, 6.0 mm inside
  - {frame: rh_thdistal, offset: [0.00103, -0.00336, 0.02274], radius: 0.00775}   # pad, 6.0 mm inside
  - {frame: rh_palm, offset: [0.00281, -0.006, 0.04713], radius: 0.0068}   # palm touch point
self_collision:                # nearby links whose primitives overlap at rest
  exclude:
    - [rh_ffproximal, rh_palm]
    - [rh_lfdistal, rh_rfmiddle]
    - [rh_lfmetacarpal, rh_lfproximal]
    - [rh_lfproximal, rh_palm]
    - [rh_lfproximal, rh_rfproximal]
    - [rh_mfproximal, rh_palm]
    - [rh_palm, rh_rfproximal]
    - [rh_palm, rh_thmiddle]
    - [rh_palm, rh_thproximal]
    - [rh_thmiddle, rh_thproximal]
palm:
  frame: rh_palm
  offset: [0.0041, -0.011, 0.11011]   # on the palm face, below the centre of the contacts at init
  axes: [x, z, -y]   # across the palm, finger direction, palm normal on PCA 1, 2, 3
  approach: -y   # palm normal, towards where the fingers curl (13 deg off)
init:
  joints: {rh_FFJ1: 0.3142, rh_FFJ2: 0.3142, rh_FFJ3: 0.3142, rh_LFJ1: 0.3142, rh_LFJ2: 0.3142, rh_LFJ3: 0.3142, rh_LFJ5: 0.1571, rh_MFJ1: 0.3142, rh_MFJ2: 0.3142, rh_MFJ3: 0.3142, rh_RFJ1: 0.3142, rh_RFJ2: 0.3142, rh_RFJ3: 0.3142, rh_THJ1: 0.3142, rh_THJ2: 0.1396, rh_THJ4: 1.2217, rh_THJ5: 0.2618}   # flexion joints a fifth of the way closed; rh_THJ4, rh_THJ5 oppose the thumb
  rotation_window: 3.14159265
  translation_window: 0.05
  standoff: 0.01
spread_joints: [rh_WRJ2, rh_WRJ1, rh_FFJ4, rh_MFJ4, rh_RFJ4, rh_LFJ4, rh_THJ3]   # spread and wrist joints: held by the simulated controller
