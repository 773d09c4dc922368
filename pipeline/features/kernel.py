"""The fused fast path: forward kinematics and all 34 features per configuration in one compiled pass.

Same definitions as the family modules (distance, visibility, effort, smoothness), which remain
the reference the tests hold this kernel to. What makes it fast:

* Configurations go through in blocks of BLOCK lanes held as structure of arrays (one workspace
  row per quantity), and every stage is a loop over a block's lanes that LLVM vectorises (AVX2:
  four configurations per instruction). Nothing in those loops calls libm: sin/cos, exp and acos
  are fdlibm's polynomial kernels, accurate to a few ulp, because PI-IRL differences the features
  of a demonstration and of tiny perturbations of it. A distance pair that no lane of a block
  brings within the cut-off skips its exp.
* Every joint axis is a coordinate axis, so a joint rotation mixes two columns of the running
  rotation, and only the points the features need (pelvis, shoulders, elbows, wrists) are formed.
* The body chain is computed in the pelvis frame first: the rest-posture arm centres of mass are
  then constants, and the potential energy is exactly 0 at rest wherever the person stands.
* Joint-limit discomfort needs sin(5u + 1.571) and sin(5(1 − u) + 1.571) for u the distance to the
  upper limit; both come from one sin/cos of 5u by the angle-sum identities; x^100 is
  x^64·x^32·x^4 by squaring.

The chain's layout (which joints carry offsets, which frame each point hangs on) is that of
pipeline.human.kinematics; ``_chain_constants`` refuses a body whose offsets do not fit it, and
tests/test_features.py holds the kernel to the reference.
"""

from __future__ import annotations

import functools

import numba
import numpy as np
from numba import types
from numba.extending import intrinsic

from pipeline.features import distance, effort, smoothness, visibility
from pipeline.features.context import Context
from pipeline.human.body import COM_FRACTIONS, Body
from pipeline.human.joints import AXES, BODY_JOINTS, LOWER, MOTION_RANGE, NQ, REST, UPPER
from pipeline.human.kinematics import POINT_INDEX, joint_offsets, point_offsets

NF = 34

_FAST = {"contract", "nsz"}  # FMA contraction and signed zeros only: no reassociation

# Axis index and sign of each joint, as compile-time constants.
_K = tuple(int(k) for k in np.abs(AXES).argmax(axis=1))
_S = tuple(float(AXES[j, _K[j]]) for j in range(NQ))

_PELVIS, _SHOULDER_R, _SHOULDER_L = POINT_INDEX["pelvis"], POINT_INDEX["shoulder_r"], POINT_INDEX["shoulder_l"]
_ELBOW_R, _ELBOW_L = POINT_INDEX["elbow_r"], POINT_INDEX["elbow_l"]
_WRIST_R, _WRIST_L = POINT_INDEX["wrist_r"], POINT_INDEX["wrist_l"]
_OFFSET_JOINTS = (6, 9, 12)  # the only joints whose origin is offset from their parent's, up to the wrist
_FIRST_BODY_JOINT, _N_BODY_JOINTS = int(BODY_JOINTS[0]), len(BODY_JOINTS)
assert np.array_equal(BODY_JOINTS, np.arange(_FIRST_BODY_JOINT, _FIRST_BODY_JOINT + _N_BODY_JOINTS))

# fdlibm (Sun Microsystems, 1993) kernel coefficients.
_TWO_OVER_PI = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e00
_PIO2_1T = 6.07710050650619224932e-11
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
_INV_LN2 = 1.44269504088896338700e00
_LN2_HI, _LN2_LO = 6.93147180369123816490e-01, 1.90821492927058770002e-10
_ROUNDING = 1.5 * 2.0**52  # x + this rounds x to an integer (no reassociation allowed)
_P1, _P2, _P3 = 1.66666666666666019037e-01, -2.77777777770155933842e-03, 6.61375632143793436117e-05
_P4, _P5 = -1.65339022054652515390e-06, 4.13813679705723846039e-08
_PS0, _PS1, _PS2 = 1.66666666666666657415e-01, -3.25565818622400915405e-01, 2.01212532134862925881e-01
_PS3, _PS4, _PS5 = -4.00555345006794114027e-02, 7.91534994289814532176e-04, 3.47933107596021167570e-05
_QS1, _QS2 = -2.40339491173441421878e00, 2.02094576023350569471e00
_QS3, _QS4 = -6.88283971605453293030e-01, 7.70381505559019352791e-02
_PI = 3.14159265358979311600e00
_PIO2_HI, _PIO2_LO = 1.57079632679489655800e00, 6.12323399573676603587e-17

