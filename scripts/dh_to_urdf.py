#!/usr/bin/env python3
"""Writes the URDF files of diagrams/arms/ from published Denavit-Hartenberg and inertial
parameters (the numbers and their sources are below; the output cites them again).

    python3 scripts/dh_to_urdf.py            # rewrites diagrams/arms/ur5.urdf, panda.urdf

Conventions. Standard DH (UR5): frame i = frame i-1 * Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i);
the URDF link i is frame i-1 turned by theta_i, so joint i+1's origin is
Tz(d_i) Tx(a_i) Rx(alpha_i) = xyz (a_i, 0, d_i), rpy (alpha_i, 0, 0), and a centre of mass c
given in DH frame i is (a_i, 0, d_i) + Rx(alpha_i) c in the link. Modified DH (Craig; Panda):
frame i = frame i-1 * Rx(alpha_i) Tx(a_i) Rz(theta_i) Tz(d_i), which is the URDF link i itself:
joint i's origin is xyz (a_i, -d_i sin alpha_i, d_i cos alpha_i), rpy (alpha_i, 0, 0).
"""
import math
import pathlib

HERE = pathlib.Path(__file__).resolve().parent.parent / "diagrams" / "arms"


def rx(a, v):
    c, s = math.cos(a), math.sin(a)
    return (v[0], c * v[1] - s * v[2], s * v[1] + c * v[2])


def fmt(*xs):
    return " ".join(repr(round(x, 12) + 0.0) for x in xs)


def joint(name, parent, child, xyz, rpy, limit):
    lo, hi, effort, vel = limit
    return (f'  <joint name="{name}" type="revolute">\n'
            f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
            f'    <origin xyz="{fmt(*xyz)}" rpy="{fmt(*rpy)}"/>\n    <axis xyz="0 0 1"/>\n'
            f'    <limit lower="{fmt(lo)}" upper="{fmt(hi)}" effort="{fmt(effort)}" velocity="{fmt(vel)}"/>\n'
            f'  </joint>\n')


def link(name, mass=None, com=None, rpy=(0, 0, 0), inertia=None):
    if mass is None:
        return f'  <link name="{name}"/>\n'
    ixx, ixy, ixz, iyy, iyz, izz = inertia
    return (f'  <link name="{name}">\n    <inertial>\n'
            f'      <origin xyz="{fmt(*com)}" rpy="{fmt(*rpy)}"/>\n      <mass value="{fmt(mass)}"/>\n'
            f'      <inertia ixx="{fmt(ixx)}" ixy="{fmt(ixy)}" ixz="{fmt(ixz)}" iyy="{fmt(iyy)}" iyz="{fmt(iyz)}" izz="{fmt(izz)}"/>\n'
            f'    </inertial>\n'
            f'    <visual><geometry><mesh filename="package://not_used/{name}.dae"/></geometry></visual>\n'
            f'  </link>\n')


