# Point set fitted by `g4g robots fit leap.xml` to the model's collision geometry.
# Schema: robots/README.md (installed as g4g_torch/robots/README.md). Check it with
# `g4g robots check THIS.yaml`; edit freely, the fit is a starting point.
name: leap_fitted
model: ../../../../../robots/leap/leap.xml
base: palm
spheres:                      # joint spheres at the hinges, one in each fingertip, round parts
  - {frame: palm, offset: [-0.0765, 0.0015, -0.0115], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0765, -0.01767, -0.0115], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0765, -0.03685, -0.0115], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0765, -0.05603, -0.0115], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0765, -0.0752, -0.0115], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0485, 0.0015, -0.0115], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0485, -0.01767, -0.0115], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0485, -0.03685, -0.0115], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0485, -0.05603, -0.0115], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0485, -0.0752, -0.0115], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0205, 0.0015, -0.0115], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0205, -0.01767, -0.0115], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0205, -0.03685, -0.0115], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0205, -0.05603, -0.0115], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frame: palm, offset: [-0.0205, -0.0752, -0.0115], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frame: if_px, offset: [0.0, 0.004, -0.013], radius: 0.0127}   # capsules
  - {frame: if_bs, offset: [0.0004, 0.01905, 0.008], radius: 0.0122}   # capsules
  - {frame: if_bs, offset: [0.0, 0.0, 0.008], radius: 0.0122}   # capsules
  - {frame: if_px, offset: [0.0, -0.004, -0.013], radius: 0.0127}   # capsules
  - {frame: if_bs, offset: [0.0004, 0.01905, 0.021], radius: 0.0122}   # capsules
  - {frame: if_bs, offset: [0.0, 0.0, 0.021], radius: 0.0122}   # capsules
  - {frame: if_bs, offset: [-0.0272, 0.0515, 0.0145], radius: 0.0137}   # capsules
  - {frame: if_bs, offset: [-0.0272, 0.0325, 0.0145], radius: 0.0137}   # capsules
  - {frame: if_px, offset: [0.015, 0.004, -0.013], radius: 0.0127}   # capsules
  - {frame: if_px, offset: [0.015, -0.004, -0.013], radius: 0.0127}   # capsules
  - {frame: if_md, offset: [0.0, -0.0361, 0.0078], radius: 0.0122}   # capsules
  - {frame: if_md, offset: [0.0, -0.01805, 0.0078], radius: 0.0122}   # capsules
  - {frame: if_md, offset: [0.0, -0.0361, 0.0208], radius: 0.0122}   # capsules
  - {frame: if_md, offset: [0.0, -0.01805, 0.0208], radius: 0.0122}   # capsules
  - {frame: if_md, offset: [0.0125, -0.0349, 0.0143], radius: 0.0132}   # capsules
  - {frame: if_md, offset: [0.002, -0.0349, 0.0143], radius: 0.0132}   # capsules
  - {frame: if_ds, offset: [-0.0005, -0.0395, 0.0076], radius: 0.0117}   # capsules
  - {frame: if_ds, offset: [-0.00025, -0.01975, 0.0076], radius: 0.0117}   # capsules
  - {frame: if_ds, offset: [-0.0005, -0.0395, 0.0206], radius: 0.0117}   # capsules
  - {frame: if_ds, offset: [-0.00025, -0.01975, 0.0206], radius: 0.0117}   # capsules
  - {frame: mf_px, offset: [0.0, 0.004, -0.013], radius: 0.0127}   # capsules
  - {frame: mf_bs, offset: [0.0004, 0.01905, 0.008], radius: 0.0122}   # capsules
  - {frame: mf_bs, offset: [0.0, 0.0, 0.008], radius: 0.0122}   # capsules
  - {frame: mf_px, offset: [0.0, -0.004, -0.013], radius: 0.0127}   # capsules
  - {frame: mf_bs, offset: [0.0004, 0.01905, 0.021], radius: 0.0122}   # capsules
  - {frame: mf_bs, offset: [0.0, 0.0, 0.021], radius: 0.0122}   # capsules
  - {frame: mf_bs, offset: [-0.0272, 0.0516, 0.0145], radius: 0.0137}   # capsules
  - {frame: mf_bs, offset: [-0.0272, 0.0326, 0.0145], radius: 0.0137}   # capsules
  - {frame: mf_px, offset: [0.015, 0.004, -0.013], radius: 0.0127}   # capsules
  - {frame: mf_px, offset: [0.015, -0.004, -0.013], radius: 0.0127}   # capsules
  - {frame: mf_md, offset: [0.0, -0.0361, 0.0078], radius: 0.0122}   # capsules
  - {frame: mf_md, offset: [0.0, -0.01805, 0.0078], radius: 0.0122}   # capsules
  - {frame: mf_md, offset: [0.0, -0.0361, 0.0208], radius: 0.0122}   # capsules
  - {frame: mf_md, offset: [0.0, -0.01805, 0.0208], radius: 0.0122}   # capsules
  - {frame: mf_md, offset: [0.0125, -0.035, 0.0143], radius: 0.0132}   # capsules
  - {frame: mf_md, offset: [0.002, -0.035, 0.0143], radius: 0.0132}   # capsules
  - {frame: mf_ds, offset: [-0.0005, -0.0396, 0.0076], radius: 0.0117}   # capsules
  - {frame: mf_ds, offset: [-0.00025, -0.0198, 0.0076], radius: 0.0117}   # capsules
  - {frame: mf_ds, offset: [-0.0005, -0.0396, 0.0206], radius: 0.0117}   # capsules
  - {frame: mf_ds, offset: [-0.00025, -0.0198, 0.0206], radius: 0.0117}   # capsules
  - {frame: rf_px, offset: [0.0, 0.004, -0.013], radius: 0.0127}   # capsules
  - {frame: rf_bs, offset: [0.0004, 0.01905, 0.008], radius: 0.0122}   # capsules
  - {frame: rf_bs, offset: [0.0, 0.0, 0.008], radius: 0.0122}   # capsules
  - {frame: rf_px, offset: [0.0, -0.004, -0.013], radius: 0.0127}   # capsules
  - {frame: rf_bs, offset: [0.0004, 0.01905, 0.021], radius: 0.0122}   # capsules
  - {frame: rf_bs, offset: [0.0, 0.0, 0.021], radius: 0.0122}   # capsules
  - {frame: rf_bs, offset: [-0.0272, 0.05159, 0.0145], radius: 0.0137}   # capsules
  - {frame: rf_bs, offset: [-0.0272, 0.03259, 0.0145], radius: 0.0137}   # capsules
  - {frame: rf_px, offset: [0.015, 0.004, -0.013], radius: 0.0127}   # capsules
  - {frame: rf_px, offset: [0.015, -0.004, -0.013], radius: 0.0127}   # capsules
  - {frame: rf_md, offset: [0.0, -0.03609, 0.0078], radius: 0.0122}   # capsules
  - {frame: rf_md, offset: [0.0, -0.01804, 0.0078], radius: 0.0122}   # capsules
  - {frame: rf_md, offset: [0.0, -0.03609, 0.0208], radius: 0.0122}   # capsules
  - {frame: rf_md, offset: [0.0, -0.01804, 0.0208], radius: 0.0122}   # capsules
  - {frame: rf_md, offset: [0.0125, -0.03499, 0.0143], radius: 0.0132}   # capsules
  - {frame: rf_md, offset: [0.002, -0.03499, 0.0143], radius: 0.0132}   # capsules
  - {frame: rf_ds, offset: [-0.0005, -0.0396, 0.0076], radius: 0.0117}   # capsules
  - {frame: rf_ds, offset: [-0.00025, -0.0198, 0.0076], radius: 0.0117}   # capsules
  - {frame: rf_ds, offset: [-0.0005, -0.0396, 0.0206], radius: 0.0117}   # capsules
  - {frame: rf_ds, offset: [-0.00025, -0.0198, 0.0206], radius: 0.0117}   # capsules
  - {frame: th_mp, offset: [-0.0141, 0.0002, -0.0112], radius: 0.0137}   # capsules
  - {frame: th_mp, offset: [-0.0011, 0.0002, -0.0112], radius: 0.0137}   # capsules
  - {frame: th_bs, offset: [0.0, 0.0066, -0.017], radius: 0.0117}   # capsules
  - {frame: th_bs, offset: [0.0, 0.0066, -0.0104], radius: 0.0117}   # capsules
  - {frame: th_bs, offset: [0.0, -0.0064, -0.017], radius: 0.0117}   # capsules
  - {frame: th_bs, offset: [0.0, -0.0064, -0.0104], radius: 0.0117}   # capsules
  - {frame: th_px, offset: [0.0, 0.0466, -0.0079], radius: 0.0117}   # capsules
  - {frame: th_px, offset: [0.0, 0.0233, -0.0079], radius: 0.0117}   # capsules
  - {frame: th_px, offset: [0.0, 0.0466, -0.0209], radius: 0.0117}   # capsules
  - {frame: th_px, offset: [0.0, 0.0233, -0.0209], radius: 0.0117}   # capsules
  - {frame: th_px, offset: [-0.0135, 0.0245, -0.0117], radius: 0.0062}   # capsules
  - {frame: th_px, offset: [-0.0135, 0.0105, -0.0117], radius: 0.0062}   # capsules
  - {frame: th_ds, offset: [0.0, -0.0517, -0.0091], radius: 0.0117}   # capsules
  - {frame: th_ds, offset: [0.0, -0.03447, -0.0091], radius: 0.0117}   # capsules
  - {frame: th_ds, offset: [0.0, -0.01723, -0.0091], radius: 0.0117}   # capsules
  - {frame: th_ds, offset: [0.0, -0.0517, -0.0201], radius: 0.0117}   # capsules
  - {frame: th_ds, offset: [0.0, -0.03447, -0.0201], radius: 0.0117}   # capsules
  - {frame: th_ds, offset: [0.0, -0.01723, -0.0201], radius: 0.0117}   # capsules
  - {frame: th_ds, offset: [0.0145, -0.0245, -0.0115], radius: 0.0057}   # capsules
  - {frame: th_ds, offset: [0.0145, -0.0105, -0.0115], radius: 0.0057}   # capsules
