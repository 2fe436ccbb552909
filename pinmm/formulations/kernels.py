"""The formulas the servo and forward formulations share, each written once, for n arm joints.

Every kernel works on floats (the right-hand side) and on numpy arrays of one shape (the
vectorised sampling: one entry per sample), like :class:`pinmm.kinematics.ARRAYS`: matrices are
tuples (or lists) of rows, each row a sequence of entries (floats or (N,) arrays).

Notation (MODEL.md, "Task"; q = [x, y, psi, theta_1 .. theta_n]):

* the task rows: X, Y of the end effector in {S} and, for n = 3, the tool angle phi (the
  end-effector frame's x-axis in the X-Y plane of {S}). J is the task Jacobian, n rows of
  3 + n entries (x, y, psi, then the arm's); J_v its (y, psi) columns, J_a its arm columns
  (n x n). phi's row is the frame Jacobian's angular-z row in LOCAL_WORLD_ALIGNED, the
  constant [0, 0, 1, s_1 .. s_n] (planar rotations about parallel axes), so its dJ/dt qd term
  is 0;
* G = J_a^-1 (:func:`arm_inverse`); the arm rates G (v_des - J_b qd_b) (:func:`arm_rates`);
  H = G J_v (:func:`vehicle_columns`): minus the arm accelerations that keep the task for
  unit vehicle accelerations;
* the 2 x 2 Schur complement S on (ydd, psidd) (:func:`schur_complement`, which gives H
  too), its determinant
  and reciprocal condition (:func:`schur_determinant`), the servo solve (:func:`servo_solve`),
  the arm rows of M qdd + b (:func:`arm_forces`: the torques) and the arm accelerations for
  given vehicle accelerations (:func:`arm_accelerations`).

Each formula is written once, as a generator of straight-line source over the joint count n
(the ``_body_*`` functions below give a formula's lines in the notation's names, the ``_src_*``
ones wrap them into kernels); :func:`kernels_for` compiles it for n = 2 and 3 (Python loops
over the joints would cost the right-hand side several microseconds). The servo right-hand
side's chain (Schur complement, determinant, solve, power) is also compiled as one function,
``servo_rhs``, from the same bodies: one call and no intermediate tuples. The sums over
the arm joints start from their first term in joint order, so for the paper's arm each result
is the hand-unrolled two-joint formula to the last bit. :func:`kernel_source` shows the code.
"""

from __future__ import annotations

from types import SimpleNamespace

from .._codegen import compile_functions, function

__all__ = ["kernels_for", "kernel_source", "arm_inverse", "solve", "mat_vec", "arm_rates",
           "vehicle_columns", "schur_complement", "schur_determinant", "servo_solve",
           "arm_forces", "arm_accelerations", "power", "traction_elimination", "JOINT_COUNTS"]

#: The arm joint counts the kernels are compiled for.
JOINT_COUNTS = (2, 3)


# ----------------------------------------------------------------- the formulas, once
def _sum(terms) -> str:
    """``a + b + c``: evaluated left to right, ((a + b) + c), from the first term."""
    return " + ".join(terms)


def _tup(items) -> str:
    return "(" + ", ".join(items) + ",)"


def _unpack_rows(name: str, rows: int, cols: int, prefix: str, upper: bool = False,
                 col0: int = 0) -> str:
    """``(p00, p01, ..), (p10, ..) = name`` (``_`` below the diagonal with ``upper``)."""
    out = []
    for i in range(rows):
        out.append("(" + ", ".join("_" if upper and j < i else f"{prefix}{i}{j}"
                                   for j in range(col0, col0 + cols)) + ",)")
    return ", ".join(out) + f" = {name}"


def _rows_of(prefix: str, rows: int, cols: int) -> str:
    """``((p00, p01,), (p10, ..),)``: the rows of the matrix held in the names p<i><j>."""
    return _tup(_tup(f"{prefix}{i}{j}" for j in range(cols)) for i in range(rows))


def _kernel(head: str, unpack: list, body: list, result: str) -> str:
    """The source ``def head:`` with the ``unpack`` lines, the ``body`` lines (each formula's
    lines, in the names of the module's notation) and ``return result``."""
    return function(head, unpack + body, result)