_LN6_OVER_LENGTH = np.log(distance.BASE) / distance.LENGTH
_PROXIMITY_SCALE = distance.AMPLITUDE / (1.0 - distance.FLOOR)
_DISCOMFORT_B = effort.DISCOMFORT_GAIN + effort.DISCOMFORT_PHASE  # the phase at u = 1
_SIN_A, _COS_A = np.sin(effort.DISCOMFORT_PHASE), np.cos(effort.DISCOMFORT_PHASE)
_SIN_B, _COS_B = np.sin(_DISCOMFORT_B), np.cos(_DISCOMFORT_B)


@intrinsic
def _float_bits(typingctx, x):
    """The IEEE-754 bits of a float64 as an int64."""

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], context.get_value_type(types.int64))

    return types.int64(types.float64), codegen


@intrinsic
def _bits_float(typingctx, bits):
    """The float64 whose IEEE-754 bits are the int64 ``bits``."""

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], context.get_value_type(types.float64))

    return types.float64(types.int64), codegen


@numba.njit(fastmath=_FAST, error_model="numpy", cache=True)
def _sincos(x):
    """sin x, cos x: Cody–Waite reduction by π/2 (exact enough for |x| ≲ 1e5) and fdlibm kernels.

    The quadrant n comes from the bits of x·2/π + 1.5·2^52 (as in _exp_nonpositive): odd n swaps
    sin and cos, bit 1 of n (of n + 1) is the sign of sin (of cos), xor-ed into the sign bit."""
    t = x * _TWO_OVER_PI + _ROUNDING
    k = t - _ROUNDING
    r = (x - k * _PIO2_1) - k * _PIO2_1T
    z = r * r
    s = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    c = 1.0 - 0.5 * z + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    n = _float_bits(t)
    odd = (n & 1) != 0
    sr = c if odd else s
    cr = s if odd else c
    return _bits_float(_float_bits(sr) ^ ((n & 2) << 62)), _bits_float(_float_bits(cr) ^ (((n + 1) & 2) << 62))


@numba.njit(fastmath=_FAST, error_model="numpy", cache=True)
def _exp_nonpositive(x):
    """exp x for x ≤ 0 (clamped at −700): fdlibm's reduction and rational, 2^n from its bits.

    Adding 1.5·2^52 rounds x/ln 2 to the integer n and leaves n in the low mantissa bits, so
    2^n is those bits plus the exponent bias, shifted into the exponent field (integer lane ops).
    """
    x = max(x, -700.0)
    t = x * _INV_LN2 + _ROUNDING
    n = t - _ROUNDING
    r = (x - n * _LN2_HI) - n * _LN2_LO
    rr = r * r
    c = r - rr * (_P1 + rr * (_P2 + rr * (_P3 + rr * (_P4 + rr * _P5))))
    y = 1.0 + (r + r * c / (2.0 - c))
    return y * _bits_float((_float_bits(t) + 1023) << 52)


@numba.njit(fastmath=_FAST, error_model="numpy", cache=True)
def _acos(x):
    """acos x for x in [−1, 1]: fdlibm's asin rational on |s| ≤ 0.5 with the half-angle identities."""
    ax = abs(x)
    big = ax > 0.5
    z = 0.5 * (1.0 - ax) if big else x * x
    s = np.sqrt(z) if big else x
    p = z * (_PS0 + z * (_PS1 + z * (_PS2 + z * (_PS3 + z * (_PS4 + z * _PS5)))))
    q = 1.0 + z * (_QS1 + z * (_QS2 + z * (_QS3 + z * _QS4)))
    asin = s + s * (p / q)
    if big:
        return 2.0 * asin if x > 0.0 else _PI - 2.0 * asin
    return _PIO2_HI - (asin - _PIO2_LO)


