# Point set fitted by `g4g robots fit allegro.xml` to the model's collision geometry.
# Schema: robots/README.md (installed as g4g_torch/robots/README.md). Check it with
# `g4g robots check THIS.yaml`; edit freely, the fit is a starting point.
name: allegro_fitted
model: ../../../../../robots/allegro/allegro.xml
base: palm
spheres:                      # joint spheres at the hinges, one in each fingertip, round parts
  - {frame: palm, offset: [-0.0091, 0.0361, -0.0204], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0091, 0.01805, -0.0204], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0091, 0.0, -0.0204], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0091, -0.01805, -0.0204], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0091, -0.0361, -0.0204], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0091, 0.0361, -0.0475], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0091, 0.01805, -0.0475], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0091, 0.0, -0.0475], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0091, -0.01805, -0.0475], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0091, -0.0361, -0.0475], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0091, -0.005, -0.0746], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0091, -0.02055, -0.0746], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0091, -0.0361, -0.0746], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frame: ff_base, offset: [0.0, 0.0, 0.0164], radius: 0.0147}   # capsules
  - {frame: ff_proximal, offset: [0.0, 0.0, 0.054], radius: 0.0137}   # capsules
  - {frame: ff_proximal, offset: [0.0, 0.0, 0.027], radius: 0.0137}   # capsules
  - {frame: ff_medial, offset: [0.0, 0.0, 0.0384], radius: 0.0137}   # capsules
  - {frame: ff_medial, offset: [0.0, 0.0, 0.0192], radius: 0.0137}   # capsules
  - {frame: ff_distal, offset: [0.0, 0.0, 0.0267], radius: 0.0132}   # capsules
  - {frame: ff_distal, offset: [0.0, 0.0, 0.01335], radius: 0.0132}   # capsules
  - {frame: mf_base, offset: [0.0, 0.0, 0.0164], radius: 0.0147}   # capsules
  - {frame: mf_proximal, offset: [0.0, 0.0, 0.054], radius: 0.0137}   # capsules
  - {frame: mf_proximal, offset: [0.0, 0.0, 0.027], radius: 0.0137}   # capsules
  - {frame: mf_medial, offset: [0.0, 0.0, 0.0384], radius: 0.0137}   # capsules
  - {frame: mf_medial, offset: [0.0, 0.0, 0.0192], radius: 0.0137}   # capsules
  - {frame: mf_distal, offset: [0.0, 0.0, 0.0267], radius: 0.0132}   # capsules
  - {frame: mf_distal, offset: [0.0, 0.0, 0.01335], radius: 0.0132}   # capsules
  - {frame: rf_base, offset: [0.0, 0.0, 0.0164], radius: 0.0147}   # capsules
  - {frame: rf_proximal, offset: [0.0, 0.0, 0.054], radius: 0.0137}   # capsules
  - {frame: rf_proximal, offset: [0.0, 0.0, 0.027], radius: 0.0137}   # capsules
  - {frame: rf_medial, offset: [0.0, 0.0, 0.0384], radius: 0.0137}   # capsules
  - {frame: rf_medial, offset: [0.0, 0.0, 0.0192], radius: 0.0137}   # capsules
  - {frame: rf_distal, offset: [0.0, 0.0, 0.0267], radius: 0.0132}   # capsules
  - {frame: rf_distal, offset: [0.0, 0.0, 0.01335], radius: 0.0132}   # capsules
  - {frame: th_base, offset: [-0.019, 0.009, 0.024], radius: 0.0182}   # capsules
  - {frame: th_base, offset: [-0.019, 0.009, 0.009], radius: 0.0182}   # capsules
  - {frame: th_proximal, offset: [0.0, 0.0, 0.0177], radius: 0.0137}   # capsules
  - {frame: th_proximal, offset: [0.0, 0.0, 0.0], radius: 0.0137}   # capsules
  - {frame: th_medial, offset: [0.0, 0.0, 0.0514], radius: 0.0137}   # capsules
  - {frame: th_medial, offset: [0.0, 0.0, 0.0257], radius: 0.0137}   # capsules
  - {frame: th_distal, offset: [0.0, 0.0, 0.0423], radius: 0.0132}   # capsules
  - {frame: th_distal, offset: [0.0, 0.0, 0.02115], radius: 0.0132}   # capsules