def _names(prefix: str, count: int) -> str:
    """``p0, p1, ..,`` (for an unpacking)."""
    return ", ".join(f"{prefix}{i}" for i in range(count)) + ","


def _body_arm_inverse(n: int) -> list:
    """G = J_a^-1 into g<i><j>, from the task rows J<i><j> (adjugate / determinant)."""
    a = [[f"J{i}{3 + j}" for j in range(n)] for i in range(n)]
    if n == 2:
        return [f"detJ = {a[0][0]} * {a[1][1]} - {a[0][1]} * {a[1][0]}",
                f"g00, g01 = {a[1][1]} / detJ, -{a[0][1]} / detJ",
                f"g10, g11 = -{a[1][0]} / detJ, {a[0][0]} / detJ"]
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a
    return [f"c00 = {a11} * {a22} - {a12} * {a21}",
            f"c01 = {a12} * {a20} - {a10} * {a22}",
            f"c02 = {a10} * {a21} - {a11} * {a20}",
            f"detJ = {a00} * c00 + {a01} * c01 + {a02} * c02",
            f"g00, g01, g02 = (c00 / detJ, ({a02} * {a21} - {a01} * {a22}) / detJ, "
            f"({a01} * {a12} - {a02} * {a11}) / detJ)",
            f"g10, g11, g12 = (c01 / detJ, ({a00} * {a22} - {a02} * {a20}) / detJ, "
            f"({a02} * {a10} - {a00} * {a12}) / detJ)",
            f"g20, g21, g22 = (c02 / detJ, ({a01} * {a20} - {a00} * {a21}) / detJ, "
            f"({a00} * {a11} - {a01} * {a10}) / detJ)"]


def _src_arm_inverse(n: int) -> str:
    return _kernel("arm_inverse(J)", [_unpack_rows('J', n, 3 + n, 'J')], _body_arm_inverse(n),
                   _rows_of("g", n, n))


def _gv(n: int, vec: str) -> str:
    """The entries of G @ vec (vec0 .. vec<n-1>), G unpacked as g<i><j>."""
    return _tup(_sum(f"g{i}{j} * {vec}{j}" for j in range(n)) for i in range(n))


def _src_mat_vec(n: int) -> str:
    return (f"def mat_vec(G, e):\n    {_unpack_rows('G', n, n, 'g')}\n"
            f"    {', '.join(f'e{j}' for j in range(n))}, = e\n"
            f"    return {_gv(n, 'e')}\n")


def _body_arm_rates(n: int) -> list:
    """The arm rates thd<i> = G (v_des - J_b qd_b) from g<i><j>, J<i><j>, the vehicle rates
    v, dy, dpsi and the desired rates w<i>."""
    lines = [f"r{i} = w{i} - (J{i}0 * v + J{i}1 * dy + J{i}2 * dpsi)" for i in range(n)]
    return lines + [f"{_names('thd', n)} = {_gv(n, 'r')}"]


def _rates_unpack(n: int) -> list:
    """The unpacking of the vehicle rates vb and the desired rates vdes (n)."""
    return ["v, dy, dpsi = vb", f"{_names('w', n)} = vdes"]


def _src_arm_rates(n: int) -> str:
    return _kernel("arm_rates(G, J, vb, vdes)",
                   [_unpack_rows('G', n, n, 'g'), _unpack_rows('J', n, 3 + n, 'J')]
                   + _rates_unpack(n), _body_arm_rates(n), _tup(f"thd{i}" for i in range(n)))


def _src_arm_inverse_rates(n: int) -> str:
    return _kernel("arm_inverse_rates(J, vb, vdes)",
                   [_unpack_rows('J', n, 3 + n, 'J')] + _rates_unpack(n),
                   _body_arm_inverse(n) + _body_arm_rates(n),
                   f"{_rows_of('g', n, n)}, {_tup(f'thd{i}' for i in range(n))}")


def _h(a: int, k: int, n: int) -> str:
    """H[a][k] = (G J_v)[a][k]: row a of G times the column y (k = 0) or psi (k = 1) of J."""
    return _sum(f"g{a}{i} * J{i}{1 + k}" for i in range(n))