@numba.njit(fastmath=_FAST, error_model="numpy", cache=True, inline="always")
def _rotate(R, k, s, c):
    """R · Rot(e_k, θ) for a row-major 3×3 rotation R held as a 9-tuple, s = sin θ, c = cos θ."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R
    if k == 0:
        return (
            r00,
            c * r01 + s * r02,
            c * r02 - s * r01,
            r10,
            c * r11 + s * r12,
            c * r12 - s * r11,
            r20,
            c * r21 + s * r22,
            c * r22 - s * r21,
        )
    if k == 1:
        return (
            c * r00 - s * r02,
            r01,
            c * r02 + s * r00,
            c * r10 - s * r12,
            r11,
            c * r12 + s * r10,
            c * r20 - s * r22,
            r21,
            c * r22 + s * r20,
        )
    return (
        c * r00 + s * r01,
        c * r01 - s * r00,
        r02,
        c * r10 + s * r11,
        c * r11 - s * r10,
        r12,
        c * r20 + s * r21,
        c * r21 - s * r20,
        r22,
    )


@numba.njit(fastmath=_FAST, error_model="numpy", cache=True, inline="always")
def _apply(R, o, v0, v1, v2):
    """o + R v."""
    return (
        o[0] + R[0] * v0 + R[1] * v1 + R[2] * v2,
        o[1] + R[3] * v0 + R[4] * v1 + R[5] * v2,
        o[2] + R[6] * v0 + R[7] * v1 + R[8] * v2,
    )


@numba.njit(fastmath=_FAST, error_model="numpy", cache=True, inline="always")
def _body_chain(s, c, chain):
    """Shoulders, elbows, wrists and the arm's two centres of mass in the pelvis frame, from the
    sines s and cosines c of body joints 6..12 (7-tuples) and the chain's constants."""
    R = _rotate((1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0), _K[6], _S[6] * s[0], c[0])
    R = _rotate(R, _K[7], _S[7] * s[1], c[1])
    R8 = _rotate(R, _K[8], _S[8] * s[2], c[2])
    torso = (chain[0], chain[1], chain[2])
    o9 = _apply(R8, torso, chain[3], chain[4], chain[5])
    R = _rotate(R8, _K[9], _S[9] * s[3], c[3])
    R = _rotate(R, _K[10], _S[10] * s[4], c[4])
    R11 = _rotate(R, _K[11], _S[11] * s[5], c[5])
    o12 = _apply(R11, o9, chain[6], chain[7], chain[8])
    R12 = _rotate(R11, _K[12], _S[12] * s[6], c[6])
    sr = _apply(R8, torso, chain[9], chain[10], chain[11])
    sl = _apply(R8, torso, chain[12], chain[13], chain[14])
    er = _apply(R11, o9, chain[15], chain[16], chain[17])
    el = _apply(R8, torso, chain[18], chain[19], chain[20])
    wr = _apply(R12, o12, chain[21], chain[22], chain[23])
    wl = _apply(R8, torso, chain[24], chain[25], chain[26])
    fu, ff = chain[27], chain[28]
    cu = (sr[0] + fu * (er[0] - sr[0]), sr[1] + fu * (er[1] - sr[1]), sr[2] + fu * (er[2] - sr[2]))
    cf = (er[0] + ff * (wr[0] - er[0]), er[1] + ff * (wr[1] - er[1]), er[2] + ff * (wr[2] - er[2]))
    return sr, sl, er, el, wr, wl, cu, cf


@numba.njit(fastmath=_FAST, error_model="numpy", cache=True, inline="always")
def _pow100(x):
    """x^100 for x in [0, 1]; 0 below 1e-3 (where x^100 < 1e-300), so that no lane ever
    computes with subnormals, which cost x86 a hundred cycles each."""
    tiny = x < 1e-3
    x = 1e-3 if tiny else x
    x2 = x * x
    x4 = x2 * x2
    x8 = x4 * x4
    x16 = x8 * x8
    x32 = x16 * x16
    return 0.0 if tiny else (x32 * x32) * x32 * x4