ellipsoids:                   # enclosing each link's collision geometry (foci in the link frame)
  - {frames: [palm, palm], offsets: [[-0.0091, 0.0361, -0.0204], [-0.0091, 0.01805, -0.0204]], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frames: [palm, palm], offsets: [[-0.0091, 0.01805, -0.0204], [-0.0091, 0.0, -0.0204]], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frames: [palm, palm], offsets: [[-0.0091, 0.0, -0.0204], [-0.0091, -0.01805, -0.0204]], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frames: [palm, palm], offsets: [[-0.0091, -0.01805, -0.0204], [-0.0091, -0.0361, -0.0204]], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frames: [palm, palm], offsets: [[-0.0091, 0.0361, -0.0475], [-0.0091, 0.01805, -0.0475]], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frames: [palm, palm], offsets: [[-0.0091, 0.01805, -0.0475], [-0.0091, 0.0, -0.0475]], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frames: [palm, palm], offsets: [[-0.0091, 0.0, -0.0475], [-0.0091, -0.01805, -0.0475]], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frames: [palm, palm], offsets: [[-0.0091, -0.01805, -0.0475], [-0.0091, -0.0361, -0.0475]], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frames: [palm, palm], offsets: [[-0.0091, -0.005, -0.0746], [-0.0091, -0.02055, -0.0746]], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frames: [palm, palm], offsets: [[-0.0091, -0.02055, -0.0746], [-0.0091, -0.0361, -0.0746]], radius: 0.0227}   # capsules, 2.3 mm margin to reach the box between them
  - {frames: [ff_proximal, ff_proximal], offsets: [[0.0, 0.0, 0.054], [0.0, 0.0, 0.027]], radius: 0.0137}   # capsules
  - {frames: [ff_proximal, ff_proximal], offsets: [[0.0, 0.0, 0.027], [0.0, 0.0, 0.0]], radius: 0.0137}   # capsules
  - {frames: [ff_medial, ff_medial], offsets: [[0.0, 0.0, 0.0384], [0.0, 0.0, 0.0192]], radius: 0.0137}   # capsules
  - {frames: [ff_medial, ff_medial], offsets: [[0.0, 0.0, 0.0192], [0.0, 0.0, 0.0]], radius: 0.0137}   # capsules
  - {frames: [ff_distal, ff_distal], offsets: [[0.0, 0.0, 0.0267], [0.0, 0.0, 0.01335]], radius: 0.0132}   # capsules
  - {frames: [ff_distal, ff_distal], offsets: [[0.0, 0.0, 0.01335], [0.0, 0.0, 0.0]], radius: 0.0132}   # capsules
  - {frames: [mf_proximal, mf_proximal], offsets: [[0.0, 0.0, 0.054], [0.0, 0.0, 0.027]], radius: 0.0137}   # capsules
  - {frames: [mf_proximal, mf_proximal], offsets: [[0.0, 0.0, 0.027], [0.0, 0.0, 0.0]], radius: 0.0137}   # capsules
  - {frames: [mf_medial, mf_medial], offsets: [[0.0, 0.0, 0.0384], [0.0, 0.0, 0.0192]], radius: 0.0137}   # capsules
  - {frames: [mf_medial, mf_medial], offsets: [[0.0, 0.0, 0.0192], [0.0, 0.0, 0.0]], radius: 0.0137}   # capsules
  - {frames: [mf_distal, mf_distal], offsets: [[0.0, 0.0, 0.0267], [0.0, 0.0, 0.01335]], radius: 0.0132}   # capsules
  - {frames: [mf_distal, mf_distal], offsets: [[0.0, 0.0, 0.01335], [0.0, 0.0, 0.0]], radius: 0.0132}   # capsules
  - {frames: [rf_proximal, rf_proximal], offsets: [[0.0, 0.0, 0.054], [0.0, 0.0, 0.027]], radius: 0.0137}   # capsules
  - {frames: [rf_proximal, rf_proximal], offsets: [[0.0, 0.0, 0.027], [0.0, 0.0, 0.0]], radius: 0.0137}   # capsules
  - {frames: [rf_medial, rf_medial], offsets: [[0.0, 0.0, 0.0384], [0.0, 0.0, 0.0192]], radius: 0.0137}   # capsules
  - {frames: [rf_medial, rf_medial], offsets: [[0.0, 0.0, 0.0192], [0.0, 0.0, 0.0]], radius: 0.0137}   # capsules
  - {frames: [rf_distal, rf_distal], offsets: [[0.0, 0.0, 0.0267], [0.0, 0.0, 0.01335]], radius: 0.0132}   # capsules
  - {frames: [rf_distal, rf_distal], offsets: [[0.0, 0.0, 0.01335], [0.0, 0.0, 0.0]], radius: 0.0132}   # capsules
  - {frames: [th_base, th_base], offsets: [[-0.019, 0.009, 0.024], [-0.019, 0.009, 0.009]], radius: 0.0182}   # capsules
  - {frames: [th_proximal, th_proximal], offsets: [[0.0, 0.0, 0.0177], [0.0, 0.0, 0.0]], radius: 0.0137}   # capsules
  - {frames: [th_medial, th_medial], offsets: [[0.0, 0.0, 0.0514], [0.0, 0.0, 0.0257]], radius: 0.0137}   # capsules
  - {frames: [th_medial, th_medial], offsets: [[0.0, 0.0, 0.0257], [0.0, 0.0, 0.0]], radius: 0.0137}   # capsules
  - {frames: [th_distal, th_distal], offsets: [[0.0, 0.0, 0.0423], [0.0, 0.0, 0.02115]], radius: 0.0132}   # capsules
  - {frames: [th_distal, th_distal], offsets: [[0.0, 0.0, 0.02115], [0.0, 0.0, 0.0]], radius: 0.0132}   # capsules
