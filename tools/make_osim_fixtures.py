#!/usr/bin/env python3
"""Writes the small OpenSim models of our own that tests/osim.rs holds musclewrap's OpenSim import
to, with the poses their references are computed at:

  tests/data/opensim/elements.osim (OpenSim 4.x), every element DAS3 does not use:
    - every joint type: WeldJoint, FreeJoint, CustomJoint (SimmSpline, PolynomialFunction,
      MultiplierFunction, LinearFunction and Constant axes, non-unit axes, a coordinate that drives
      its joint through functions only), PinJoint, SliderJoint, UniversalJoint, BallJoint,
      GimbalJoint, PlanarJoint; offset frames on both sides of each, a clamped and a locked
      coordinate;
    - a CoordinateCouplerConstraint;
    - a ConditionalPathPoint, MovingPathPoints (one as a path's last point), a PathPoint on an
      offset frame on an offset frame;
    - WrapSphere with quadrants, WrapCylinder with quadrants and all, WrapEllipsoid, a PathWrap
      range, two wraps on one segment, two wraps on two;
    - forces of four types with a GeometryPath: Thelen2003Muscle, PathActuator, Ligament,
      PathSpring; one straight path across every joint.
  tests/data/opensim/elements_poses.json: 120 poses in radians, the last 30 beyond every range,
    the coupler's dependent coordinate set from it.

Then OpenSim's answers (OpenSim 4.6 from PyPI, as tools/opensim_reference.py says):
    /tmp/osim/bin/python tools/opensim_reference.py tests/data/opensim/elements.osim \
        --poses-json tests/data/opensim/elements_poses.json --out tests/data/opensim/elements_reference.json

The models are written as XML text here (OpenSim's Python API takes ownership of functions in ways
that crash); OpenSim reads them as they are. Usage: python3 tools/make_osim_fixtures.py
"""
import json
import os
import random
B = lambda n: f'<Body name="{n}"><mass>1</mass><mass_center>0 0 0</mass_center><inertia>0.01 0.01 0.01 0 0 0</inertia>{{}}</Body>'
def frame(name, parent, t, o):
    return f'<PhysicalOffsetFrame name="{name}"><socket_parent>{parent}</socket_parent><translation>{t}</translation><orientation>{o}</orientation></PhysicalOffsetFrame>'
def coord(name, default=0.1, lo=-1.2, hi=1.0, clamped="false", locked="false"):
    return f'<Coordinate name="{name}"><default_value>{default}</default_value><range>{lo} {hi}</range><clamped>{clamped}</clamped><locked>{locked}</locked></Coordinate>'
def joint(kind, name, parent, child, pt, po, ct, co, coords, extra=""):
    return (f'<{kind} name="{name}"><socket_parent_frame>{parent}_offset</socket_parent_frame><socket_child_frame>{child}_offset</socket_child_frame>'
            f'<coordinates>{"".join(coords)}</coordinates><frames>{frame(parent+"_offset", "/bodyset/"+parent if parent!="ground" else "/ground", pt, po)}'
            f'{frame(child+"_offset", "/bodyset/"+child, ct, co)}</frames>{extra}</{kind}>')
def ta(name, axis, fn, coordinate=None):
    c = f"<coordinates>{coordinate}</coordinates>" if coordinate else ""
    return f'<TransformAxis name="{name}">{c}<axis>{axis}</axis>{fn}</TransformAxis>'
def wrap(kind, name, rot, tr, quadrant, props):
    return f'<{kind} name="{name}"><active>true</active><xyz_body_rotation>{rot}</xyz_body_rotation><translation>{tr}</translation><quadrant>{quadrant}</quadrant>{props}</{kind}>'
def pp(name, frame, loc):
    return f'<PathPoint name="{name}"><socket_parent_frame>{frame}</socket_parent_frame><location>{loc}</location></PathPoint>'
def path(points, wraps=""):
    return f'<GeometryPath name="geometrypath"><PathPointSet><objects>{"".join(points)}</objects></PathPointSet><PathWrapSet><objects>{wraps}</objects></PathWrapSet></GeometryPath>'