ellipsoids:                   # enclosing each link's collision geometry (foci in the link frame)
  - {frames: [palm, palm], offsets: [[-0.0765, 0.0015, -0.0115], [-0.0765, -0.01767, -0.0115]], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frames: [palm, palm], offsets: [[-0.0765, -0.01767, -0.0115], [-0.0765, -0.03685, -0.0115]], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frames: [palm, palm], offsets: [[-0.0765, -0.03685, -0.0115], [-0.0765, -0.05603, -0.0115]], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frames: [palm, palm], offsets: [[-0.0765, -0.05603, -0.0115], [-0.0765, -0.0752, -0.0115]], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frames: [palm, palm], offsets: [[-0.0485, 0.0015, -0.0115], [-0.0485, -0.01767, -0.0115]], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frames: [palm, palm], offsets: [[-0.0485, -0.01767, -0.0115], [-0.0485, -0.03685, -0.0115]], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frames: [palm, palm], offsets: [[-0.0485, -0.03685, -0.0115], [-0.0485, -0.05603, -0.0115]], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frames: [palm, palm], offsets: [[-0.0485, -0.05603, -0.0115], [-0.0485, -0.0752, -0.0115]], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frames: [palm, palm], offsets: [[-0.0205, 0.0015, -0.0115], [-0.0205, -0.01767, -0.0115]], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frames: [palm, palm], offsets: [[-0.0205, -0.01767, -0.0115], [-0.0205, -0.03685, -0.0115]], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frames: [palm, palm], offsets: [[-0.0205, -0.03685, -0.0115], [-0.0205, -0.05603, -0.0115]], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frames: [palm, palm], offsets: [[-0.0205, -0.05603, -0.0115], [-0.0205, -0.0752, -0.0115]], radius: 0.0255}   # capsules, 2.0 mm margin to reach the box between them
  - {frames: [if_bs, if_bs], offsets: [[0.0008, 0.0381, 0.008], [0.0004, 0.01905, 0.008]], radius: 0.0122}   # capsules
  - {frames: [if_bs, if_bs], offsets: [[0.0004, 0.01905, 0.008], [0.0, 0.0, 0.008]], radius: 0.0122}   # capsules
  - {frames: [if_bs, if_bs], offsets: [[0.0008, 0.0381, 0.021], [0.0004, 0.01905, 0.021]], radius: 0.0122}   # capsules
  - {frames: [if_bs, if_bs], offsets: [[0.0004, 0.01905, 0.021], [0.0, 0.0, 0.021]], radius: 0.0122}   # capsules
  - {frames: [if_bs, if_bs], offsets: [[-0.0272, 0.0515, 0.0145], [-0.0272, 0.0325, 0.0145]], radius: 0.0137}   # capsules
  - {frames: [if_px, if_px], offsets: [[0.015, 0.004, -0.013], [0.0, 0.004, -0.013]], radius: 0.0127}   # capsules
  - {frames: [if_px, if_px], offsets: [[0.015, -0.004, -0.013], [0.0, -0.004, -0.013]], radius: 0.0127}   # capsules
  - {frames: [if_md, if_md], offsets: [[0.0, -0.0361, 0.0078], [0.0, -0.01805, 0.0078]], radius: 0.0122}   # capsules
  - {frames: [if_md, if_md], offsets: [[0.0, -0.01805, 0.0078], [0.0, 0.0, 0.0078]], radius: 0.0122}   # capsules
  - {frames: [if_md, if_md], offsets: [[0.0, -0.0361, 0.0208], [0.0, -0.01805, 0.0208]], radius: 0.0122}   # capsules
  - {frames: [if_md, if_md], offsets: [[0.0, -0.01805, 0.0208], [0.0, 0.0, 0.0208]], radius: 0.0122}   # capsules
  - {frames: [if_md, if_md], offsets: [[0.0125, -0.0349, 0.0143], [0.002, -0.0349, 0.0143]], radius: 0.0132}   # capsules
  - {frames: [if_ds, if_ds], offsets: [[-0.0005, -0.0395, 0.0076], [-0.00025, -0.01975, 0.0076]], radius: 0.0117}   # capsules
  - {frames: [if_ds, if_ds], offsets: [[-0.00025, -0.01975, 0.0076], [0.0, 0.0, 0.0076]], radius: 0.0117}   # capsules
  - {frames: [if_ds, if_ds], offsets: [[-0.0005, -0.0395, 0.0206], [-0.00025, -0.01975, 0.0206]], radius: 0.0117}   # capsules
  - {frames: [if_ds, if_ds], offsets: [[-0.00025, -0.01975, 0.0206], [0.0, 0.0, 0.0206]], radius: 0.0117}   # capsules
  - {frames: [mf_bs, mf_bs], offsets: [[0.0008, 0.0381, 0.008], [0.0004, 0.01905, 0.008]], radius: 0.0122}   # capsules
  - {frames: [mf_bs, mf_bs], offsets: [[0.0004, 0.01905, 0.008], [0.0, 0.0, 0.008]], radius: 0.0122}   # capsules
  - {frames: [mf_bs, mf_bs], offsets: [[0.0008, 0.0381, 0.021], [0.0004, 0.01905, 0.021]], radius: 0.0122}   # capsules
  - {frames: [mf_bs, mf_bs], offsets: [[0.0004, 0.01905, 0.021], [0.0, 0.0, 0.021]], radius: 0.0122}   # capsules
  - {frames: [mf_bs, mf_bs], offsets: [[-0.0272, 0.0516, 0.0145], [-0.0272, 0.0326, 0.0145]], radius: 0.0137}   # capsules
  - {frames: [mf_px, mf_px], offsets: [[0.015, 0.004, -0.013], [0.0, 0.004, -0.013]], radius: 0.0127}   # capsules
  - {frames: [mf_px, mf_px], offsets: [[0.015, -0.004, -0.013], [0.0, -0.004, -0.013]], radius: 0.0127}   # capsules
  - {frames: [mf_md, mf_md], offsets: [[0.0, -0.0361, 0.0078], [0.0, -0.01805, 0.0078]], radius: 0.0122}   # capsules
  - {frames: [mf_md, mf_md], offsets: [[0.0, -0.01805, 0.0078], [0.0, 0.0, 0.0078]], radius: 0.0122}   # capsules
  - {frames: [mf_md, mf_md], offsets: [[0.0, -0.0361, 0.0208], [0.0, -0.01805, 0.0208]], radius: 0.0122}   # capsules
  - {frames: [mf_md, mf_md], offsets: [[0.0, -0.01805, 0.0208], [0.0, 0.0, 0.0208]], radius: 0.0122}   # capsules
  - {frames: [mf_md, mf_md], offsets: [[0.0125, -0.035, 0.0143], [0.002, -0.035, 0.0143]], radius: 0.0132}   # capsules
  - {frames: [mf_ds, mf_ds], offsets: [[-0.0005, -0.0396, 0.0076], [-0.00025, -0.0198, 0.0076]], radius: 0.0117}   # capsules
  - {frames: [mf_ds, mf_ds], offsets: [[-0.00025, -0.0198, 0.0076], [0.0, 0.0, 0.0076]], radius: 0.0117}   # capsules
  - {frames: [mf_ds, mf_ds], offsets: [[-0.0005, -0.0396, 0.0206], [-0.00025, -0.0198, 0.0206]], radius: 0.0117}   # capsules
  - {frames: [mf_ds, mf_ds], offsets: [[-0.00025, -0.0198, 0.0206], [0.0, 0.0, 0.0206]], radius: 0.0117}   # capsules
  - {frames: [rf_bs, rf_bs], offsets: [[0.0008, 0.0381, 0.008], [0.0004, 0.01905, 0.008]], radius: 0.0122}   # capsules
  - {frames: [rf_bs, rf_bs], offsets: [[0.0004, 0.01905, 0.008], [0.0, 0.0, 0.008]], radius: 0.0122}   # capsules
  - {frames: [rf_bs, rf_bs], offsets: [[0.0008, 0.0381, 0.021], [0.0004, 0.01905, 0.021]], radius: 0.0122}   # capsules
  - {frames: [rf_bs, rf_bs], offsets: [[0.0004, 0.01905, 0.021], [0.0, 0.0, 0.021]], radius: 0.0122}   # capsules
  - {frames: [rf_bs, rf_bs], offsets: [[-0.0272, 0.05159, 0.0145], [-0.0272, 0.03259, 0.0145]], radius: 0.0137}   # capsules
  - {frames: [rf_px, rf_px], offsets: [[0.015, 0.004, -0.013], [0.0, 0.004, -0.013]], radius: 0.0127}   # capsules
  - {frames: [rf_px, rf_px], offsets: [[0.015, -0.004, -0.013], [0.0, -0.004, -0.013]], radius: 0.0127}   # capsules
  - {frames: [rf_md, rf_md], offsets: [[0.0, -0.03609, 0.0078], [0.0, -0.01804, 0.0078]], radius: 0.0122}   # capsules
  - {frames: [rf_md, rf_md], offsets: [[0.0, -0.01804, 0.0078], [0.0, 0.0, 0.0078]], radius: 0.0122}   # capsules
  - {frames: [rf_md, rf_md], offsets: [[0.0, -0.03609, 0.0208], [0.0, -0.01804, 0.0208]], radius: 0.0122}   # capsules
  - {frames: [rf_md, rf_md], offsets: [[0.0, -0.01804, 0.0208], [0.0, 0.0, 0.0208]], radius: 0.0122}   # capsules
  - {frames: [rf_md, rf_md], offsets: [[0.0125, -0.03499, 0.0143], [0.002, -0.03499, 0.0143]], radius: 0.0132}   # capsules
  - {frames: [rf_ds, rf_ds], offsets: [[-0.0005, -0.0396, 0.0076], [-0.00025, -0.0198, 0.0076]], radius: 0.0117}   # capsules
  - {frames: [rf_ds, rf_ds], offsets: [[-0.00025, -0.0198, 0.0076], [0.0, 0.0, 0.0076]], radius: 0.0117}   # capsules
  - {frames: [rf_ds, rf_ds], offsets: [[-0.0005, -0.0396, 0.0206], [-0.00025, -0.0198, 0.0206]], radius: 0.0117}   # capsules
  - {frames: [rf_ds, rf_ds], offsets: [[-0.00025, -0.0198, 0.0206], [0.0, 0.0, 0.0206]], radius: 0.0117}   # capsules
  - {frames: [th_mp, th_mp], offsets: [[-0.0141, 0.0002, -0.0112], [-0.0011, 0.0002, -0.0112]], radius: 0.0137}   # capsules
  - {frames: [th_bs, th_bs], offsets: [[0.0, 0.0066, -0.017], [0.0, 0.0066, -0.0104]], radius: 0.0117}   # capsules
  - {frames: [th_bs, th_bs], offsets: [[0.0, -0.0064, -0.017], [0.0, -0.0064, -0.0104]], radius: 0.0117}   # capsules
  - {frames: [th_px, th_px], offsets: [[0.0, 0.0466, -0.0079], [0.0, 0.0233, -0.0079]], radius: 0.0117}   # capsules
  - {frames: [th_px, th_px], offsets: [[0.0, 0.0233, -0.0079], [0.0, 0.0, -0.0079]], radius: 0.0117}   # capsules
  - {frames: [th_px, th_px], offsets: [[0.0, 0.0466, -0.0209], [0.0, 0.0233, -0.0209]], radius: 0.0117}   # capsules
  - {frames: [th_px, th_px], offsets: [[0.0, 0.0233, -0.0209], [0.0, 0.0, -0.0209]], radius: 0.0117}   # capsules
  - {frames: [th_px, th_px], offsets: [[-0.0135, 0.0245, -0.0117], [-0.0135, 0.0105, -0.0117]], radius: 0.0062}   # capsules
  - {frames: [th_ds, th_ds], offsets: [[0.0, -0.0517, -0.0091], [0.0, -0.03447, -0.0091]], radius: 0.0117}   # capsules
  - {frames: [th_ds, th_ds], offsets: [[0.0, -0.03447, -0.0091], [0.0, -0.01723, -0.0091]], radius: 0.0117}   # capsules
  - {frames: [th_ds, th_ds], offsets: [[0.0, -0.01723, -0.0091], [0.0, 0.0, -0.0091]], radius: 0.0117}   # capsules
  - {frames: [th_ds, th_ds], offsets: [[0.0, -0.0517, -0.0201], [0.0, -0.03447, -0.0201]], radius: 0.0117}   # capsules
  - {frames: [th_ds, th_ds], offsets: [[0.0, -0.03447, -0.0201], [0.0, -0.01723, -0.0201]], radius: 0.0117}   # capsules
  - {frames: [th_ds, th_ds], offsets: [[0.0, -0.01723, -0.0201], [0.0, 0.0, -0.0201]], radius: 0.0117}   # capsules
  - {frames: [th_ds, th_ds], offsets: [[0.0145, -0.0245, -0.0115], [0.0145, -0.0105, -0.0115]], radius: 0.0057}   # capsules