#: lanes per block: each per-block quantity is one row of a flat workspace of rows BLOCK long,
#: and every stage is a loop over a block's lanes on whole rows, which LLVM vectorises.
BLOCK = 128
_Q, _SIN, _COS, _X, _DH, _PHI = 0, NQ, 2 * NQ, 3 * NQ, 3 * NQ + 21, 3 * NQ + 23
_ROWS = _PHI + 26
# rows of the world points in _X (pelvis, shoulder r/l, elbow r/l, wrist r/l; xyz each)
_DISTANCE_ROWS = (0, 15, 9, 3)  # pelvis, wrist_r, elbow_r, shoulder_r
_VISIBILITY_ROWS = (0, 3, 6, 9, 12, 15, 18)
_FAR = distance.CUTOFF**2 * (1 + 1e-6)  # every lane of a pair beyond this: the pair's exp is skipped
_COS_CONE = np.cos(visibility.CONE_HALF_ANGLE) + 1e-12  # cos θ above this: φ = 0 exactly
_COS_SATURATION = np.cos(visibility.SATURATION_ANGLE) - 1e-12  # cos θ below this: φ = 1 exactly


@numba.njit(fastmath=_FAST, error_model="numpy", nogil=True, cache=True)
def _kinematics(ws, nb, chain, rest_com):
    """World points and the arm's centre-of-mass heights above rest for lanes 0..nb of a block.

    ``ws`` is the flat workspace: with its rows a compile-time BLOCK apart, LLVM proves them
    independent and vectorises this loop without runtime alias checks."""
    B = BLOCK
    q, sn, cs, x, dh = _Q * B, _SIN * B, _COS * B, _X * B, _DH * B
    cu_rest = (rest_com[0], rest_com[1], rest_com[2])
    cf_rest = (rest_com[3], rest_com[4], rest_com[5])
    identity = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    for b in range(nb):
        P = _rotate(identity, _K[3], _S[3] * ws[sn + 3 * B + b], ws[cs + 3 * B + b])
        P = _rotate(P, _K[4], _S[4] * ws[sn + 4 * B + b], ws[cs + 4 * B + b])
        P = _rotate(P, _K[5], _S[5] * ws[sn + 5 * B + b], ws[cs + 5 * B + b])
        p = (_S[0] * ws[q + b], _S[1] * ws[q + B + b], _S[2] * ws[q + 2 * B + b])
        s = (
            ws[sn + 6 * B + b],
            ws[sn + 7 * B + b],
            ws[sn + 8 * B + b],
            ws[sn + 9 * B + b],
            ws[sn + 10 * B + b],
            ws[sn + 11 * B + b],
            ws[sn + 12 * B + b],
        )
        c = (
            ws[cs + 6 * B + b],
            ws[cs + 7 * B + b],
            ws[cs + 8 * B + b],
            ws[cs + 9 * B + b],
            ws[cs + 10 * B + b],
            ws[cs + 11 * B + b],
            ws[cs + 12 * B + b],
        )
        sr, sl, er, el, wr, wl, cu, cf = _body_chain(s, c, chain)
        ws[x + b], ws[x + B + b], ws[x + 2 * B + b] = p
        # written out: a loop over the tuple of points would not vectorise
        ws[x + 3 * B + b], ws[x + 4 * B + b], ws[x + 5 * B + b] = _apply(P, p, sr[0], sr[1], sr[2])
        ws[x + 6 * B + b], ws[x + 7 * B + b], ws[x + 8 * B + b] = _apply(P, p, sl[0], sl[1], sl[2])
        ws[x + 9 * B + b], ws[x + 10 * B + b], ws[x + 11 * B + b] = _apply(P, p, er[0], er[1], er[2])
        ws[x + 12 * B + b], ws[x + 13 * B + b], ws[x + 14 * B + b] = _apply(P, p, el[0], el[1], el[2])
        ws[x + 15 * B + b], ws[x + 16 * B + b], ws[x + 17 * B + b] = _apply(P, p, wr[0], wr[1], wr[2])
        ws[x + 18 * B + b], ws[x + 19 * B + b], ws[x + 20 * B + b] = _apply(P, p, wl[0], wl[1], wl[2])
        ws[dh + b] = P[6] * (cu[0] - cu_rest[0]) + P[7] * (cu[1] - cu_rest[1]) + P[8] * (cu[2] - cu_rest[2])
        ws[dh + B + b] = P[6] * (cf[0] - cf_rest[0]) + P[7] * (cf[1] - cf_rest[1]) + P[8] * (cf[2] - cf_rest[2])


