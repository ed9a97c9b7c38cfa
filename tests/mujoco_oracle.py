"""MuJoCo model (MJCF) of a planar arm, built from its robot file: the
independent oracle for the tests (it lives with them, apart from the simulator
it checks) and the reference engine of benchmarks/sim/bench_step.py.

Bodies are chained at the link lengths, hinges about z, gravity along -y,
each link's mass at its centre of mass with the robot file's inertia about
z. There are no geoms (no contacts); the joint damping is MuJoCo's passive
viscous damping, and the integrator is RK4 at the given step - the same
plant as sim/csrc without the wall.
"""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

from derive.robot import Robot

# The x and y inertias never enter planar motion; MuJoCo only needs them
# positive and satisfying the triangle inequality.
_OFF_PLANE_INERTIA = 1e-6


def mjcf(robot: Robot, joint_damping, dt: float) -> str:
    """MJCF text of the arm; joint_damping in N m s/rad per joint."""
    if len(joint_damping) != robot.dof:
        raise ValueError(f"{robot.source}: joint_damping has {len(joint_damping)} values for {robot.dof} joints")
    lines = [
        f"<mujoco model={quoteattr(robot.name)}>",
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option timestep="{dt!r}" integrator="RK4" gravity="0 {-float(robot.gravity)!r} 0">',
        '    <flag contact="disable"/>',
        "  </option>",
        "  <worldbody>",
    ]
    indent = "    "
    offset = 0.0
    for i, (link, damping) in enumerate(zip(robot.links, joint_damping)):
        izz = max(float(link.inertia), _OFF_PLANE_INERTIA)
        lines += [
            f'{indent}<body name="link{i + 1}" pos="{offset!r} 0 0">',
            f'{indent}  <joint name="q{i + 1}" type="hinge" axis="0 0 1" damping="{float(damping)!r}"/>',
            f'{indent}  <inertial pos="{float(link.com)!r} 0 0" mass="{float(link.mass)!r}" '
            f'diaginertia="{_OFF_PLANE_INERTIA!r} {izz!r} {izz!r}"/>',
        ]
        indent += "  "
        offset = float(link.length)
    for _ in robot.links:
        indent = indent[:-2]
        lines.append(f"{indent}</body>")
    lines += ["  </worldbody>", "</mujoco>"]
    return "\n".join(lines) + "\n"