contacts:                     # just inside the fingertip pads and the palm face; r' reaches 1.8 mm beyond
  - {frame: if_ds, offset: [-0.00469, -0.03517, 0.01856], radius: 0.00755}   # pad, 6.0 mm inside
  - {frame: mf_ds, offset: [-0.00461, -0.03732, 0.01792], radius: 0.0073}   # pad, 6.0 mm inside
  - {frame: rf_ds, offset: [-0.00426, -0.03761, 0.01702], radius: 0.00705}   # pad, 6.0 mm inside
  - {frame: th_ds, offset: [-0.00423, -0.04921, -0.01799], radius: 0.0075}   # pad, 6.0 mm inside
  - {frame: palm, offset: [-0.06207, -0.04277, -0.0275], radius: 0.0068}   # palm touch point
self_collision:                # nearby links whose primitives overlap at rest
  exclude:
    - [palm, th_bs]
    - [palm, th_px]
palm:
  frame: palm
  offset: [0.00572, -0.04043, -0.03491]   # on the palm face, below the centre of the contacts at init
  axes: [y, x, -z]   # across the palm, finger direction, palm normal on PCA 1, 2, 3
  approach: -z   # palm normal, towards where the fingers curl (17 deg off)
init:
  joints: {if_dip: 0.4084, if_mcp: 0.446, if_pip: 0.377, mf_dip: 0.4084, mf_mcp: 0.446, mf_pip: 0.377, rf_dip: 0.4084, rf_mcp: 0.446, rf_pip: 0.377, th_cmc: 1.4832, th_ipl: 0.376, th_mcp: 0.4886}   # flexion joints a fifth of the way closed; th_cmc oppose the thumb
  rotation_window: 3.14159265
  translation_window: 0.05
  standoff: 0.01
spread_joints: [if_rot, mf_rot, rf_rot, th_axl]   # spread and wrist joints: held by the simulated controller
