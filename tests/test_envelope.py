"""The shipped point sets against their collision geometry (g4g_torch.hand.envelope).

Per shipped hand, at a few joint configurations: (a) every contact counts as touching at most
2 mm beyond the collision geometry; (b) at least 95 % of the collision surface lies within 2 mm
of the point set's envelope; (c) the envelope stands at most 3 mm outside the collision geometry
on the grasping faces; (d) the palm touch points lie 5 mm below the palm face, as their
comments say. The quick test uses the init angles and one random configuration at a coarse
sampling; the slow one six configurations at the default sampling.
"""
import numpy as np
import pytest

from g4g_torch.hand.envelope import (EnvelopeThresholds, ball_reach, collision_geometry, default_configurations,
                                     measure_envelope)
from g4g_torch.hand.model import HandModel

HANDS = ["barrett", "allegro", "shadow", "leap"]
T = EnvelopeThresholds()


def _check(report):
    assert not report.failures(T), f"{report.name}: {report.failures(T)}\n{report.summary()}"
    # (a), (b), (c) spelled out
    assert report.max_contact_reach_m <= T.contact_reach_m + T.tolerance_m
    assert report.coverage >= T.coverage
    assert report.outside_grasp_max_m <= T.outside_grasp_max_m + T.tolerance_m
    # (d) the palm touch points: 5 mm below the palm face along the approach axis, reaching <= 2 mm beyond it
    assert report.palm_points, f"{report.name}: no palm touch point"
    for p in report.palm_points:
        assert abs(p.depth_along_approach_m - 0.005) < 2e-4, (report.name, p)
        assert p.reach_along_approach_m <= T.contact_reach_m + T.tolerance_m, (report.name, p)


@pytest.mark.parametrize("name", HANDS)
def test_envelope_quick(name):
    hand = HandModel.from_name(name)
    q = default_configurations(hand, n_random=1, seed=3)[1:]  # the init angles and one random configuration
    report = measure_envelope(hand, q, n_surface=1500, envelope_density=2e5, ball_directions=300)
    _check(report)
    assert report.configurations == 2
    assert set(report.links) >= {hand.tree.frame_body[c.frame] for c in hand.config.contacts}


@pytest.mark.slow
@pytest.mark.parametrize("name", HANDS)
def test_envelope_full(name):
    hand = HandModel.from_name(name)
    _check(measure_envelope(hand, default_configurations(hand, n_random=4, seed=11)))


def test_ball_reach_is_radius_minus_depth_for_one_capsule():
    """(a) for a point inside one convex geom: r' - depth."""
    hand = HandModel.from_name("allegro")
    geo = collision_geometry(hand, hand.q_init.double().numpy())
    g = next(i for i, b in enumerate(geo.bodies) if b == "mf_medial")
    axis, centre = geo.rot[g][:, 2], geo.pos[g]
    radial = geo.rot[g][:, 0]
    p = centre + 0.004 * radial  # 4 mm off the axis of a 12.5 mm capsule, at mid-length
    r = ball_reach(geo, p, 0.010, geoms=[g])
    assert r == pytest.approx(0.010 - (0.0125 - 0.004), abs=2e-5)
    assert np.isclose(np.linalg.norm(axis), 1.0)


def test_old_point_set_fails_the_thresholds(tmp_path):
    """The measure separates: a contact radius 3 mm larger and 3 mm fatter spheres fail (a) and (c)."""
    import yaml

    hand = HandModel.from_name("barrett")
    src = hand.config.path
    doc = yaml.safe_load(src.read_text())
    doc["model"] = str(src.parent / doc["model"])
    for c in doc["contacts"]:
        c["radius"] += 0.003
    for s in doc["spheres"]:
        s["radius"] += 0.003
    p = tmp_path / "config.yaml"
    p.write_text(yaml.safe_dump(doc))
    fat = HandModel.from_config(p)
    report = measure_envelope(fat, default_configurations(fat, n_random=0)[1:], n_surface=1000,
                              envelope_density=2e5, ball_directions=200)
    text = " ".join(report.failures(T))
    assert "reaches" in text and "outside on a grasping face" in text
