"""GraspSolverCfg, nested per part of the solver (ibr, al, p1, p2): the paper's defaults, the
ALSettings it builds, its checks, the dotted ``--solver`` keys and the keys of the former flat
config."""
import dataclasses
import json
import re

import pytest

from g4g_torch.game.al import ALSettings
from g4g_torch.solver import ALCfg, GraspSolverCfg, IBRCfg, Player1Cfg, Player2Cfg
from g4g_torch.solver.options import RENAMED, as_options, option_keys, parse_options, renamed, solver_cfg

#: the fields of the former flat GraspSolverCfg
FLAT = ("method num_points T ibr_eps ibr_eps_prime eps_rotation eps_translation C_tol phi_tol rel_improvement W1 W2 "
        "rho0 rho_factor rho_max inner_iters inner_solver p1_inner_iters p1_min_outer p2_min_outer p2_starts "
        "p1_escape_points p1_escape_margin p1_rescue_scale screen_margin jitter_rotation "
        "jitter_translation device dtype threads tune_malloc").split()


def test_defaults_are_the_papers_parameters():
    cfg = GraspSolverCfg()
    assert (cfg.ibr.T, cfg.ibr.eps, cfg.ibr.eps_prime) == (10, 1e-3, 1e-5)
    assert (cfg.p1.W, cfg.p2.W) == (100, 100)
    assert (cfg.p1.C_tol, cfg.p2.phi_tol) == (1e-5, 1e-5)
    assert (cfg.al.rho0, cfg.al.rho_factor, cfg.al.rel_improvement) == (1.0, 10.0, 1e-2)
    assert cfg.p2.eps == [0.01] * 3 + [0.005] * 3
    assert isinstance(cfg.ibr, IBRCfg) and isinstance(cfg.al, ALCfg)
    assert isinstance(cfg.p1, Player1Cfg) and isinstance(cfg.p2, Player2Cfg)
    assert GraspSolverCfg().p1 is not cfg.p1  # each config its own groups


def test_defaults_are_those_of_the_flat_config():
    """Every value of the flat config, by its new key (the departures' defaults included)."""
    flat = {"method": "game", "num_points": 512, "T": 10, "ibr_eps": 1e-3, "ibr_eps_prime": 1e-5,
            "eps_rotation": 0.01, "eps_translation": 0.005, "C_tol": 1e-5, "phi_tol": 1e-5,
            "rel_improvement": 1e-2, "W1": 100, "W2": 100, "rho0": 1.0, "rho_factor": 10.0, "rho_max": 1e8,
            "inner_iters": 30, "inner_solver": "batched", "p1_inner_iters": None, "p1_min_outer": 4,
            "p2_min_outer": 4, "p2_starts": 4, "p1_escape_points": 32, "p1_escape_margin": 1e-4,
            "p1_rescue_scale": 10.0, "screen_margin": 3e-3, "jitter_rotation": 0.2, "jitter_translation": 0.01,
            "device": "cpu", "dtype": "float32", "threads": 1, "tune_malloc": True}
    assert sorted(flat) == sorted(FLAT)
    now = as_options(GraspSolverCfg())
    assert {RENAMED.get(k, k): v for k, v in flat.items()} == now


def test_settings_are_the_flat_configs():
    """p1_settings / p2_settings: the ALSettings the flat config built from its defaults."""
    cfg = GraspSolverCfg()
    assert cfg.p1_settings() == ALSettings(tol=1e-5, rel_improvement=1e-2, max_outer=100, rho0=1.0, rho_factor=10.0,
                                           rho_max=1e8, inner_iters=30, min_outer=4, inner="batched")
    assert cfg.p2_settings() == ALSettings(tol=1e-5, rel_improvement=1e-2, max_outer=100, rho0=1.0, rho_factor=10.0,
                                           rho_max=1e8, inner_iters=30, min_outer=4, inner="batched")
    c = GraspSolverCfg(al=ALCfg(rho0=2.0, inner_iters=12, inner_solver="torch"),
                       p1=Player1Cfg(W=7, C_tol=1e-4, inner_iters=5, min_outer=2),
                       p2=Player2Cfg(W=9, phi_tol=1e-6, min_outer=3))
    assert c.p1_settings() == ALSettings(tol=1e-4, rel_improvement=1e-2, max_outer=7, rho0=2.0, rho_factor=10.0,
                                         rho_max=1e8, inner_iters=5, min_outer=2, inner="torch")
    assert c.p2_settings() == ALSettings(tol=1e-6, rel_improvement=1e-2, max_outer=9, rho0=2.0, rho_factor=10.0,
                                         rho_max=1e8, inner_iters=12, min_outer=3, inner="torch")