def pw(obj, rng=None):
    r = f"<range>{rng}</range>" if rng else ""
    return f'<PathWrap name="pw_{obj}"><wrap_object>{obj}</wrap_object>{r}</PathWrap>'
def muscle(name, p):
    return f'<Thelen2003Muscle name="{name}">{p}<max_isometric_force>100</max_isometric_force><optimal_fiber_length>0.1</optimal_fiber_length><tendon_slack_length>0.1</tendon_slack_length></Thelen2003Muscle>'
spline = lambda name, xs, ys: f'<SimmSpline name="{name}"><x>{xs}</x><y>{ys}</y></SimmSpline>'
lin = lambda name, m, b: f'<LinearFunction name="{name}"><coefficients>{m} {b}</coefficients></LinearFunction>'
const = lambda name, v: f'<Constant name="{name}"><value>{v}</value></Constant>'

bodies = {n: "" for n in "base a b c d e f g h".split()}
bodies["a"] = ('<components>' + frame("a_frame", "..", "0.02 -0.05 0.01", "0 0 0.3") + frame("a_frame_2", "../a_frame", "0 -0.03 0.02", "-0.2 0 0") + '</components>'
               '<WrapObjectSet><objects>' + wrap("WrapSphere", "sphere_py", "0.1 0.2 0.3", "0 -0.12 0.04", "+y", "<radius>0.035</radius>") + '</objects></WrapObjectSet>')
bodies["base"] = '<WrapObjectSet><objects>' + wrap("WrapEllipsoid", "ellipsoid", "0 0 0.2", "0 -0.2 0", "all", "<dimensions>0.08 0.12 0.06</dimensions>") + '</objects></WrapObjectSet>'
bodies["b"] = '<WrapObjectSet><objects>' + wrap("WrapCylinder", "cyl_all", "0 0.3 0", "0 -0.2 0", "all", "<radius>0.03</radius><length>0.12</length>") + '</objects></WrapObjectSet>'
bodies["c"] = '<WrapObjectSet><objects>' + wrap("WrapSphere", "sphere_mx", "0 0 0.4", "0.01 -0.1 0", "-x", "<radius>0.03</radius>") + wrap("WrapCylinder", "cyl_mx", "1.2 0 0.3", "0 -0.15 0.01", "-x", "<radius>0.025</radius><length>0.2</length>") + '</objects></WrapObjectSet>'
bodies["d"] = '<WrapObjectSet><objects>' + wrap("WrapCylinder", "cyl_py", "0 1.4 0", "0 -0.05 0", "+y", "<radius>0.02</radius><length>0.1</length>") + '</objects></WrapObjectSet>'
bodies["e"] = '<WrapObjectSet><objects>' + wrap("WrapSphere", "sphere_all", "0 0 0", "0 -0.05 0", "all", "<radius>0.025</radius>") + '</objects></WrapObjectSet>'
bodies["g"] = '<WrapObjectSet><objects>' + wrap("WrapCylinder", "cyl_z", "0.3 0 0", "0 -0.06 0", "z", "<radius>0.02</radius><length>0.15</length>") + '</objects></WrapObjectSet>'

st = ('<SpatialTransform>'
      + ta("rotation1", "1 2 0.5", lin("function", 1, 0), "b_rot")
      + ta("rotation2", "0 1 -1", spline("function", "-1 0 0.5 1.2 2", "0.2 -0.1 0.4 0.3 1.0"), "b_coupled")
      + ta("rotation3", "0.3 0 1", lin("function", -0.5, 0.2), "b_rot")
      + ta("translation1", "1 1 0", const("function", 0.05))
      + ta("translation2", "0 2 1", '<MultiplierFunction name="function"><function>' + spline("", "-2 0 1 3", "-0.1 0 0.04 0.02").replace(' name=""', '') + '</function><scale>0.3</scale></MultiplierFunction>', "b_coupled")
      + ta("translation3", "1 0 -3", '<PolynomialFunction name="function"><coefficients>0.01 -0.02 0.03</coefficients></PolynomialFunction>', "b_rot")
      + '</SpatialTransform>')
