#!/usr/bin/env python
"""Where one grasp's disturbance test spends its time: MuJoCo steps per simulated step (the
clamped PD's retakes) and MuJoCo's own timers per step.

    python experiments/sim_retakes/profile.py runs/full20/runs/shadow/game/seed_0/grasps/contactdb+apple/chunk_00000.npz

It simulates the first grasp of the file under 'dro' with a 1 s grasp phase and six 0.2 s
pushes (the protocol's stepping, shorter pushes) and prints one JSON line.
"""
from __future__ import annotations

import json
import sys
import time
from collections import Counter

import mujoco


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if len(argv) != 1:
        raise SystemExit(__doc__)
    import g4g_torch.sim.evaluate as E
    from g4g_torch.data.evaluate import load_eval_inputs

    _, hand, obj, qpos = load_eval_inputs(argv[0])
    made, calls, per_step = [], [0], []
    init, roll, step = E.PDStepper.__init__, E.PDStepper._roll, E.PDStepper.step

    def _init(self, *a, **k):
        init(self, *a, **k)
        made.append(self)

    def _roll(self, *a):
        calls[0] += 1
        return roll(self, *a)

    def _step(self, *a):
        n0 = calls[0]
        r = step(self, *a)
        per_step.append(calls[0] - n0)
        return r

    E.PDStepper.__init__, E.PDStepper._roll, E.PDStepper.step = _init, _roll, _step
    cfg = E.SimConfig(grasp_s=1.0, push_s=0.2, run_both=False)
    t0 = time.perf_counter()
    E.evaluate(hand, obj, qpos[:1], cfg)
    wall = time.perf_counter() - t0
    d = made[0].datas[0]
    n = d.timer[mujoco.mjtTimer.mjTIMER_STEP].number
    ms = {mujoco.mjtTimer(i).name[len("mjTIMER_"):].lower(): 1e3 * d.timer[i].duration / max(n, 1)
          for i in range(len(d.timer)) if d.timer[i].duration > 0}
    hist = Counter(per_step)
    print(json.dumps({"file": argv[0], "wall_s": wall, "steps": len(per_step), "mujoco_steps": int(n),
                      "mujoco_steps_per_step": n / max(len(per_step), 1),
                      "steps_using_every_retake": hist.get(1 + E.PDStepper.RETAKES, 0) / max(len(per_step), 1),
                      "ms_per_mujoco_step": {k: round(v, 4) for k, v in ms.items()}}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