@pytest.mark.parametrize("make, message", [
    (lambda: GraspSolverCfg(num_points=0), "num_points must be >= 1, got 0"),
    (lambda: GraspSolverCfg(method="p2"), "method must be 'game' or 'player1', got 'p2'"),
    (lambda: GraspSolverCfg(dtype="float16"), "dtype must be 'float32' or 'float64', got 'float16'"),
    (lambda: GraspSolverCfg(tune_malloc="False"), "tune_malloc must be true or false, got 'False'"),
    (lambda: IBRCfg(T=0), "ibr.T must be >= 1, got 0"),
    (lambda: ALCfg(inner_iters=0), "al.inner_iters must be >= 1, got 0"),
    (lambda: ALCfg(inner_solver="newton"), "al.inner_solver must be 'batched' or 'torch', got 'newton'"),
    (lambda: ALCfg(screen_margin=0.0), "al.screen_margin must be > 0 (m) or None, got 0.0"),
    (lambda: Player1Cfg(W=0), "p1.W must be >= 1, got 0"),
    (lambda: Player1Cfg(inner_iters=0), "p1.inner_iters must be >= 1 or None, got 0"),
    (lambda: Player1Cfg(rescue_scale=0.0), "p1.rescue_scale must be > 0 or None, got 0.0"),
    (lambda: Player2Cfg(W=0), "p2.W must be >= 1, got 0"),
    (lambda: Player2Cfg(starts=0), "p2.starts must be >= 1, got 0"),
    (lambda: GraspSolverCfg(p1={"W": 3}), "p1 must be a Player1Cfg, got dict"),
    (lambda: GraspSolverCfg().replace(**{"p2.W": 0}), "p2.W must be >= 1, got 0"),
])
def test_checks_name_the_dotted_key(make, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        make()


def test_replace_sets_fields_by_dotted_keys():
    cfg = GraspSolverCfg()
    new = cfg.replace(**{"ibr.T": 5, "p1.rescue_scale": None, "dtype": "float64", "al.inner_solver": "torch"})
    assert (new.ibr.T, new.p1.rescue_scale, new.dtype, new.al.inner_solver) == (5, None, "float64", "torch")
    assert new.p1.W == 100 and new.p2 == cfg.p2 and new.p2 is not cfg.p2  # copied, not shared
    assert as_options(cfg) == as_options(GraspSolverCfg())  # the original is left as it was
    assert cfg.replace(p1=Player1Cfg(W=3)).p1 == Player1Cfg(W=3)
    with pytest.raises(ValueError, match=re.escape("'W1' is not a GraspSolverCfg field (a group's field is dotted")):
        cfg.replace(W1=3)
    with pytest.raises(ValueError, match=re.escape("'p1.nope' is not a GraspSolverCfg field")):
        cfg.replace(**{"p1.nope": 3})
    with pytest.raises(ValueError, match="give the group or its fields"):
        cfg.replace(**{"p1": Player1Cfg(), "p1.W": 3})


def test_solver_options_take_dotted_keys():
    opts = parse_options(["p1.rescue_scale=null", "ibr.T=5", "al.inner_solver=torch", "p2.starts=8",
                          "dtype=float64", "num_points=256", "p2.eps_rotation=0"], "--solver")
    cfg = solver_cfg(opts, "--solver", method="player1")
    assert cfg.p1.rescue_scale is None and cfg.ibr.T == 5 and cfg.al.inner_solver == "torch"
    assert cfg.p2.starts == 8 and cfg.dtype == "float64" and cfg.num_points == 256
    assert cfg.p2.eps_rotation == 0.0 and isinstance(cfg.p2.eps_rotation, float)  # int -> float
    assert cfg == GraspSolverCfg(method="player1", dtype="float64", num_points=256, ibr=IBRCfg(T=5),
                                 al=ALCfg(inner_solver="torch"), p1=Player1Cfg(rescue_scale=None),
                                 p2=Player2Cfg(starts=8, eps_rotation=0.0))
    assert solver_cfg(as_options(cfg)) == cfg
    # a caller's own flags, dotted
    assert solver_cfg({}, "--solver", **{"ibr.T": 3, "p2.starts": 2}).p2.starts == 2
    with pytest.raises(ValueError, match=re.escape("--solver ibr.T=4: 'ibr.T' is set by its own option here (to 3)")):
        solver_cfg({"ibr.T": 4}, "--solver", **{"ibr.T": 3})


@pytest.mark.parametrize("opts, message", [
    ({"p2.starts": "many"}, "--solver p2.starts='many': p2.starts must be an integer, got str 'many'"),
    ({"p1.rescue_scale": "off"}, "--solver p1.rescue_scale='off': p1.rescue_scale must be a number or null"),
    ({"al.screen_margin": True}, "al.screen_margin=True: al.screen_margin must be a number or null"),
    ({"ibr.eps": [1]}, "ibr.eps=[1]: ibr.eps must be a number, got list [1]"),
    ({"al.inner_solver": 1}, "al.inner_solver=1: al.inner_solver must be a string"),
    ({"p1.W": 0}, "--solver p1.W=0: p1.W must be >= 1, got 0"),
    ({"p1": {"W": 3}}, "'p1' is a group of fields: set each by its dotted key, e.g. p1.W"),
    ({"ibr.rounds": 3}, "'ibr.rounds' is not a GraspSolverCfg field to set here; fields: method, "),
])
def test_solver_options_check_nested_values(opts, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        solver_cfg(opts, "--solver")


def test_old_flat_keys_name_their_new_key():
    assert sorted(set(FLAT) - set(RENAMED)) == sorted(k for k in option_keys() if "." not in k)
    assert sorted(RENAMED.values()) == sorted(k for k in option_keys() if "." in k)
    for old, new in RENAMED.items():
        with pytest.raises(ValueError, match=re.escape(f"--solver {old}: now {new}")):
            solver_cfg({old: 1}, "--solver")
    assert renamed("p1_rescue_scale") == "p1.rescue_scale" and renamed("W1") == "p1.W" and renamed("dtype") is None
    with pytest.raises(ValueError, match=re.escape("solver option W1: now p1.W")):
        from g4g_torch.data.generate import GenerateConfig

        GenerateConfig(robot="barrett", solver={"W1": 3}).solver_cfg()


def test_grasp_file_config_is_nested():
    """asdict of the config (what grasp files and run configs store) is nested by group."""
    d = json.loads(json.dumps(dataclasses.asdict(GraspSolverCfg()), default=str))
    assert d["ibr"] == {"T": 10, "eps": 1e-3, "eps_prime": 1e-5}
    assert d["p1"]["W"] == 100 and d["p2"]["starts"] == 4 and d["al"]["inner_solver"] == "batched"
    assert "W1" not in d and "_prefix" not in d["p1"]


def test_resume_of_a_run_with_the_flat_solver_config_is_refused(tmp_path):
    from g4g_torch.data.generate import GenerateConfig, ResumeError, generate

    out = tmp_path / "old"
    out.mkdir()
    (out / "config.json").write_text(json.dumps({"config_hash": "0123456789abcdef", "config": {
        "solver": {"method": "player1", "T": 10, "W1": 100, "p1_rescue_scale": 10.0}}}))
    cfg = GenerateConfig(robot="barrett", objects="cube_small", grasps_per_object=1, batch_size=1, method="player1")
    with pytest.raises(ResumeError, match=r"flat solver config of an older g4g_torch \(T, W1, p1_rescue_scale, "
                                          r"\.\.\.; now ibr\.T, p1\.W, p1\.rescue_scale"):
        generate(cfg, out, resume=True, progress=False)
