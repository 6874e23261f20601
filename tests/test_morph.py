"""Morph sequences (g4g_torch.objects.morph), the solver's warm start, and the online loop
(g4g_torch.sim.online) on tiny settings."""
import numpy as np
import pytest
import trimesh

from g4g_torch.objects import ObjectModel
from g4g_torch.objects import morph as M

RES = 20  # grid cells along the longest side: small, for speed


def _seq(tmp_path, names=("cylinder_can", "cube_large", "sphere"), steps=3, **kw):
    shapes = [ObjectModel.builtin(n, num_surface_samples=256) for n in names]
    return shapes, M.morph_sequence(shapes, steps=steps, resolution=RES, cache_dir=tmp_path, **kw)


def _hausdorff(a: trimesh.Trimesh, b: trimesh.Trimesh, n=3000) -> float:
    from scipy.spatial import cKDTree

    pa = trimesh.sample.sample_surface(a, n, seed=0)[0]
    pb = trimesh.sample.sample_surface(b, n, seed=0)[0]
    return max(cKDTree(pb).query(pa)[0].max(), cKDTree(pa).query(pb)[0].max())


def test_intermediates_are_watertight_and_between_the_end_volumes(tmp_path):
    shapes, seq = _seq(tmp_path)
    assert len(seq) == 1 + 3 * 2 and seq.names == ["cylinder_can", "cube_large", "sphere"]
    for f in seq.frames:
        assert f.mesh.is_watertight, f.index
        assert f.pieces and all(p.is_convex for p in f.pieces)
        a, b = seq.end_volumes[f.segment], seq.end_volumes[f.segment + 1]
        lo, hi = min(a, b), max(a, b)
        assert 0.85 * lo <= f.volume <= 1.15 * hi, (f.index, f.volume, lo, hi)
        # the block pieces cover the solid and overfill it by a bounded amount
        assert f.volume * 0.98 <= sum(p.volume for p in f.pieces) <= 1.6 * f.volume
    assert [f.segment for f in seq.frames] == [0, 0, 0, 0, 1, 1, 1]


def test_endpoints_reproduce_the_end_shapes(tmp_path):
    shapes, seq = _seq(tmp_path)
    cell = seq.meta["cell_m"]
    for k, obj in enumerate(shapes):
        f = seq[seq.shape_frame(k)]
        assert f.t in (0.0, 1.0)
        assert abs(f.volume - obj.volume) / obj.volume < 0.12, (k, f.volume, obj.volume)
        assert _hausdorff(f.mesh, obj.mesh) < 1.5 * cell, k
    # the sequence shares one frame: every shape centred at its bounding-box centre
    for f in seq.frames:
        assert np.abs(f.mesh.bounds.mean(axis=0)).max() < cell


def test_cache_hit_loads_without_rebuilding(tmp_path, monkeypatch):
    shapes, seq = _seq(tmp_path, names=("cube_large", "sphere"), steps=2)
    assert not seq.from_cache and (seq.cache_dir / "meta.json").is_file()

    def boom(*a, **k):
        raise AssertionError("rebuilt instead of read from the cache")

    monkeypatch.setattr(M, "_extract", boom)
    again = M.morph_sequence(shapes, steps=2, resolution=RES, cache_dir=tmp_path)
    assert again.from_cache and again.cache_dir == seq.cache_dir
    for a, b in zip(seq.frames, again.frames):
        np.testing.assert_allclose(a.mesh.vertices, b.mesh.vertices)
        assert len(a.pieces) == len(b.pieces)
    # another setting is another key
    monkeypatch.undo()
    other = M.morph_sequence(shapes, steps=1, resolution=RES, cache_dir=tmp_path)
    assert not other.from_cache and other.cache_dir != seq.cache_dir
    obj = again.object_model(1, num_surface_samples=128)
    assert obj.is_watertight and len(obj.convex_pieces) == len(again[1].pieces)