def _src_vehicle_columns(n: int) -> str:
    H = _tup(f"({_h(a, 0, n)}, {_h(a, 1, n)})" for a in range(n))
    return (f"def vehicle_columns(G, J):\n    {_unpack_rows('G', n, n, 'g')}\n"
            f"    {_unpack_rows('J', n, 3 + n, 'J')}\n    return {H}\n")


def _src_arm_accelerations(n: int) -> str:
    lines = ["def arm_accelerations(G, e, J, ydd, psidd):", f"    {_unpack_rows('G', n, n, 'g')}",
             f"    {_unpack_rows('J', n, 3 + n, 'J')}",
             f"    {', '.join(f'e{i}' for i in range(n))}, = e"]
    lines += [f"    c{i} = e{i} - J{i}1 * ydd - J{i}2 * psidd" for i in range(n)]
    return "\n".join(lines) + f"\n    return {_gv(n, 'c')}\n"


def _body_schur_complement(n: int) -> list:
    """h<a>0, h<a>1 (H = G J_v), T11, T12, T<a> and S00, S01, S10, S11 from the mass matrix's
    upper triangle M<i><j> (rows 0 .. 2), bs, g<i><j> and J<i><j>."""
    T = [f"M2{j} - bs * M0{j}" for j in range(3, 3 + n)]
    S = [f"M11 - ({_sum(f'M1{3 + a} * h{a}0' for a in range(n))})",
         f"M12 - ({_sum(f'M1{3 + a} * h{a}1' for a in range(n))})",
         f"T11 - ({_sum(f'T{a} * h{a}0' for a in range(n))})",
         f"T12 - ({_sum(f'T{a} * h{a}1' for a in range(n))})"]
    return ([f"h{a}0, h{a}1 = {_h(a, 0, n)}, {_h(a, 1, n)}" for a in range(n)]
            + ["T11, T12 = M12 - bs * M01, M22 - bs * M02", f"{_names('T', n)} = {_tup(T)}",
               f"S00, S01, S10, S11 = {', '.join(S)}"])


def _schur_result(n: int) -> str:
    return (f"{_tup(f'T{a}' for a in range(n))}, {_tup(f'(h{a}0, h{a}1)' for a in range(n))}, "
            "(S00, S01, S10, S11)")


def _src_schur_complement(n: int) -> str:
    rows = [f"{', '.join(f'M{i}{j}' for j in range(3 + n))} = Mu[{i}]" for i in range(3)]
    return _kernel("schur_complement(Mu, bs, G, J)",
                   rows + [_unpack_rows('G', n, n, 'g'), _unpack_rows('J', n, 3 + n, 'J')],
                   _body_schur_complement(n), _schur_result(n))


def _body_schur_determinant() -> list:
    """detS and rcond (2 |det S| / ||S||_F^2) from S00, S01, S10, S11."""
    return ["detS = S00 * S11 - S01 * S10",
            "rcond = 2.0 * abs(detS) / (S00 * S00 + S01 * S01 + S10 * S10 + S11 * S11)"]


def _src_schur_determinant(n: int) -> str:
    return _kernel("schur_determinant(S)", ["S00, S01, S10, S11 = S"],
                   _body_schur_determinant(), "detS, rcond")


def _tau_lines(n: int, th: str) -> list:
    """tau<a> = (the arm rows of M qdd + b) for qdd = [0, ydd, psidd, th0 ..]: the lines of
    the arm forces (the upper triangle of M: M<min><max>)."""
    out = []
    for a in range(n):
        terms = [f"M1{3 + a} * ydd", f"M2{3 + a} * psidd"]
        terms += [f"M{3 + min(c, a)}{3 + max(c, a)} * {th}{c}" for c in range(n)]
        out.append(f"tau{a} = {_sum(terms + [f'b{3 + a}'])}")
    return out


def _mass_rows(n: int) -> str:
    k = 3 + n
    return _unpack_rows("Mu", k, k, "M", upper=True)