def ur5():
    # Universal Robots, "DH Parameters for calculations of kinematics and dynamics" (UR5 row):
    # https://www.universal-robots.com/articles/ur/application-installation/dh-parameters-for-calculations-of-kinematics-and-dynamics/
    a = [0, -0.425, -0.39225, 0, 0, 0]
    d = [0.089159, 0, 0, 0.10915, 0.09465, 0.0823]
    alpha = [math.pi / 2, 0, 0, math.pi / 2, -math.pi / 2, 0]
    mass = [3.7, 8.393, 2.33, 1.219, 1.219, 0.1879]
    com = [(0, -0.02561, 0.00193), (0.2125, 0, 0.11336), (0.15, 0, 0.0265),
           (0, -0.0018, 0.01634), (0, 0.0018, 0.01634), (0, 0, -0.001159)]  # in DH frame i
    # Inertia tensors (not published by UR): the cylinder approximations of Universal Robots'
    # ROS 2 description, config/ur5/physical_parameters.yaml ("tensor"), about the centre of
    # mass, the cylinder's axis along the link for the upper arm and forearm (pitch pi/2).
    tensor = [(0.014972358333333331, 0.014972358333333331, 0.01040625),
              (0.13388583541666665, 0.13388583541666665, 0.0151074),
              (0.031216803515624995, 0.031216803515624995, 0.004095),
              (0.002013889583333333, 0.002013889583333333, 0.0021942),
              (0.0018310395833333333, 0.0018310395833333333, 0.0021942),
              (8.062475833333332e-05, 8.062475833333332e-05, 0.0001321171875)]
    pitch = [0, math.pi / 2, math.pi / 2, 0, 0, 0]
    # Limits: the same description's config/ur5/joint_limits.yaml (from the UR5/CB3 user
    # manual and UR's "Max. joint torques" article): +-360 deg (elbow +-180 deg), 180 deg/s,
    # 150 N m (base, shoulder, elbow), 28 N m (wrists).
    names = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
             "wrist_3_joint"]
    links = ["shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link", "wrist_2_link", "wrist_3_link"]
    effort = [150, 150, 150, 28, 28, 28]
    out = ['<?xml version="1.0"?>\n',
           '<!-- UR5 (CB3), written by scripts/dh_to_urdf.py from published parameters:\n'
           '     kinematics, masses and centres of mass: Universal Robots, "DH Parameters for calculations\n'
           '     of kinematics and dynamics" (universal-robots.com, UR5 row);\n'
           '     inertia tensors (cylinder approximations) and joint limits: Universal Robots\'\n'
           '     Universal_Robots_ROS2_Description, config/ur5/physical_parameters.yaml and joint_limits.yaml.\n'
           '     Link i is DH frame i-1 turned by q_i (standard DH); tool0 is DH frame 6 (the flange).\n'
           '     The mesh references are placeholders: blocksim ignores visual geometry. -->\n',
           '<robot name="ur5">\n', link("base_link")]
    parent = "base_link"
    for i in range(6):
        xyz = (0, 0, 0) if i == 0 else (a[i - 1], 0, d[i - 1])
        rpy = (0, 0, 0) if i == 0 else (alpha[i - 1], 0, 0)
        lim = math.pi if i == 2 else 2 * math.pi
        out.append(joint(names[i], parent, links[i], xyz, rpy, (-lim, lim, effort[i], math.pi)))
        c = rx(alpha[i], com[i])
        c = (c[0] + a[i], c[1], c[2] + d[i])
        ixx, iyy, izz = tensor[i]
        out.append(link(links[i], mass[i], c, (alpha[i], pitch[i], 0), (ixx, 0, 0, iyy, 0, izz)))
        parent = links[i]
    out.append('  <joint name="wrist_3_link-tool0_fixed_joint" type="fixed">\n'
               '    <parent link="wrist_3_link"/>\n    <child link="tool0"/>\n'
               f'    <origin xyz="0 0 {fmt(d[5])}" rpy="0 0 0"/>\n  </joint>\n')
    out.append(link("tool0"))
    out.append('  <transmission name="shoulder_pan_trans"><type>transmission_interface/SimpleTransmission</type></transmission>\n')
    out.append('  <gazebo reference="base_link"><selfCollide>false</selfCollide></gazebo>\n')
    out.append('</robot>\n')
    return "".join(out)


