"""Frames, orientations and bump offsets of the three-dimensional model (docs/contact3d.md, §1, §3).

Lab frame: ẑ up, gravity ĝ = −ẑ.  e_r points from sphere 1 to sphere 2; θ = ∠(e_r, ĝ);
e_θ = (ĝ − cosθ e_r)/sinθ (gravity's tangential direction), e_φ = e_θ × e_r.  Sphere
orientations are unit quaternions (w, x, y, z), body → lab.  A bump's offset from the
line of centres is the tangent vector β = −∠(b, e_r) b_⊥/|b_⊥| (β1 e_θ for the bump
cosβ1 e_r − sinβ1 e_θ of eq. 2.33), given by its components on (e_θ, e_φ).
"""

from __future__ import annotations

import math

import numpy as np

GRAVITY = np.array([0.0, 0.0, -1.0])
#: sinθ below which e_θ is not defined by gravity (then any tangent direction serves:
#: gravity has no tangential part there and the tangent-plane rates are isotropic).
SIN_MIN = 1e-12


def line_of_centres(theta: float, psi: float) -> np.ndarray:
    """e_r at polar angle θ from gravity and azimuth ψ (rad)."""
    s = math.sin(theta)
    return np.array([s * math.cos(psi), s * math.sin(psi), -math.cos(theta)])


def frame(e_r) -> tuple[float, float, float, np.ndarray, np.ndarray, np.ndarray]:
    """(θ, sinθ, cosθ, e_r, e_θ, e_φ) of a line of centres (normalised here).

    θ = atan2(|e_r × ĝ|, e_r·ĝ) ∈ [0, π]; at θ = 0 or π, e_θ is the x̂ (else ŷ) direction
    made tangent.
    """
    x, y, z = float(e_r[0]), float(e_r[1]), float(e_r[2])
    n = math.sqrt(x * x + y * y + z * z)
    x, y, z = x / n, y / n, z / n
    c = -z  # e_r·ĝ
    s = math.sqrt(x * x + y * y)
    theta = math.atan2(s, c)
    er = np.array([x, y, z])
    if s > SIN_MIN:
        et = np.array([-c * x / s, -c * y / s, (-1.0 - c * z) / s])
    else:
        ref = np.array([1.0, 0.0, 0.0]) if abs(x) < 0.9 else np.array([0.0, 1.0, 0.0])
        et = ref - (ref @ er) * er
        et /= np.linalg.norm(et)
    ep = np.array([et[1] * z - et[2] * y, et[2] * x - et[0] * z, et[0] * y - et[1] * x])
    return theta, s, c, er, et, ep


def azimuth(e_r) -> float:
    """ψ of a line of centres: the angle of its horizontal part from x̂ (rad)."""
    return math.atan2(float(e_r[1]), float(e_r[0]))


def rotation_matrix(q) -> np.ndarray:
    """3 × 3 body → lab rotation of a quaternion (w, x, y, z) (normalised here)."""
    w, x, y, z = q.tolist() if isinstance(q, np.ndarray) else (float(v) for v in q)
    n = w * w + x * x + y * y + z * z
    s = 2.0 / n
    return np.array(
        [
            [1 - s * (y * y + z * z), s * (x * y - w * z), s * (x * z + w * y)],
            [s * (x * y + w * z), 1 - s * (x * x + z * z), s * (y * z - w * x)],
            [s * (x * z - w * y), s * (y * z + w * x), 1 - s * (x * x + y * y)],
        ]
    )


def quaternion_rate(q, omega) -> np.ndarray:
    """dq/dT = ½ (0, ω) ⊗ q for a lab-frame angular velocity ω (body → lab quaternion)."""
    w, x, y, z = q.tolist() if isinstance(q, np.ndarray) else q
    a, b, c = omega.tolist() if isinstance(omega, np.ndarray) else omega
    return 0.5 * np.array(
        [
            -a * x - b * y - c * z,
            a * w + b * z - c * y,
            b * w + c * x - a * z,
            c * w + a * y - b * x,
        ]
    )


def quaternion_from_matrix(m) -> np.ndarray:
    """(w, x, y, z) of a proper rotation matrix (scipy's conversion, reordered)."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(np.asarray(m, dtype=float)).as_quat()
    return np.array([w, x, y, z])