def test_bad_input_names_the_shape_and_value(tmp_path):
    box = trimesh.creation.box(extents=[0.05, 0.05, 0.05])
    open_box = trimesh.Trimesh(box.vertices, box.faces[:-2], process=False)
    with pytest.raises(M.MorphError, match="lid.*not watertight"):
        M.morph_sequence([("cube", box), ("lid", open_box)], steps=1, resolution=RES, cache=False)
    with pytest.raises(M.MorphError, match="steps must be an int >= 1, got 0"):
        M.morph_sequence([box, box], steps=0, cache=False)
    with pytest.raises(M.MorphError, match="decomposition must be one of"):
        M.morph_sequence([box, box], steps=1, decomposition="vhacd", cache=False)
    with pytest.raises(M.MorphError, match="at least two shapes"):
        M.morph_sequence([box], cache=False)
    with pytest.raises(M.MorphError, match="shape 1: expected an ObjectModel"):
        M.morph_sequence([box, "sphere"], cache=False)


def test_signed_distance_sign_and_magnitude():
    box = trimesh.creation.box(extents=[0.1, 0.1, 0.1])
    pts = np.array([[0, 0, 0], [0.04, 0, 0], [0.07, 0, 0], [0, 0.1, 0]])
    sd = M.signed_distance(box, pts, spacing=0.002)
    np.testing.assert_allclose(sd, [-0.05, -0.01, 0.02, 0.05], atol=2e-3)


def test_default_shapes_falls_back_to_the_builtins(tmp_path):
    shapes, source = M.default_shapes(cmap_root=tmp_path, num_surface_samples=64)
    assert source == "builtin" and [s.name for s in shapes] == list(M.BUILTIN_SHAPES)


def test_default_shapes_uses_the_cmap_objects(reference_dir):
    root = reference_dir / "objects" / "cmap"
    if not all((root / s / f"{s.split('/')[1]}.stl").is_file() for s in M.PAPER_SHAPES):
        pytest.skip(f"{root}: the CMapDataset's morph objects are absent")
    shapes, source = M.default_shapes(cmap_root=root, num_surface_samples=64)
    assert source == "cmap" and [s.name for s in shapes] == ["water_bottle", "cylinder_medium", "mouse",
                                                               "rubiks_cube", "apple"]


# ----------------------------------------------------------------------------- the warm start


@pytest.mark.slow
def test_warm_start_from_a_solved_grasp_stays_near_it():
    import torch

    from g4g_torch.solver import ALCfg, GraspSolver, GraspSolverCfg, IBRCfg, Player1Cfg, Player2Cfg
    from g4g_torch.util.se3 import matrix_to_quaternion

    obj = ObjectModel.builtin("cylinder_can", num_surface_samples=2048)
    solver = GraspSolver("barrett", GraspSolverCfg(num_points=128, ibr=IBRCfg(T=2), al=ALCfg(inner_iters=10),
                                                   p1=Player1Cfg(W=10), p2=Player2Cfg(W=5, starts=1)))
    r = solver.solve(obj, num_grasps=1, seed=0)
    # the start is exactly the given configuration
    _, _, state, omega0 = solver.prepare(obj, 1, 0, init=r)
    trans, rot, q = state.pose(omega0)
    torch.testing.assert_close(trans, r.root_pos.to(trans.dtype), atol=1e-6, rtol=0)
    assert float((matrix_to_quaternion(rot) * r.root_quat.to(rot.dtype)).sum().abs()) > 1 - 1e-6
    torch.testing.assert_close(q, r.joint_angles.to(q.dtype), atol=1e-5, rtol=0)
    # ... and the solves from such starts stay near them, where cold solves of the same seeds land
    # farther (medians over four grasps: one warm solve may still move a few centimetres)
    warm, cold, joints = [], [], []
    for s in range(4):
        rs = r if s == 0 else solver.solve(obj, num_grasps=1, seed=s)
        w = solver.solve(obj, num_grasps=1, seed=s + 100, init={
            "root_pos": rs.root_pos[0], "root_quat": rs.root_quat[0], "joint_angles": rs.joint_angles[0]})
        c = solver.solve(obj, num_grasps=1, seed=s + 100)
        warm.append(float((w.root_pos - rs.root_pos).norm()))
        cold.append(float((c.root_pos - rs.root_pos).norm()))
        joints.append(float((w.joint_angles - rs.joint_angles).abs().max()))
    from statistics import median as med

    assert med(warm) < 0.015 and med(warm) < med(cold), (warm, cold)
    assert med(joints) < 0.3, joints
    again = solver.solve(obj, num_grasps=1, seed=0)  # the warm start does not leak into the next call
    assert torch.equal(again.qpos, r.qpos)
    with pytest.raises(ValueError, match=r"init\['joint_window'\] must be a positive number or None, got 0"):
        solver.prepare(obj, 1, 0, init={"root_pos": r.root_pos[0], "root_quat": r.root_quat[0],
                                        "joint_angles": r.joint_angles[0], "joint_window": 0})
    narrow = {"root_pos": r.root_pos[0], "root_quat": r.root_quat[0], "joint_angles": r.joint_angles[0],
              "translation_window": 0.004, "rotation_window": 0.05, "joint_window": 0.05}
    _, _, st, _ = solver.prepare(obj, 1, 0, init=narrow)
    width = (st.upper - st.lower)[0]
    torch.testing.assert_close(width[:3], torch.full((3,), 0.008, dtype=width.dtype), atol=1e-6, rtol=0)
    assert float(width[3:6].max()) <= 0.1 + 1e-6 and float(width[6:].max()) <= 0.1 + 1e-6
    n = solver.solve(obj, num_grasps=1, seed=1, init=narrow)
    assert float((n.root_pos - r.root_pos).abs().max()) <= 0.004 + 1e-5
    with pytest.raises(ValueError, match=r"init\['root_quat'\] must be finite with shape \(4,\)"):
        solver.solve(obj, num_grasps=1, init={"root_pos": [0, 0, 0], "root_quat": [1, 0, 0],
                                              "joint_angles": r.joint_angles[0]})


