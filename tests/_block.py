"""A point-mass "block" on two prismatic joints (x, then y): the mass matrix is
``diag(M1 + M2, M2)``, so the plant's motions have closed forms. Shared by the plant and
simulator tests."""

from __future__ import annotations

from motionforce import Robot

M1, M2, G = 0.5, 2.0, 9.81
MX = M1 + M2


def block_urdf(effort: float = 1000.0) -> str:
    """The block's URDF; ``effort`` is both joints' effort limit, N."""
    inertia = '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>'
    limit = f'<limit lower="-10" upper="10" effort="{effort}" velocity="100"/>'
    return f"""<robot name="block">
  <link name="base"/>
  <link name="slider"><inertial><mass value="{M1}"/>{inertia}</inertial></link>
  <link name="body"><inertial><mass value="{M2}"/>{inertia}</inertial></link>
  <joint name="x" type="prismatic"><parent link="base"/><child link="slider"/>
    <axis xyz="1 0 0"/>{limit}</joint>
  <joint name="y" type="prismatic"><parent link="slider"/><child link="body"/>
    <axis xyz="0 1 0"/>{limit}</joint>
</robot>"""


def block(effort: float = 1000.0) -> Robot:
    """The block, workspace ``xy``, gravity ``-G`` along y; its end-effector is the body."""
    return Robot.from_urdf(block_urdf(effort), "body", workspace="xy", gravity=(0.0, -G, 0.0))
