"""MuJoCo on the work of `musclewrap bench`'s cylinder_moment_arms workload: the same 64 lines
(attachments as bench.rs's synthetic_model places them) over one cylinder of radius 0.02 on a
hinge, at the same poses, a length and its Jacobian each (mj_tendon), one thread.

    pip install mujoco numpy       # not a dependency of musclewrap
    python benches/mujoco_cylinder.py [--evals 1000000] [--reps 5]

Prints the median ns per tendon of mj_kinematics + mj_comPos + mj_tendon, of the first two
alone, and so of mj_tendon (the wrap and the Jacobian).
"""

import argparse
import math
import statistics
import time

import mujoco
import numpy as np


def model_xml(n: int) -> str:
    sites_upper, sites_lower, tendons = [], [], []
    for k in range(n):
        t = k / n
        a, b = 2 * math.pi * t, 1.0 + 2.0 * t
        o = (0.05 * math.cos(b), 0.08 + 0.02 * math.sin(a), -0.03 + 0.02 * math.cos(a))
        i = (0.04 * math.cos(a), -0.09 - 0.01 * math.sin(b), 0.03 - 0.02 * math.sin(a))
        sites_upper.append(f'<site name="o{k}" pos="{o[0]} {o[1]} {o[2]}"/>')
        sites_lower.append(f'<site name="i{k}" pos="{i[0]} {i[1]} {i[2]}"/>')
        tendons.append(f'<spatial name="m{k}"><site site="o{k}"/><geom geom="cyl"/><site site="i{k}"/></spatial>')
    return f"""<mujoco>
  <worldbody>
    <body name="upper">
      <geom name="cyl" type="cylinder" size="0.02 0.5" contype="0" conaffinity="0"/>
      {''.join(sites_upper)}
      <body name="lower">
        <joint name="q" type="hinge" axis="0 0 1" range="-180 180"/>
        <geom type="sphere" size="0.001" contype="0" conaffinity="0"/>
        {''.join(sites_lower)}
      </body>
    </body>
  </worldbody>
  <tendon>{''.join(tendons)}</tendon>
</mujoco>"""


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--evals", type=int, default=1_000_000)
    ap.add_argument("--reps", type=int, default=5)
    args = ap.parse_args()
    n = 64
    m = mujoco.MjModel.from_xml_string(model_xml(n))
    d = mujoco.MjData(m)
    poses = np.radians(np.linspace(-180.0, 180.0, args.evals // n))

    def run(with_tendon: bool) -> float:
        start = time.perf_counter()
        for q in poses:
            d.qpos[0] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            if with_tendon:
                mujoco.mj_tendon(m, d)
        return time.perf_counter() - start

    evals = len(poses) * n
    run(True)
    full = statistics.median(run(True) for _ in range(args.reps))
    base = statistics.median(run(False) for _ in range(args.reps))
    d.qpos[0] = 0.3
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    mujoco.mj_tendon(m, d)
    print(f"MuJoCo {mujoco.__version__}, {n} tendons over a cylinder, {len(poses)} poses ({evals} tendon evaluations), median of {args.reps}, one thread")
    print(f"  mj_kinematics + mj_comPos + mj_tendon  {1e9 * full / evals:7.1f} ns a tendon")
    print(f"  mj_kinematics + mj_comPos              {1e9 * base / evals:7.1f} ns a tendon")
    print(f"  so mj_tendon (wrap, length, Jacobian)  {1e9 * (full - base) / evals:7.1f} ns a tendon")
    print(f"  (at q = 0.3 rad: {int(np.sum(d.wrap_obj[:] >= 0))} wrap points active, lengths {d.ten_length[:3]})")


if __name__ == "__main__":
    main()