contacts:                     # just inside the fingertip pads and the palm face; r' reaches 1.8 mm beyond
  - {frame: ff_distal, offset: [0.00593, -0.00054, 0.02471], radius: 0.00775}   # pad, 6.0 mm inside
  - {frame: mf_distal, offset: [0.00596, 0.00032, 0.02474], radius: 0.00775}   # pad, 6.0 mm inside
  - {frame: rf_distal, offset: [0.00584, -0.00125, 0.02436], radius: 0.00775}   # pad, 6.0 mm inside
  - {frame: th_distal, offset: [0.00598, -0.00018, 0.04022], radius: 0.00775}   # pad, 6.0 mm inside
  - {frame: palm, offset: [0.0038, -0.00605, -0.03308], radius: 0.0068}   # palm touch point
self_collision:                # nearby links whose primitives overlap at rest
  exclude:
    - [palm, th_proximal]
palm:
  frame: palm
  offset: [0.01125, -0.00088, 0.03707]   # on the palm face, below the centre of the contacts at init
  axes: [y, z, x]   # across the palm, finger direction, palm normal on PCA 1, 2, 3
  approach: x   # palm normal, towards where the fingers curl (17 deg off)
init:
  joints: {ffj1: 0.322, ffj2: 0.3418, ffj3: 0.3236, mfj1: 0.322, mfj2: 0.3418, mfj3: 0.3236, rfj1: 0.322, rfj2: 0.3418, rfj3: 0.3236, thj0: 1.396, thj2: 0.3288, thj3: 0.3438}   # flexion joints a fifth of the way closed; thj0 oppose the thumb
  rotation_window: 3.14159265
  translation_window: 0.05
  standoff: 0.01
spread_joints: [ffj0, mfj0, rfj0, thj1]   # spread and wrist joints: held by the simulated controller