joints = [
    joint("WeldJoint", "weld", "ground", "base", "0 0.9 0", "0.1 0.2 -0.3", "0.01 -0.02 0.03", "-0.2 0.1 0.05", []),
    joint("FreeJoint", "free", "base", "a", "0.02 -0.1 0", "0 0.3 0", "0 0.05 0", "0.1 0 0", [coord(n) for n in "free_rx free_ry free_rz free_tx free_ty free_tz".split()]),
    joint("CustomJoint", "custom", "a", "b", "0 -0.2 0.01", "0.05 0 0", "0 0.1 0", "0 0 0.1", [coord("b_rot"), coord("b_coupled", 0.2, -0.5, 1.5, "true")], st),
    joint("PinJoint", "pin", "b", "c", "0 -0.25 0", "0 0 0.2", "0 0.02 0", "0 0 0", [coord("pin_q")]),
    joint("SliderJoint", "slider", "c", "d", "0.01 -0.2 0", "0 0 -1.5707963267948966", "0 0 0", "0 0 0", [coord("slider_q", 0.0, -0.05, 0.05)]),
    joint("UniversalJoint", "universal", "d", "e", "0 -0.1 0", "0.2 0 0", "0 0 0", "0 0 0", [coord("uni_x"), coord("uni_y")]),
    joint("BallJoint", "ball", "e", "f", "0 -0.1 0.02", "0 0 0", "0 0.03 0", "0 0.1 0", [coord("ball_x"), coord("ball_y"), coord("ball_z", locked="true")]),
    joint("GimbalJoint", "gimbal", "f", "g", "0 -0.12 0", "0.1 0.2 0.3", "0 0 0", "0 0 0", [coord("gim_x"), coord("gim_y"), coord("gim_z")]),
    joint("PlanarJoint", "planar", "g", "h", "0 -0.1 0", "0 0 0", "0 0 0", "0.3 0 0", [coord("pl_rz"), coord("pl_tx", 0.0, -0.1, 0.1), coord("pl_ty", 0.0, -0.1, 0.1)]),
]
cond = ('<ConditionalPathPoint name="c"><socket_parent_frame>/bodyset/b</socket_parent_frame><location>0.04 -0.1 0</location>'
        '<socket_coordinate>/jointset/custom/b_rot</socket_coordinate><range>-0.3 0.6</range></ConditionalPathPoint>')
def moving(name, frame, fx, fy, fz):
    parts = "".join(f'<socket_{a}_coordinate>{c}</socket_{a}_coordinate>' for a, (c, _) in zip("xyz", (fx, fy, fz)))
    fns = "".join(f'<{a}_location>{fn}</{a}_location>' for a, (_, fn) in zip("xyz", (fx, fy, fz)))
    return f'<MovingPathPoint name="{name}"><socket_parent_frame>{frame}</socket_parent_frame>{parts}{fns}</MovingPathPoint>'
mov1 = moving("m", "/bodyset/c", ("/jointset/pin/pin_q", spline("x_location", "-1.5 0 1.5", "0.03 0.04 0.02")),
              ("/jointset/pin/pin_q", lin("y_location", 0.05, -0.1)), ("/jointset/pin/pin_q", const("z_location", 0.01)))
mov2 = moving("m", "/bodyset/b", ("/jointset/custom/b_coupled", spline("x_location", "-1 0.5 2", "0.02 0.03 0.01")),
              ("/jointset/custom/b_coupled", '<PolynomialFunction name="y_location"><coefficients>0.01 0.02 -0.15</coefficients></PolynomialFunction>'),
              ("/jointset/custom/b_coupled", lin("z_location", 0.01, 0.03)))