# ----------------------------------------------------------------------------- the online loop


@pytest.mark.slow
@pytest.mark.sim
def test_online_loop_smoke(tmp_path):
    from g4g_torch.sim.online import OnlineCfg, build_online_scene, run_online, set_frame
    from g4g_torch.solver import ALCfg, GraspSolver, GraspSolverCfg, IBRCfg, Player1Cfg, Player2Cfg

    shapes, seq = _seq(tmp_path, names=("cube_large", "sphere"), steps=2)
    solver = GraspSolver("barrett", GraspSolverCfg(num_points=64, ibr=IBRCfg(T=1), al=ALCfg(inner_iters=5),
                                                   p1=Player1Cfg(W=3), p2=Player2Cfg(W=3, starts=1)))
    cfg = OnlineCfg(segment_s=1.0, grasp_s=0.3, settle_s=0.2, hold_s=0.3, first_candidates=2, timing="realtime",
                    num_surface_samples=512)
    # only the current mesh's pieces collide
    scene = build_online_scene(solver.hand.config, seq, cfg)
    set_frame(scene, 2)
    m = scene.model
    for i, g in enumerate(scene.frame_geoms):
        assert (m.geom_contype[g] != 0).all() == (i == 2) and (m.geom_conaffinity[g] != 0).any() == (i == 2)
    assert abs(m.body_mass[scene.obj_body] - 500.0 * seq[2].volume) < 1e-9
    frames = []
    res = run_online(solver.hand.config, seq, solver, cfg, on_frame=lambda m, d, t: frames.append(t), frame_hz=10)
    met = res.metrics()
    assert met["solves"] >= 1 and len(res.solve_wall_s) == len(res.solve_sim_t) == len(res.solve_status)
    assert all(w > 0 for w in res.solve_wall_s)
    assert np.isfinite(res.drift_m).all() and np.isfinite(res.penetration_m).all()
    assert set(met) >= {"held", "dropped", "max_drift_m", "max_drift_deg", "max_penetration_m", "regrasps",
                        "deadline_misses"}
    if not res.dropped:  # the whole sequence was played
        assert res.frame.max() == len(seq) - 1 and res.sim_s >= 0.3 + 0.2 + 1.0 + 0.3 - 0.01
        assert met["solves"] >= 2
    assert frames and frames[0] <= 0.11