@numba.njit(fastmath=_FAST, error_model="numpy", nogil=True, cache=True, inline="always")
def _row(ws, r):
    return ws[r * BLOCK : (r + 1) * BLOCK]


@numba.njit(fastmath=_FAST, error_model="numpy", nogil=True, cache=True)
def _sincos_row(x, s, c, nb):
    for b in range(nb):
        s[b], c[b] = _sincos(x[b])


@numba.njit(fastmath=_FAST, error_model="numpy", nogil=True, cache=True)
def _proximity_row(x0, x1, x2, c0, c1, c2, out, nb):
    """distance.proximity between the points (x0, x1, x2) and c; the exp is skipped when no lane
    is within the cut-off."""
    near = 0
    for b in range(nb):
        d0, d1, d2 = x0[b] - c0, x1[b] - c1, x2[b] - c2
        dd = d0 * d0 + d1 * d1 + d2 * d2
        out[b] = dd
        near += dd < _FAR
    if near == 0:
        out[:nb] = 0.0
        return
    for b in range(nb):
        d = np.sqrt(out[b])
        e = _PROXIMITY_SCALE * (_exp_nonpositive(-d * _LN6_OVER_LENGTH) - distance.FLOOR)
        out[b] = e if d < distance.CUTOFF else 0.0


@numba.njit(fastmath=_FAST, error_model="numpy", nogil=True, cache=True)
def _off_gaze_row(x0, x1, x2, sight, out, nb):
    """clip((acos(g·p̂) + 1)/2 − 0.8, 0, 1) for the points (x0, x1, x2), sight = (head, gaze).

    φ is 0 inside the cone and 1 past the saturation angle; when every lane of the block is
    clearly (1e-12 in the cosine) in one of the two, the acos is skipped."""
    h0, h1, h2, g0, g1, g2 = sight[0], sight[1], sight[2], sight[3], sight[4], sight[5]
    between = 0
    for b in range(nb):
        v0, v1, v2 = x0[b] - h0, x1[b] - h1, x2[b] - h2
        norm = max(np.sqrt(v0 * v0 + v1 * v1 + v2 * v2), 1e-300)
        cos = min(max((v0 * g0 + v1 * g1 + v2 * g2) / norm, -1.0), 1.0)
        out[b] = cos
        between += (cos < _COS_CONE) & (cos > _COS_SATURATION)
    if between == 0:
        for b in range(nb):
            out[b] = 0.0 if out[b] >= _COS_CONE else 1.0
        return
    for b in range(nb):
        out[b] = min(max(0.5 * (_acos(out[b]) + 1.0) - visibility.OFFSET, 0.0), 1.0)