forces = [
    muscle("m_sphere_py", path([pp("o", "/bodyset/base", "0.04 -0.05 0.05"), pp("i", "/bodyset/b", "0.02 0.05 -0.04")], pw("sphere_py"))),
    muscle("m_two_cylinders", path([pp("o", "/bodyset/b", "0.05 -0.1 0.03"), pp("v", "/bodyset/c", "0.04 -0.05 0"), pp("i", "/bodyset/d", "-0.03 -0.1 0.02")], pw("cyl_mx") + pw("cyl_py"))),
    muscle("m_cyl_all", path([pp("o", "/bodyset/a", "0.03 -0.1 0.02"), pp("i", "/bodyset/c", "-0.02 -0.05 -0.03")], pw("cyl_all"))),
    muscle("m_cyl_z", path([pp("o", "/bodyset/f", "0.03 -0.05 0.02"), pp("i", "/bodyset/h", "-0.02 -0.02 0.03")], pw("cyl_z"))),
    muscle("m_ellipsoid", path([pp("o", "/ground", "0.06 0.75 0.09"), pp("i", "/bodyset/a", "0.05 -0.05 -0.06")], pw("ellipsoid"))),
    '<PathActuator name="actuator_conditional_moving">' + path([pp("o", "/bodyset/a/a_frame_2", "0.01 0 0.02"), cond, mov1, pp("i", "/bodyset/e", "0 -0.04 0.02")], pw("sphere_mx", "2 4")) + '<optimal_force>1</optimal_force></PathActuator>',
    '<Ligament name="ligament_two_wraps">' + path([pp("o", "/bodyset/d", "0.04 0 0.03"), pp("i", "/bodyset/f", "-0.03 -0.12 -0.02")], pw("sphere_all") + pw("cyl_z")) + '<resting_length>0.1</resting_length><pcsa_force>100</pcsa_force></Ligament>',
    muscle("m_straight_chain", path([pp("o", "/bodyset/base", "0.05 0.02 0.04"), pp("v", "/bodyset/b", "0.06 -0.05 0.02"), pp("i", "/bodyset/h", "0.05 -0.03 -0.04")])),
    '<PathSpring name="spring_moving_end">' + path([pp("o", "/bodyset/a", "0 -0.02 0.05"), mov2]) + '<resting_length>0.1</resting_length><stiffness>10</stiffness><dissipation>0.1</dissipation></PathSpring>',
]
coupler = ('<CoordinateCouplerConstraint name="pin_follows_b"><independent_coordinate_names>b_rot</independent_coordinate_names>'
           '<dependent_coordinate_name>pin_q</dependent_coordinate_name><coupled_coordinates_function>' + lin("function", 0.5, -0.1).replace(' name="function"', '') + '</coupled_coordinates_function></CoordinateCouplerConstraint>')
doc = ('<?xml version="1.0" encoding="UTF-8" ?>\n<OpenSimDocument Version="40000">\n<Model name="elements">\n'
       '<!-- A small model of our own (musclewrap, tests/osim.rs) holding every element DAS3 does not use. -->\n'
       '<Ground name="ground"/>\n<BodySet name="bodyset"><objects>\n' + "\n".join(B(n).format(extra) for n, extra in bodies.items()) +
       '\n</objects></BodySet>\n<JointSet name="jointset"><objects>\n' + "\n".join(joints) + '\n</objects></JointSet>\n'
       '<ConstraintSet name="constraintset"><objects>' + coupler + '</objects></ConstraintSet>\n'
       '<ForceSet name="forceset"><objects>\n' + "\n".join(forces) + '\n</objects></ForceSet>\n</Model>\n</OpenSimDocument>\n')

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data", "opensim")
with open(os.path.join(OUT, "elements.osim"), "w") as f:
    f.write(doc)

# Poses: random, the last 30 beyond every range; the pin's angle from its coupler.
rnd = random.Random(20261220)
names = ("free_rx free_ry free_rz free_tx free_ty free_tz b_rot b_coupled pin_q slider_q uni_x uni_y "
         "ball_x ball_y ball_z gim_x gim_y gim_z pl_rz pl_tx pl_ty").split()
poses = []
for k in range(120):
    spread = 1.0 if k < 90 else 2.5
    p = {n: round(rnd.uniform(-1.2, 1.0) * spread, 6) for n in names}
    for n in ("free_tx", "free_ty", "free_tz", "slider_q", "pl_tx", "pl_ty"):
        p[n] = round(rnd.uniform(-0.05, 0.05) * spread, 6)
    p["b_coupled"] = round(rnd.uniform(-0.5, 1.5), 6)  # clamped: kept in its range
    p["pin_q"] = 0.5 * p["b_rot"] - 0.1
    poses.append(p)
with open(os.path.join(OUT, "elements_poses.json"), "w") as f:
    json.dump(poses, f)
print("wrote elements.osim and elements_poses.json in", OUT)
