"""Headless drawings of a hand's point set (matplotlib, Agg backend)."""
from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Optional, Sequence

import numpy as np
import torch

from g4g_torch.hand.model import HandModel, PointSet

__all__ = ["draw_hand", "save_figure_atomic"]


def _sphere_mesh(c, r, n=12):
    u, v = np.meshgrid(np.linspace(0, 2 * math.pi, n), np.linspace(0, math.pi, n // 2 + 1))
    return (c[0] + r * np.cos(u) * np.sin(v), c[1] + r * np.sin(u) * np.sin(v), c[2] + r * np.cos(v))


def _ellipsoid_mesh(f0, f1, b, n=14):
    mid, half = (f0 + f1) / 2, (f1 - f0) / 2
    c = np.linalg.norm(half)
    A = math.sqrt(b * b + c * c)
    u = half / c if c > 1e-12 else np.array([0.0, 0.0, 1.0])
    tmp = np.array([1.0, 0, 0]) if abs(u[0]) < 0.9 else np.array([0, 1.0, 0])
    e1 = np.cross(u, tmp)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    th, ph = np.meshgrid(np.linspace(0, math.pi, n), np.linspace(0, 2 * math.pi, n))
    pts = (mid[:, None, None] + A * np.cos(th)[None] * u[:, None, None]
           + b * np.sin(th)[None] * (np.cos(ph)[None] * e1[:, None, None] + np.sin(ph)[None] * e2[:, None, None]))
    return pts[0], pts[1], pts[2]


def draw_point_set(ax, ps: PointSet, index: int = 0, surface: Optional[np.ndarray] = None,
                   object_points: Optional[np.ndarray] = None):
    """Draw one sample of a point set on a 3-D matplotlib axis."""
    if surface is not None and len(surface):
        ax.scatter(*surface.T, s=0.3, c="0.55", alpha=0.35, depthshade=False, label="collision geometry")
    if object_points is not None and len(object_points):
        ax.scatter(*object_points.T, s=1.0, c="tab:orange", alpha=0.6, depthshade=False, label="object")
    sp = ps.spheres[index].detach().cpu().double().numpy()
    for c, r in zip(sp, ps.sphere_radii.detach().cpu().double().numpy()):
        ax.plot_wireframe(*_sphere_mesh(c, r), color="tab:blue", linewidth=0.3, alpha=0.6)
    fo = ps.foci[index].detach().cpu().double().numpy()
    for (f0, f1), b in zip(fo, ps.ellipsoid_radii.detach().cpu().double().numpy()):
        ax.plot_wireframe(*_ellipsoid_mesh(f0, f1, b), color="tab:green", linewidth=0.3, alpha=0.5)
    ct = ps.contacts[index].detach().cpu().double().numpy()
    ax.scatter(*ct.T, s=30, c="tab:red", marker="*", depthshade=False, label="contact points")


def _equal_axes(ax, pts: np.ndarray):
    lo, hi = pts.min(0), pts.max(0)
    c, r = (lo + hi) / 2, (hi - lo).max() / 2 + 0.01
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")


def save_figure_atomic(fig, out: os.PathLike, dpi: int = 110):
    """Save a figure through a temporary file and a rename (:func:`g4g_torch.util.files.atomic_write`),
    so no half-written file remains."""
    from g4g_torch.util.files import atomic_write

    out = Path(out)
    atomic_write(out, lambda tmp: fig.savefig(tmp, dpi=dpi), suffix=out.suffix or ".png")


def draw_hand(hand: HandModel, out: os.PathLike, q: Optional[np.ndarray] = None,
              views: Sequence[tuple] = ((20, -60), (20, 30), (0, 0))):
    """Draw the hand at joint angles q (default: init) with its collision geometry and point set."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from g4g_torch.hand.checks import sample_collision_surface

    if q is None:
        q = hand.q_init.detach().cpu().double().numpy()
    h64 = HandModel(hand.config, dtype=torch.float64)
    with torch.no_grad():
        ps = h64(torch.zeros(1, 3, dtype=torch.float64), torch.eye(3, dtype=torch.float64)[None],
                 torch.as_tensor(np.asarray(q, dtype=np.float64))[None])
    surf = sample_collision_surface(hand, np.asarray(q, dtype=np.float64), n=6000)
    allpts = np.concatenate([surf, ps.spheres[0].numpy(), ps.foci[0].reshape(-1, 3).numpy(),
                             ps.contacts[0].numpy()]) if len(surf) else ps.contacts[0].numpy()
    fig = plt.figure(figsize=(5 * len(views), 5.4))
    for i, (elev, azim) in enumerate(views):
        ax = fig.add_subplot(1, len(views), i + 1, projection="3d")
        draw_point_set(ax, ps, surface=surf)
        _equal_axes(ax, allpts)
        ax.view_init(elev=elev, azim=azim)
        if i == 0:
            ax.legend(loc="upper left", fontsize=7)
    fig.suptitle(f"{hand.name}: {hand.K} spheres (blue), {hand.L} ellipsoids (green), "
                 f"{hand.Kc} contact points (red), collision geometry (grey)", fontsize=10)
    fig.tight_layout()
    save_figure_atomic(fig, out)
    plt.close(fig)


def draw_grasp(path, index: int, out: os.PathLike):
    """Draw grasp ``index`` of a grasp file, a ``g4g generate`` chunk, or a whole ``g4g generate``
    output folder (``index`` counts over all its chunks, in :func:`~g4g_torch.data.schema.grasp_files`'
    order): the hand's point set and the object's point cloud.

    The scene is rebuilt from the file: the robot (a shipped name, else the config path it was
    made with), the object (built-in name, or mesh path and scale) and the point-cloud seed.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from g4g_torch.data.schema import load_scene, locate
    from g4g_torch.util.se3 import quaternion_to_matrix

    file, index, _ = locate(path, index)  # ValueError naming the path when out of range
    g, hand, obj, clouds = load_scene(file)
    robot = str(g["robot"])
    cloud = clouds[index].numpy()
    qpos = torch.as_tensor(g["qpos"][index:index + 1], dtype=torch.float64)
    with torch.no_grad():
        ps = hand(qpos[:, :3], quaternion_to_matrix(qpos[:, 3:7]), qpos[:, 7:])
    fig = plt.figure(figsize=(10, 5.4))
    for i, (elev, azim) in enumerate(((20, -60), (20, 120))):
        ax = fig.add_subplot(1, 2, i + 1, projection="3d")
        draw_point_set(ax, ps, object_points=cloud)
        _equal_axes(ax, np.concatenate([cloud, ps.contacts[0].numpy(), ps.spheres[0].numpy(),
                                        ps.foci[0].reshape(-1, 3).numpy()]))
        ax.view_init(elev=elev, azim=azim)
        if i == 0:
            ax.legend(loc="upper left", fontsize=7)
    status = str(g["status"][index])
    if bool(g["certified"]):
        esc = f"certificate escape {float(g['certificate_escape'][index]):.4g}"
    else:
        esc = f"escape {float(g['escape'][index]):.4g}"
    fig.suptitle(f"{robot} / {g['object_name']} / grasp {int(g['grasp_index'][index])}: {status}, {esc}", fontsize=10)
    fig.tight_layout()
    save_figure_atomic(fig, out)
    plt.close(fig)
