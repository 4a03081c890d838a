"""The peer: Ameoba-II in MuJoCo, its track forces in Python, written from docs/MODEL.md.

Three bodies in the plane (gravity off: it only sets the normal loads, docs/MODEL.md
section 4.3): the link on a planar base (slide x, slide y, hinge z), each drive module on a hinge
at its joint. The joints are MuJoCo position actuators (kp, kd, torque-limited; the
integral term of the PID in Python). Every step Python computes model A's ground forces
(docs/MODEL.md section 5: a 20 x 4 patch of slip-law elements per track, the track's rolling
resistance, the link's lateral resistance) and hands them to MuJoCo as `xfrc_applied`.
1 ms step, `implicitfast`.

The prototype's steady turn (beta = pi/2, both belts 1 m/s), the scene of
`scenes/prototype-turn-half-pi.toml`: `steady_turn()` returns its fitted radius, which
`compare.py` prints beside ameoba's and the steady-state solver's.
"""

import math

import mujoco
import numpy as np

# Prototype (docs/MODEL.md section 4; ameoba's `prototype` preset).
L, B_TRACK, P, D = 0.352, 0.146, 0.141, 0.163
M_DRIVE, M_LINK = 3.5, 3.0
I_DRIVE, I_LINK = M_DRIVE * L * L / 12.0, M_LINK * D * D / 12.0
KP, KD, KI, TAU_MAX = 400.0, 4.0, 2000.0, 30.0
# Ground (ameoba's defaults).
MU_X, MU_Y, MU_D, K, G = 0.2, 0.25, 0.5, 3.5, 9.81
N_L, N_B, V_FLOOR, V_EPS = 20, 4, 0.05, 0.01
A = L / 2 + P  # joint to track centre


def model_xml(dt_s=0.001):
    # Module i's frame: origin at its joint, x along its heading at q = 0 (the link's x);
    # its centre at (-a, 0) for module 1 and (+a, 0) for module 2 (docs/MODEL.md section 2).
    # The x/y inertias are unused (no motion out of the plane); equal to z's so that the
    # triangle inequality MuJoCo checks holds.
    return f"""
<mujoco model="ameoba-ii">
  <option timestep="{dt_s}" integrator="implicitfast" gravity="0 0 0">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <body name="link">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{M_LINK}" diaginertia="{I_LINK} {I_LINK} {I_LINK}"/>
      <body name="module1" pos="{-D / 2} 0 0">
        <joint name="q1" type="hinge" axis="0 0 1"/>
        <inertial pos="{-A} 0 0" mass="{M_DRIVE}" diaginertia="{I_DRIVE} {I_DRIVE} {I_DRIVE}"/>
      </body>
      <body name="module2" pos="{D / 2} 0 0">
        <joint name="q2" type="hinge" axis="0 0 1"/>
        <inertial pos="{A} 0 0" mass="{M_DRIVE}" diaginertia="{I_DRIVE} {I_DRIVE} {I_DRIVE}"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="j1" joint="q1" kp="{KP}" kv="{KD}" forcelimited="true" forcerange="{-TAU_MAX} {TAU_MAX}"/>
    <position name="j2" joint="q2" kp="{KP}" kv="{KD}" forcelimited="true" forcerange="{-TAU_MAX} {TAU_MAX}"/>
  </actuator>
</mujoco>
"""


# Patch element centres in a module's frame (x along the track), docs/MODEL.md section 5.
EX = np.array([-L / 2 + (i + 0.5) * L / N_L for i in range(N_L) for _ in range(N_B)])
EY = np.array([-B_TRACK / 2 + (j + 0.5) * B_TRACK / N_B for _ in range(N_L) for j in range(N_B)])
G_DRIVE, G_LINK = M_DRIVE * G, M_LINK * G
PDA = MU_D * G_DRIVE / (N_L * N_B)