def panda():
    # Kinematics (modified DH) and limits: Franka Emika, "Robot and interface specifications",
    # frankaemika.github.io/docs/control_parameters.html.
    a = [0, 0, 0, 0.0825, -0.0825, 0, 0.088]
    d = [0.333, 0, 0.316, 0, 0.384, 0, 0]
    alpha = [0, -math.pi / 2, math.pi / 2, math.pi / 2, -math.pi / 2, math.pi / 2, math.pi / 2]
    q_min = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
    q_max = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
    qd_max = [2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100]
    tau_max = [87, 87, 87, 87, 12, 12, 12]
    # Inertial parameters identified by C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano,
    # A. De Luca, "Dynamic Identification of the Franka Emika Panda Robot With Retrieval of
    # Feasible Parameters Using Penalty-Based Optimization", IEEE RA-L 4(4), 2019, tables VIII
    # and IX of its supplementary material: masses, centres of mass in the link (modified DH)
    # frames, inertia about the centre of mass in axes parallel to the link frame
    # (Ixx, Ixy, Ixz, Iyy, Iyz, Izz).
    mass = [4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 7.35522e-01]
    com = [(3.875e-03, 2.081e-03, 0), (-3.141e-03, -2.872e-02, 3.495e-03), (2.7518e-02, 3.9252e-02, -6.6502e-02),
           (-5.317e-02, 1.04419e-01, 2.7454e-02), (-1.1953e-02, 4.1065e-02, -3.8437e-02),
           (6.0149e-02, -1.4117e-02, -1.0517e-02), (1.0517e-02, -4.252e-03, 6.1597e-02)]
    inertia = [(7.0337e-01, -1.3900e-04, 6.7720e-03, 7.0661e-01, 1.9169e-02, 9.1170e-03),
               (7.9620e-03, -3.9250e-03, 1.0254e-02, 2.8110e-02, 7.0400e-04, 2.5995e-02),
               (3.7242e-02, -4.7610e-03, -1.1396e-02, 3.6155e-02, -1.2805e-02, 1.0830e-02),
               (2.5853e-02, 7.7960e-03, -1.3320e-03, 1.9552e-02, 8.6410e-03, 2.8323e-02),
               (3.5549e-02, -2.1170e-03, -4.0370e-03, 2.9474e-02, 2.2900e-04, 8.6270e-03),
               (1.9640e-03, 1.0900e-04, -1.1580e-03, 4.3540e-03, 3.4100e-04, 5.4330e-03),
               (1.2516e-02, -4.2800e-04, -1.1960e-03, 1.0027e-02, -7.4100e-04, 4.8150e-03)]
    out = ['<?xml version="1.0"?>\n',
           '<!-- Franka Emika Panda (7 joints, no hand), written by scripts/dh_to_urdf.py from published\n'
           '     parameters: kinematics (modified DH) and joint limits from Franka Emika\'s "Robot and\n'
           '     interface specifications"; masses, centres of mass and inertia tensors identified by\n'
           '     Gaz, Cognetti, Oliva, Robuffo Giordano, De Luca, IEEE RA-L 4(4), 2019 (supplementary\n'
           '     material, tables VIII and IX). Link i is the modified-DH frame i; panda_link8 is the\n'
           '     flange, 0.107 m along link 7\'s z. -->\n',
           '<robot name="panda">\n', link("panda_link0")]
    parent = "panda_link0"
    for i in range(7):
        xyz = (a[i], -d[i] * math.sin(alpha[i]), d[i] * math.cos(alpha[i]))
        child = f"panda_link{i + 1}"
        out.append(joint(f"panda_joint{i + 1}", parent, child, xyz, (alpha[i], 0, 0),
                         (q_min[i], q_max[i], tau_max[i], qd_max[i])))
        out.append(link(child, mass[i], com[i], (0, 0, 0), inertia[i]))
        parent = child
    out.append('  <joint name="panda_joint8" type="fixed">\n    <parent link="panda_link7"/>\n'
               '    <child link="panda_link8"/>\n    <origin xyz="0 0 0.107" rpy="0 0 0"/>\n  </joint>\n')
    out.append(link("panda_link8"))
    out.append('</robot>\n')
    return "".join(out)


if __name__ == "__main__":
    (HERE / "ur5.urdf").write_text(ur5())
    (HERE / "panda.urdf").write_text(panda())
    print("wrote", HERE / "ur5.urdf", "and", HERE / "panda.urdf")