def _body_servo_solve(n: int) -> list:
    """ydd, psidd, th<a>, f, tau<a> from the mass matrix's upper triangle M<i><j>, bs, the
    Schur complement's T<a>, h<a>0, h<a>1, S00 .. S11 and detS, g<i><j>, e<j> and b<i>."""
    lines = [f"{_names('G', n)} = {_gv(n, 'e')}",
             "t0, t1 = b1, b2 - bs * b0",
             f"R0 = -({_sum(['t0'] + [f'M1{3 + a} * G{a}' for a in range(n)])})",
             f"R1 = -({_sum(['t1'] + [f'T{a} * G{a}' for a in range(n)])})",
             "ydd = (S11 * R0 - S01 * R1) / detS",
             "psidd = (-S10 * R0 + S00 * R1) / detS"]
    lines += [f"th{a} = G{a} - h{a}0 * ydd - h{a}1 * psidd" for a in range(n)]
    lines.append("# generalized forces S^T tau + f e_f = M qdd + b (rows x and the arm's)")
    f_terms = ['M01 * ydd', 'M02 * psidd'] + [f'M0{3 + a} * th{a}' for a in range(n)] + ['b0']
    lines.append(f"f = {_sum(f_terms)}")
    return lines + _tau_lines(n, "th")


def _servo_unpack(n: int) -> list:
    """The unpacking of servo_solve's e and b (3 + n)."""
    return [f"{_names('b', 3 + n)} = b", f"{_names('e', n)} = e"]


def _servo_result(n: int) -> str:
    return f"ydd, psidd, {_tup(f'th{a}' for a in range(n))}, f, {_tup(f'tau{a}' for a in range(n))}"


def _src_servo_solve(n: int) -> str:
    return _kernel("servo_solve(Mu, bs, schur, detS, G, e, b)",
                   [_mass_rows(n),
                    f"({_names('T', n)}), ({', '.join(f'(h{a}0, h{a}1)' for a in range(n))},), "
                    "(S00, S01, S10, S11) = schur", _unpack_rows('G', n, n, 'g')]
                   + _servo_unpack(n), _body_servo_solve(n), _servo_result(n))


def _src_arm_forces(n: int) -> str:
    k = 3 + n
    lines = ["def arm_forces(Mu, ydd, psidd, thdd, b):", f"    {_mass_rows(n)}",
             f"    {', '.join(f'a{c}' for c in range(n))}, = thdd",
             f"    {', '.join(f'b{i}' for i in range(k))}, = b"]
    lines += [f"    {line}" for line in _tau_lines(n, "a")]
    return "\n".join(lines) + f"\n    return {_tup(f'tau{a}' for a in range(n))}\n"


def _src_traction_elimination(n: int) -> str:
    k = 3 + n
    rows = (f"    {', '.join(f'i0{j}' for j in range(k))}, = Mi[0]\n"
            f"    i12 = Mi[1][2]\n    {', '.join(f'i2{j}' for j in range(2, k))}, = Mi[2][2:]\n")
    out = ["a1 + f * (i01 + bs * i12)", "a2 + f * (i02 + bs * i22)"]
    out += [f"a{j} + f * (i0{j} + bs * i2{j})" for j in range(3, k)]
    return (f"def traction_elimination(a, Mi, bs):\n"
            f"    {', '.join(f'a{j}' for j in range(k))}, = a\n{rows}"
            f"    f = -a0 / (i00 + bs * i02)\n    return {', '.join(out)}, f\n")


def _src_desired_motion(n: int) -> str:
    Ge = _gv(n, "e")[1:-2]  # the entries of G e
    D = ", ".join(f"-({_h(a, k, n)})" for a in range(n) for k in (0, 1))
    return (f"def desired_motion(G, J, e):\n    {_unpack_rows('G', n, n, 'g')}\n"
            f"    {_unpack_rows('J', n, 3 + n, 'J')}\n"
            f"    {', '.join(f'e{j}' for j in range(n))}, = e\n"
            f"    return ({Ge}, {D})\n")


def _src_generalized_input(n: int) -> str:
    Q = ", ".join(f"Q{i}" for i in range(3 + n))
    out = ["Q0", "Q1 + w", "Q2"] + [f"Q{3 + a} + t{a}" for a in range(n)]
    return (f"def generalized_input(Q, w, tau):\n    {Q}, = Q\n"
            f"    {', '.join(f't{a}' for a in range(n))}, = tau\n"
            f"    return [{', '.join(out)}]\n")