def track_wrench(heading, vel, omega, v_t):
    """Model A on one module: world force (x, y) and torque about its centre."""
    c, s = math.cos(heading), math.sin(heading)
    vx, vy = c * vel[0] + s * vel[1], -s * vel[0] + c * vel[1]  # body frame
    sx = vx - v_t - omega * EY
    sy = vy + omega * EX
    speed = np.hypot(sx, sy)
    mag = PDA * (1.0 - np.exp(-K * speed / max(abs(v_t), V_FLOOR)))
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(speed > 0.0, -mag / speed, 0.0)
    fx, fy = scale * sx, scale * sy
    fbx = fx.sum() - MU_X * G_DRIVE * math.tanh(vx / V_EPS)
    fby = fy.sum()
    tau = (EX * fy - EY * fx).sum()
    return (c * fbx - s * fby, s * fbx + c * fby, tau)


def link_wrench(heading, vel):
    c, s = math.cos(heading), math.sin(heading)
    v_lat = -s * vel[0] + c * vel[1]
    f = -MU_Y * G_LINK * math.tanh(v_lat / V_EPS)
    return (-s * f, c * f, 0.0)


class Peer:
    def __init__(self, beta_rad=math.pi / 2, v_t=1.0, dt_s=0.001):
        self.m = mujoco.MjModel.from_xml_string(model_xml(dt_s))
        self.d = mujoco.MjData(self.m)
        self.beta, self.v_t, self.dt = beta_rad, v_t, dt_s
        q = 0.5 * (math.pi - beta_rad)
        self.target = (q, -q)
        self.qadr = [self.m.jnt_qposadr[self.m.joint(n).id] for n in ("q1", "q2")]
        self.dadr = [self.m.jnt_dofadr[self.m.joint(n).id] for n in ("q1", "q2")]
        self.d.qpos[self.qadr[0]], self.d.qpos[self.qadr[1]] = self.target
        self.d.ctrl[:] = self.target
        self.bodies = [self.m.body(n).id for n in ("module1", "module2", "link")]
        self.integral = [0.0, 0.0]
        self.vel = np.zeros(6)
        mujoco.mj_forward(self.m, self.d)

    def state(self, body):
        """Heading, centre-of-mass velocity (x, y) and yaw rate of a body."""
        mat = self.d.ximat[body]
        heading = math.atan2(mat[3], mat[0])
        mujoco.mj_objectVelocity(self.m, self.d, mujoco.mjtObj.mjOBJ_BODY, body, self.vel, 0)
        return heading, (self.vel[3], self.vel[4]), self.vel[2]

    def step(self):
        d = self.d
        for i, body in enumerate(self.bodies):
            heading, vel, omega = self.state(body)
            w = track_wrench(heading, vel, omega, self.v_t) if i < 2 else link_wrench(heading, vel)
            d.xfrc_applied[body, 0], d.xfrc_applied[body, 1], d.xfrc_applied[body, 5] = w
        # The PID's integral term (the position actuator is its P and D), anti-windup as
        # ameoba's: the integral torque alone within the limit.
        for k in range(2):
            err = self.target[k] - d.qpos[self.qadr[k]]
            self.integral[k] = min(max(self.integral[k] + err * self.dt, -TAU_MAX / KI), TAU_MAX / KI)
            d.qfrc_applied[self.dadr[k]] = KI * self.integral[k]
        mujoco.mj_step(self.m, d)

    def link_xy(self):
        return self.d.xipos[self.bodies[2], :2].copy()


def fit_circle(points):
    """Algebraic least-squares circle through points: radius (m)."""
    x, y = points[:, 0], points[:, 1]
    a = np.column_stack([x, y, np.ones_like(x)])
    b = x * x + y * y
    cx2, cy2, c = np.linalg.lstsq(a, b, rcond=None)[0]
    cx, cy = cx2 / 2, cy2 / 2
    return math.sqrt(c + cx * cx + cy * cy)


def steady_turn(duration_s=10.0, fit_from_s=4.0, dt_s=0.001):
    """Runs the steady turn; returns (radius of the link centre's circle, steps)."""
    p = Peer(dt_s=dt_s)
    steps = int(round(duration_s / dt_s))
    start = int(round(fit_from_s / dt_s))
    pts = []
    for n in range(steps):
        p.step()
        if n + 1 >= start and (n + 1) % 10 == 0:
            pts.append(p.link_xy())
    return fit_circle(np.array(pts)), steps


def bare_steps(steps, dt_s=0.001):
    """The same model stepped by MuJoCo alone (no Python forces): `mj_step` n times in C."""
    p = Peer(dt_s=dt_s)
    mujoco.mj_step(p.m, p.d, nstep=steps)
