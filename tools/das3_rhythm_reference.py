#!/usr/bin/env python3
"""DAS3's muscle lengths and moment arms along a shoulder rhythm, computed by OpenSim: the
reference that tests/rhythm.rs holds K2's moment-arm signs to (both models along the same
motion, thoracohumeral elevation in one plane).

The motion: the humerus in the thorax H = Ry(Hy) Rz(Hz) Ry(Hyy) (degrees; Hy the plane of
elevation, Hz the elevation, Hyy the axial rotation), the clavicle and scapula by de Groot &
Brand (2001) with DAS3's rest angles, as DAS3's own pose files were made (src/model/rhythm.rs;
tests/rhythm.rs checks those files to 1.4e-6 deg):
    Cy = -4.983 + 0.120 Hy - 0.242 Hz + 0.851 C0y     Sy = -1.203 + 0.140 Hy - 0.049 Hz + 0.901 S0y
    Cz =  3.917 - 0.046 Hy + 0.123 Hz + 0.493 C0z     Sz =  3.095 - 0.079 Hy + 0.396 Hz + 0.414 S0z
                                                      Sx =  0.659 - 0.028 Hy + 0.184 Hz + 0.886 S0x
and the clavicle's axial rotation Cx, which the regression does not give, from a least-squares
fit to DAS3's own pose files (Cx = 4.509 - 0.0646 Hy + 0.4646 Hz, 1.3 deg rms over their
101,039 rhythm rows). DAS3's coordinates: SC = C (Y-Z-X), AC = C^T S (Y-Z-X), GH = S^T H
(Y-Z-Y); the elbow and forearm at their defaults.

Moment arms about the elevation are total derivatives along the motion: -dL/dHz (per radian)
by central differences of OpenSim's lengths, Hz +- 1e-4 rad.

Usage (OpenSim 4.6 from PyPI, as tools/opensim_reference.py says):
    /tmp/osim/bin/python tools/das3_rhythm_reference.py ../shared/models/das3/das3.osim \
        --plane 35 --axial -35 --out tests/data/opensim/das3_rhythm_reference.json
"""
import argparse
import json

import numpy as np

C0 = np.array([-28.573324, 11.679804, 7.4820950])
S0 = np.array([32.047376, 10.669100, -10.320259])


def rot(axis, a):
    c, s = np.cos(a), np.sin(a)
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def yzx_angles(m):
    """R = Ry(a) Rz(b) Rx(c)."""
    return np.array([np.arctan2(-m[2, 0], m[0, 0]), np.arcsin(np.clip(m[1, 0], -1, 1)), np.arctan2(-m[1, 2], m[1, 1])])


def yzy_angles(m):
    """R = Ry(a) Rz(b) Ry(c)."""
    return np.array([np.arctan2(m[2, 1], -m[0, 1]), np.arccos(np.clip(m[1, 1], -1, 1)), np.arctan2(m[1, 2], m[1, 0])])


def das3_pose(hy, hz, hyy):
    """DAS3's nine shoulder coordinates (radians) at the humerus's thoracic angles (degrees)."""
    cy = -4.983 + 0.120 * hy - 0.242 * hz + 0.851 * C0[0]
    cz = 3.917 - 0.046 * hy + 0.123 * hz + 0.493 * C0[1]
    cx = 4.509 - 0.0646 * hy + 0.4646 * hz
    sy = -1.203 + 0.140 * hy - 0.049 * hz + 0.901 * S0[0]
    sz = 3.095 - 0.079 * hy + 0.396 * hz + 0.414 * S0[1]
    sx = 0.659 - 0.028 * hy + 0.184 * hz + 0.886 * S0[2]
    r = np.radians
    c = rot("y", r(cy)) @ rot("z", r(cz)) @ rot("x", r(cx))
    s = rot("y", r(sy)) @ rot("z", r(sz)) @ rot("x", r(sx))
    h = rot("y", r(hy)) @ rot("z", r(hz)) @ rot("y", r(hyy))
    return np.concatenate([yzx_angles(c), yzx_angles(c.T @ s), yzy_angles(s.T @ h)])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("model")
    ap.add_argument("--plane", type=float, default=35.0, help="plane of elevation Hy, degrees")
    ap.add_argument("--axial", type=float, default=-35.0, help="axial rotation Hyy, degrees")
    ap.add_argument("--start", type=float, default=5.0)
    ap.add_argument("--stop", type=float, default=120.0)
    ap.add_argument("--step", type=float, default=1.0)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()

    import opensim as osim
    osim.Logger.setLevelString("error")
    model = osim.Model(args.model)
    state = model.initSystem()
    cs = model.getCoordinateSet()
    shoulder = ["SC_y", "SC_z", "SC_x", "AC_y", "AC_z", "AC_x", "GH_y", "GH_z", "GH_yy"]
    forces = model.getForceSet()
    paths = []
    for i in range(forces.getSize()):
        f = forces.get(i)
        m = osim.PathActuator.safeDownCast(f)
        if m is not None:
            paths.append((f.getName(), m.getGeometryPath()))

    def lengths(hz):
        q = das3_pose(args.plane, hz, args.axial)
        for name, v in zip(shoulder, q):
            cs.get(name).setValue(state, float(v), False)
        model.realizePosition(state)
        return [g.getLength(state) for _, g in paths], q

    h = 1e-4
    elevations = list(np.arange(args.start, args.stop + args.step / 2, args.step))
    out = dict(opensim=osim.GetVersionAndDate(), model=args.model.split("/")[-1], plane=args.plane,
               axial=args.axial, coordinates=shoulder, paths=[n for n, _ in paths],
               elevations=elevations, poses=[], lengths=[], moment_arms=[])
    for e in elevations:
        l0, q = lengths(e)
        lp, _ = lengths(e + np.degrees(h))
        lm, _ = lengths(e - np.degrees(h))
        out["poses"].append([float(v) for v in q])
        out["lengths"].append(l0)
        out["moment_arms"].append([-(a - b) / (2 * h) for a, b in zip(lp, lm)])
    with open(args.out, "w") as f:
        json.dump(out, f)
    print(f"{len(elevations)} elevations x {len(paths)} paths -> {args.out}")


if __name__ == "__main__":
    main()