def _joint_law(name: str, n: int, first: int, term) -> str:
    """A per-joint control law ``name(first, kp, kd, th_d, q, dth_d, qd)`` returning the list
    of ``term(a)`` for the joints a: q, qd the full measured lists (3 + n), kp, kd, th_d,
    dth_d n entries each, ``first`` a list of ``first`` entries (f0 ..)."""
    def names(prefix, count, skip=0):
        return ", ".join(["_"] * skip + [f"{prefix}{a}" for a in range(count)]) + ","
    return (f"def {name}(first, kp, kd, th_d, q, dth_d, qd):\n"
            f"    {names('th', n, 3)} = q\n    {names('w', n, 3)} = qd\n"
            f"    {names('p', n)} = kp\n    {names('v', n)} = kd\n"
            f"    {names('d', n)} = th_d\n    {names('u', n)} = dth_d\n"
            f"    {names('f', first)} = first\n"
            f"    return [{', '.join(term(a) for a in range(n))}]\n")


def _src_computed_torque_reference(n: int) -> str:
    return _joint_law("computed_torque_reference", n, n,
                      lambda a: f"f{a} + v{a} * (u{a} - w{a}) + p{a} * (d{a} - th{a})")


def _src_pd_gravity(n: int) -> str:
    return _joint_law("pd_gravity", n, 3 + n,
                      lambda a: f"p{a} * (d{a} - th{a}) + v{a} * (u{a} - w{a}) + f{3 + a}")


def _src_coupled_base(n: int) -> str:
    k = 3 + n
    base = (("M01", "M02"), ("M11", "M12"), ("M12", "M22"))  # M_i1, M_i2 (upper triangle)
    lines = ["def coupled_base(Mu, D, c, Q, h, bs):", f"    {_mass_rows(n)}",
             f"    {', '.join(f'D{a}{j}' for a in range(n) for j in (0, 1))}, = D",
             f"    {', '.join(f'c{a}' for a in range(n))}, = c",
             f"    {', '.join(f'Q{i}' for i in range(k))}, = Q",
             f"    {', '.join(f'h{i}' for i in range(k))}, = h"]
    for i, (b0, b1) in enumerate(base):
        for j, b in enumerate((b0, b1)):
            lines.append(f"    A{i}{j} = {_sum([b] + [f'M{i}{3 + a} * D{a}{j}' for a in range(n)])}")
        lines.append(f"    r{i} = {' - '.join([f'Q{i}', f'h{i}'] + [f'M{i}{3 + a} * c{a}' for a in range(n)])}")
    lines += ["    B00, B01, s1 = A20 - bs * A00, A21 - bs * A01, r2 - bs * r0",
              "    det = A10 * B01 - A11 * B00",
              "    return (r1 * B01 - A11 * s1) / det, (A10 * s1 - B00 * r1) / det"]
    return "\n".join(lines) + "\n"


def _body_power(n: int) -> list:
    """P_a = sum_i tau<i> thd<i> (the actuators' power)."""
    return [f"P_a = {_sum(f'tau{i} * thd{i}' for i in range(n))}"]


def _src_power(n: int) -> str:
    return _kernel("power(tau, rates)",
                   [f"{_names('tau', n)} = tau", f"{_names('thd', n)} = rates"],
                   _body_power(n), "P_a")


def _src_servo_rhs(n: int) -> str:
    """The servo solve of one right-hand side call (floats): the Schur complement, its
    determinant, the singularity check, the solve and the actuators' power, one function
    (the bodies above, in one scope: no intermediate tuples)."""
    unpack = ([_mass_rows(n), _unpack_rows('G', n, n, 'g'), _unpack_rows('J', n, 3 + n, 'J')]
              + _servo_unpack(n) + [f"{_names('thd', n)} = thd"])
    body = (_body_schur_complement(n) + _body_schur_determinant()
            + ["if not rcond > tol:", "    return detS, rcond, None"]
            + _body_servo_solve(n) + _body_power(n))
    return _kernel("servo_rhs(Mu, bs, G, J, e, b, thd, tol)", unpack, body,
                   f"detS, rcond, ({_servo_result(n)}, P_a)")