@numba.njit(fastmath=_FAST, error_model="numpy", nogil=True, cache=True)
def _joint_effort_row(qj, w, rest, hi, inv_range, displacement, discomfort, nb):
    """Add joint j's displacement w|q − rest| and its two joint-limit discomfort terms.

    A block whose lanes all keep this joint in the middle of its range, u = (q_max − q)/range in
    [0.3, 0.7], skips the discomfort terms: each is below 6e-28 there, far under the rounding of any
    sum it joins, and most perturbed reaches keep most joints that far from their limits.
    """
    middle = True
    for b in range(nb):
        u = (hi - qj[b]) * inv_range
        middle &= (u >= 0.3) & (u <= 0.7)
    if middle:
        for b in range(nb):
            displacement[b] += w * abs(qj[b] - rest)
        return
    for b in range(nb):
        s5, c5 = _sincos(effort.DISCOMFORT_GAIN * ((hi - qj[b]) * inv_range))
        near_hi = 0.5 * (s5 * _COS_A + c5 * _SIN_A + 1.0)  # ½(sin(5u + 1.571) + 1)
        near_lo = 0.5 * (_SIN_B * c5 - _COS_B * s5 + 1.0)  # ½(sin(5(1 − u) + 1.571) + 1)
        displacement[b] += w * abs(qj[b] - rest)
        discomfort[b] += _pow100(near_hi) + _pow100(near_lo)


@numba.njit(fastmath=_FAST, error_model="numpy", nogil=True, cache=True)
def _configuration_features(q, chain, rest_com, passive, sight, seg_w2, disp_w, lo, hi, rest_q, out, wrist):
    """φ 0..25 (distance, visibility, effort) of every configuration q (n, 15) into out[:, :26],
    and the world wrist into wrist (n, 3), BLOCK configurations at a time in structure of arrays."""
    n = q.shape[0]
    B = BLOCK
    ws = np.zeros(_ROWS * B)
    for start in range(0, n, B):
        nb = min(B, n - start)
        for b in range(nb):
            for j in range(NQ):
                ws[(_Q + j) * B + b] = q[start + b, j]
        for j in range(3, 13):
            _sincos_row(_row(ws, _Q + j), _row(ws, _SIN + j), _row(ws, _COS + j), nb)
        _kinematics(ws, nb, chain, rest_com)
        for a in range(4):
            r = _X + _DISTANCE_ROWS[a]
            for p in range(4):
                _proximity_row(
                    _row(ws, r),
                    _row(ws, r + 1),
                    _row(ws, r + 2),
                    passive[3 * p],
                    passive[3 * p + 1],
                    passive[3 * p + 2],
                    _row(ws, _PHI + 4 * a + p),
                    nb,
                )
        for k in range(7):
            r = _X + _VISIBILITY_ROWS[k]
            _off_gaze_row(_row(ws, r), _row(ws, r + 1), _row(ws, r + 2), sight, _row(ws, _PHI + 16 + k), nb)
        displacement, potential, discomfort = _row(ws, _PHI + 23), _row(ws, _PHI + 24), _row(ws, _PHI + 25)
        displacement[:] = 0.0
        discomfort[:] = 0.0
        for m in range(_N_BODY_JOINTS):
            _joint_effort_row(
                _row(ws, _Q + _FIRST_BODY_JOINT + m),
                disp_w[m],
                rest_q[m],
                hi[m],
                1.0 / (hi[m] - lo[m]),
                displacement,
                discomfort,
                nb,
            )
        dhu, dhf = _row(ws, _DH), _row(ws, _DH + 1)
        for b in range(nb):
            potential[b] = seg_w2[0] * dhu[b] * dhu[b] + seg_w2[1] * dhf[b] * dhf[b]
        for b in range(nb):
            for f in range(26):
                out[start + b, f] = ws[(_PHI + f) * B + b]
            for k in range(3):
                wrist[start + b, k] = ws[(_X + 15 + k) * B + b]


@numba.njit(error_model="numpy", nogil=True, cache=True)
def _path_rates(path, t, scale, dt, out, col):
    """The four smoothness rates of path t of ``path`` (T, N, D), scaled per coordinate, into
    out[t, :, col:col + 4]: the stencils and operation order of smoothness.path_rates, without
    FMA contraction, so that the two agree to rounding."""
    n, dims = path.shape[1], path.shape[2]
    inv_dt, inv_dt4, inv_dt6 = 1.0 / dt, 1.0 / dt**4, 1.0 / dt**6
    for i in range(n):
        step = 0.0
        acc = 0.0
        jerk = 0.0
        for k in range(dims):
            s = scale[k]
            xi = path[t, i, k] * s
            if i + 1 < n:
                x1 = path[t, i + 1, k] * s
                d = x1 - xi
                step += d * d
                if i >= 1:
                    x0 = path[t, i - 1, k] * s
                    a = (x1 - 2.0 * xi) + x0
                    acc += a * a
                    if i + 2 < n:
                        j = ((path[t, i + 2, k] * s - 3.0 * x1) + 3.0 * xi) - x0
                        jerk += j * j
        speed = np.sqrt(step) * inv_dt
        out[t, i, col] = speed
        out[t, i, col + 1] = speed * speed
        out[t, i, col + 2] = acc * inv_dt4
        out[t, i, col + 3] = jerk * inv_dt6