_SOURCES = (_src_arm_inverse, _src_mat_vec, _src_arm_rates, _src_arm_inverse_rates,
            _src_vehicle_columns, _src_arm_accelerations, _src_schur_complement,
            _src_schur_determinant, _src_servo_solve, _src_servo_rhs, _src_arm_forces,
            _src_traction_elimination, _src_desired_motion, _src_generalized_input,
            _src_computed_torque_reference, _src_pd_gravity, _src_coupled_base, _src_power)
_DOCS = {
    "arm_inverse": "G = J_a^-1 (rows) from the task rows J (n rows of 3 + n entries; the arm "
                   "columns are J[i][3:]), by the closed form (adjugate / determinant).",
    "mat_vec": "G e (a tuple) for the rows G (n x n) and the vector e (n).",
    "arm_rates": "The arm rates (n) [rad/s] from J qd = v_des: G (v_des - J_b qd_b); G = J_a^-1, "
                 "J the task rows, vb = (v [m/s], dy [m/s], dpsi [rad/s]), vdes the task's "
                 "desired rates (dX, dY [m/s], and dphi [rad/s] for n = 3).",
    "arm_inverse_rates": "(G, arm rates): arm_inverse(J) and arm_rates(G, J, vb, vdes) in one "
                         "call (the same bits).",
    "vehicle_columns": "H = G J_v (n rows of 2): per arm joint, minus its acceleration per unit "
                       "ydd [rad/m] and per unit psidd [-] that keeps the task.",
    "arm_accelerations": "The arm accelerations (n) [rad/s^2] that keep the task for the "
                         "vehicle accelerations ydd [m/s^2], psidd [rad/s^2]: G (e - J_v a_b), "
                         "e = a_des - dJ/dt qd (n) in {S}.",
    "schur_complement": "(T, H, S): the 2x2 Schur complement S = (S00, S01, S10, S11) on "
                        "(ydd, psidd) of the servo system with the traction eliminated (rows y "
                        "and psi - b sin(psi) x) and the arm accelerations G e - H a_b "
                        "substituted; T the arm entries (n) of the psi - b sin(psi) x row, H = "
                        "G J_v (vehicle_columns). Mu: the mass matrix's rows (upper triangle "
                        "valid, at least 3 rows) [kg, kg m, kg m^2]; bs = b sin psi [m]; G = "
                        "J_a^-1; J the task rows.",
    "schur_determinant": "(det S [kg^2 m^2], its reciprocal condition 2 |det S| / ||S||_F^2 "
                         "[-]) of the Schur complement S = (S00, S01, S10, S11) of "
                         "schur_complement.",
    "servo_rhs": "(detS, rcond, (ydd, psidd, arm accelerations (n), f, tau (n), P_a)) of the "
                 "servo system, one right-hand side's solve in one call (floats; the same bits "
                 "as schur_complement, schur_determinant, servo_solve and power): Mu the mass "
                 "matrix's rows (upper triangle valid), bs = b sin psi [m], G = J_a^-1, J the "
                 "task rows, e = a_des - dJ/dt qd (n), b = h - Q (3 + n), thd the arm rates "
                 "(n) [rad/s]; (detS, rcond, None) without the solve when rcond <= tol "
                 "(numerically singular).",
    "servo_solve": "(ydd, psidd, arm accelerations (n), f, tau (n)) of the servo system by the "
                   "Schur complement: Mu the mass matrix's rows (upper triangle valid), bs = "
                   "b sin psi [m], schur = (T, H, S) of schur_complement, detS = det S, G = "
                   "J_a^-1, e = a_des - dJ/dt qd (n) (G e: the arm accelerations for a still "
                   "vehicle), b = h - Q (3 + n) [N, N, N m, ...].",
    "arm_forces": "The arm rows (n) of M qdd + b [N m] for qdd = [0, ydd, psidd, thdd] (Mu the "
                  "mass matrix's rows, upper triangle valid): the torques that realise the "
                  "motion when b = h - Q.",
    "traction_elimination": "(ydd, psidd, arm accelerations (n), f) with xdd = 0 from the "
                            "accelerations a (3 + n) without traction (ABA) and the rows of "
                            "M^-1 (upper triangle valid, at least 3 rows): qdd = a + f M^-1 e_f, "
                            "e_f = [1, 0, b sin psi, 0 ..], bs = b sin psi [m], f = -a_x / "
                            "(M^-1 e_f)_x [N].",
    "desired_motion": "(G e (n), then -H row by row (2 n)) as one flat tuple: the desired "
                      "joint accelerations for a still vehicle [rad/s^2] and their Jacobian "
                      "d(ddtheta_d)/d(ydd, psidd) = -G J_v, from G, the task rows J and e.",
    "generalized_input": "Q + [0, w, 0, tau] (a list of 3 + n): the generalized force of the "
                         "force elements Q with the weight compensation w = m_B g [N] on y and "
                         "the torques tau [N m] on the arm (the input of ABA).",
    "computed_torque_reference": "ddtheta* (a list of n) = a + kd (dtheta_d - dtheta) + kp "
                                 "(theta_d - theta) [rad/s^2]: first = a (n), the desired "
                                 "accelerations; kp, kd per joint; q, qd the full measured "
                                 "coordinates and rates (3 + n).",
    "pd_gravity": "tau (a list of n) = kp (theta_d - theta) + kd (dtheta_d - dtheta) + g_theta "
                  "[N m]: first = the generalized gravity (3 + n); kp, kd per joint; q, qd the "
                  "full measured coordinates and rates (3 + n).",
    "coupled_base": "(ydd [m/s^2], psidd [rad/s^2]) of the coupled equations M qdd + h = Q + "
                    "f e_f with xdd = 0 and the arm accelerations c + D (ydd, psidd): rows x, "
                    "y, psi, the traction f eliminated by row psi - b sin(psi) row x. Mu the "
                    "mass matrix's rows (upper triangle valid), D (n x 2, row by row: 2 n "
                    "entries), c (n), Q, h "
                    "(3 + n), bs = b sin psi [m].",
    "power": "The actuators' power sum_i tau_i dtheta_i [W].",
}


def kernel_source(n: int) -> str:
    """The source of the kernels compiled for n arm joints (straight-line code)."""
    if n not in JOINT_COUNTS:
        raise ValueError(f"the kernels are compiled for n in {JOINT_COUNTS} arm joints, not {n}")
    return "\n\n".join(src(n) for src in _SOURCES)


def _compile(n: int) -> SimpleNamespace:
    out = compile_functions({src.__name__[len("_src_"):]: src(n) for src in _SOURCES},
                            {name: f"{doc} (n = {n}; floats or arrays)"
                             for name, doc in _DOCS.items()},
                            __name__, name_of=lambda name: f"_{name}_{n}")
    # module-level names, so that pickle finds the functions (a problem sent to a pool)
    globals().update({fn.__name__: fn for fn in out.values()})
    return SimpleNamespace(n=n, **out)


_KERNELS = {n: _compile(n) for n in JOINT_COUNTS}


def kernels_for(n: int) -> SimpleNamespace:
    """The kernels compiled for n arm joints (n = 2 or 3): a namespace with ``arm_inverse``,
    ``mat_vec``, ``arm_rates``, ``arm_inverse_rates``, ``vehicle_columns``,
    ``arm_accelerations``, ``schur_complement``, ``schur_determinant``, ``servo_solve``,
    ``servo_rhs``, ``arm_forces``, ``traction_elimination``, ``desired_motion``,
    ``generalized_input``, ``computed_torque_reference``, ``pd_gravity``, ``coupled_base``,
    ``power`` (the module's functions of the same names, without the dispatch on n; the
    fused ``arm_inverse_rates`` and ``servo_rhs`` of the servo right-hand side are built from
    the same formula bodies as the kernels they chain)."""
    try:
        return _KERNELS[n]
    except KeyError:
        raise ValueError(f"the kernels are compiled for n in {JOINT_COUNTS} arm joints, "
                         f"not {n}") from None


# ----------------------------------------------------------------- the public entry points
def arm_inverse(J) -> tuple:
    """G = J_a^-1 from the task rows J (n = 2 or 3 rows of 3 + n entries, floats or arrays)."""
    return _KERNELS[len(J)].arm_inverse(J)