@numba.njit(error_model="numpy", nogil=True, cache=True)
def _smoothness(q, wrist, joint_scale, dt, out):
    """φ 26..33 of trajectories q (T, N, 15) with wrist paths (T, N, 3) into out (T, N, 34)."""
    metres = np.ones(3)
    for t in range(q.shape[0]):
        _path_rates(q, t, joint_scale, dt, out, 26)
        _path_rates(wrist, t, metres, dt, out, 30)


@numba.njit(fastmath=_FAST, error_model="numpy", cache=True)
def _rest_centres_of_mass(s, c, chain):
    sr, sl, er, el, wr, wl, cu, cf = _body_chain(s, c, chain)
    return cu + cf


@functools.cache
def _chain_constants(body: Body) -> tuple[float, ...]:
    """Torso, shoulder and elbow joint offsets, the six points' offsets and the two centre-of-mass
    fractions, as the flat tuple _body_chain reads."""
    joff = joint_offsets(body)
    elsewhere = np.delete(np.arange(13), _OFFSET_JOINTS)
    if np.any(joff[elsewhere]):
        raise ValueError(f"the fused kernel assumes joint offsets only at joints {_OFFSET_JOINTS} up to the wrist")
    poff = point_offsets(body)[[_SHOULDER_R, _SHOULDER_L, _ELBOW_R, _ELBOW_L, _WRIST_R, _WRIST_L]]
    frac = [COM_FRACTIONS[segment] for segment, _, _ in effort.SEGMENTS]
    return tuple(float(v) for v in (*joff[list(_OFFSET_JOINTS)].ravel(), *poff.ravel(), *frac))


@functools.cache
def _rest_com_in_pelvis(chain: tuple[float, ...]) -> np.ndarray:
    """The arm's centres of mass at rest in the pelvis frame by the kernel's own chain and sin/cos,
    so that Δh is exactly 0 at rest, (6,)."""
    sc = [_sincos(REST[j]) for j in range(6, 13)]
    com = np.array(_rest_centres_of_mass(tuple(s for s, _ in sc), tuple(c for _, c in sc), chain))
    com.setflags(write=False)
    return com


def fused_waypoint_features(q: np.ndarray, ctx: Context, dt: float) -> np.ndarray:
    """φ_i ``(T, N, 34)`` for configurations q ``(T, N, 15)`` (already validated), in one pass."""
    t, n, _ = q.shape
    q = np.ascontiguousarray(q, dtype=np.float64)
    body = ctx.active_body
    chain = _chain_constants(body)
    passive = ctx.passive_points[[_PELVIS, _WRIST_R, _ELBOW_R, _SHOULDER_R]].ravel()
    bj = BODY_JOINTS
    out = np.empty((t, n, NF))
    wrist = np.empty((t, n, 3))
    _configuration_features(
        q.reshape(t * n, NQ),
        chain,
        _rest_com_in_pelvis(chain),
        passive,
        np.concatenate([ctx.passive_head, ctx.passive_gaze]),
        effort.segment_weights(body) ** 2,
        effort.DISPLACEMENT_WEIGHTS / MOTION_RANGE[bj],
        LOWER[bj],
        UPPER[bj],
        REST[bj],
        out.reshape(t * n, NF),
        wrist.reshape(t * n, 3),
    )
    _smoothness(q, wrist, smoothness.JOINT_SCALE, float(dt), out)
    return out