def mat_vec(G, e) -> tuple:
    """G e for the n x n rows G and the vector e (n = 2 or 3)."""
    return _KERNELS[len(e)].mat_vec(G, e)


def arm_rates(G, J, vb, vdes) -> tuple:
    """The arm rates G (v_des - J_b qd_b) [rad/s]: G = J_a^-1, J the task rows, vb the vehicle
    rates (v [m/s], dy [m/s], dpsi [rad/s]), vdes the task's desired rates (n)."""
    return _KERNELS[len(J)].arm_rates(G, J, vb, vdes)


def vehicle_columns(G, J) -> tuple:
    """H = G J_v (n rows of 2) from G = J_a^-1 and the task rows J."""
    return _KERNELS[len(J)].vehicle_columns(G, J)


def arm_accelerations(G, e, J, ydd, psidd) -> tuple:
    """G (e - J_v (ydd, psidd)) [rad/s^2]: the arm accelerations that keep the task, from
    G = J_a^-1, e = a_des - dJ/dt qd (n), the task rows J and the vehicle accelerations
    ydd [m/s^2], psidd [rad/s^2]."""
    return _KERNELS[len(e)].arm_accelerations(G, e, J, ydd, psidd)


def schur_complement(Mu, bs, G, J) -> tuple:
    """(T, H, S) of the servo system's Schur complement on (ydd, psidd) (see the module):
    Mu the mass matrix's rows (upper triangle valid), bs = b sin psi [m], G = J_a^-1, J the
    task rows."""
    return _KERNELS[len(J)].schur_complement(Mu, bs, G, J)


def servo_solve(Mu, bs, schur, detS, G, e, b) -> tuple:
    """(ydd, psidd, arm accelerations, f, tau) of the servo system: Mu the mass matrix's rows
    (upper triangle valid), bs = b sin psi [m], schur of :func:`schur_complement`, detS its
    determinant, G = J_a^-1, e = a_des - dJ/dt qd (n), b = h - Q (3 + n)."""
    return _KERNELS[len(e)].servo_solve(Mu, bs, schur, detS, G, e, b)


def arm_forces(Mu, ydd, psidd, thdd, b) -> tuple:
    """The arm rows of M qdd + b [N m] for qdd = [0, ydd, psidd, thdd]: Mu the mass matrix's
    rows (upper triangle valid), ydd [m/s^2], psidd [rad/s^2], thdd the arm accelerations
    [rad/s^2], b (3 + n) [N, N, N m, ...]."""
    return _KERNELS[len(thdd)].arm_forces(Mu, ydd, psidd, thdd, b)


def traction_elimination(a, Mi, bs) -> tuple:
    """(ydd, psidd, arm accelerations, f) with xdd = 0 from ABA's accelerations a (3 + n)
    without traction, Mi the rows of M^-1 (upper triangle valid, at least 3) and bs = b sin
    psi [m]."""
    return _KERNELS[len(a) - 3].traction_elimination(a, Mi, bs)


def power(tau, rates):
    """sum_i tau_i dtheta_i [W] of the torques tau [N m] and the joint rates [rad/s]."""
    return _KERNELS[len(tau)].power(tau, rates)


def schur_determinant(S):
    """(det S [kg^2 m^2], its reciprocal condition 2 |det S| / ||S||_F^2 [-]) of the Schur
    complement S = (S00, S01, S10, S11) of :func:`schur_complement` (floats or arrays)."""
    return _KERNELS[2].schur_determinant(S)


def solve(A, b) -> tuple:
    """x with A x = b for the symmetric n x n matrix A (n = 2 or 3) given by its upper
    triangle (A[i][j] read for i <= j) and b (n entries), by the closed form."""
    if len(b) == 2:
        (a00, a01), (_, a11) = A
        b0, b1 = b
        det = a00 * a11 - a01 * a01
        return (a11 * b0 - a01 * b1) / det, (-a01 * b0 + a00 * b1) / det
    (a00, a01, a02), (_, a11, a12), (_, _, a22) = A
    rows = ((0.0, 0.0, 0.0, a00, a01, a02), (0.0, 0.0, 0.0, a01, a11, a12),
            (0.0, 0.0, 0.0, a02, a12, a22))
    return mat_vec(arm_inverse(rows), b)
