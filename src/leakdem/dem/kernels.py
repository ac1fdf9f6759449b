"""The compiled time-stepping kernel: contact forces, wall forces, integration.

Everything here is a numba function of arrays and scalars. One call advances up to
``n_steps`` steps and returns early when the neighbour list must be rebuilt (some
particle or wall moved more than half the skin) or when the state goes unstable.

Determinism: every parallel loop writes only memory owned by its iteration (a contact
slot, a particle) and every sum runs in a fixed order, so the result is bit-identical for
any thread count. Contacts use a half neighbour list; each contact is evaluated once into
its slot, and each particle then gathers its slots (as first body) and its reverse slots
(as second body): no write races and no atomics.

Contact coefficients come from a table, one row per ordered pair of materials
(``Materials.table()``; ``law.pair_row``): a ball-ball contact reads its pair's row, a
ball-wall contact its material's own.

Integration is PFC's centred finite difference: ``v(t + dt/2) = v(t - dt/2) + a(t) dt``,
``x(t + dt) = x(t) + v(t + dt/2) dt``. Local damping (PFC) acts per degree of freedom
against the velocity with magnitude ``alpha |F_unbalanced|``.

Still bodies (``motion``): a FIXED body is never integrated. A contact between two
fixed bodies is not recomputed: its force and history stay as they are. With every body
AWAKE the arithmetic is exactly that of a scene without fixed bodies.
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from .geometry import closest_point
from .law import C_DASHPOT, C_MU, C_MU_R, PAIR, WALL, compose, constants, pair_row

# Return codes of ``advance``.
DONE = 0
NEEDS_REBUILD = 1
UNSTABLE = 2

# Per-particle motion states. (1 was a sleeping body, an option since removed: a state
# that holds it is read as AWAKE.)
AWAKE = 0
FIXED = 2

# Per-particle status codes written on instability.
BAD_OVERLAP = 1
BAD_NONFINITE = 2


@nb.njit(parallel=True, cache=True)
def _pair_forces(parts, x, z, vx, vz, w, r, m, alive, motion, any_still, hot, step,
                 nb_start, nb_j, hist, out, status, flags, law, coef, n_mat, material, dt,
                 max_overlap_ratio):
    """Ball-ball contacts: one slot per half-list pair; ``out[k]`` = (fx, fz) on the
    second body, torque on the first, torque on the second; ``hist[k]`` = (fs, mr).
    ``law``, ``coef``: the contact law's code and coefficient table (``Materials``: row
    ``pair_row(n_mat, material[a], material[b])`` for the pair a, b).
    A pair of still (fixed) bodies keeps its slot as it is. A still body whose ``hot``
    stamp is not this ``step`` has no awake neighbour (``_mark_hot``): its whole row is
    skipped unread. ``any_still`` False (no body fixed) skips those checks.
    ``parts``: the contiguous ranges of rows, one per thread (``_even``, ``_balance``)."""
    dashpot_mode = int(coef[0, C_DASHPOT])  # one per scene (Materials refuses a mix)
    for c in nb.prange(parts.shape[0] - 1):
        for a in range(parts[c], parts[c + 1]):
            alive_a = alive[a]
            mat_a = material[a]
            still_a = any_still and motion[a] != AWAKE
            if still_a and hot[a] != step:
                continue  # every partner is still too: nothing in this row can change
            xa = x[a]
            za = z[a]
            ra = r[a]
            for k in range(nb_start[a], nb_start[a + 1]):
                b = nb_j[k]
                if still_a and motion[b] != AWAKE and alive_a and alive[b]:
                    continue  # neither body moves: force and history stand
                dx = x[b] - xa
                dz = z[b] - za
                rsum = ra + r[b]
                d2 = dx * dx + dz * dz
                if d2 >= rsum * rsum or not (alive_a and alive[b]):
                    # Separated: clear only what is set, so idle slots cost a read, not writes.
                    if out[k, 0] != 0.0 or out[k, 1] != 0.0 or hist[k, 0] != 0.0 or hist[k, 1] != 0.0:
                        hist[k, 0] = 0.0
                        hist[k, 1] = 0.0
                        out[k, 0] = 0.0
                        out[k, 1] = 0.0
                        out[k, 2] = 0.0
                        out[k, 3] = 0.0
                    continue
                dist = math.sqrt(d2)
                nx = dx / dist
                nz = dz / dist
                ov = rsum - dist
                rb = r[b]
                if ov > max_overlap_ratio * min(ra, rb):
                    status[a] = BAD_OVERLAP
                    flags[0] = 1
                # Contact point in the middle of the overlap (PFC).
                da = ra - 0.5 * ov
                db = rb - 0.5 * ov
                dvx = vx[b] - vx[a]
                dvz = vz[b] - vz[a]
                vn = dvx * nx + dvz * nz
                vs = -dvx * nz + dvz * nx - (db * w[b] + da * w[a])
                row = 0  # one material: no per-contact lookup
                if n_mat > 1:
                    row = pair_row(n_mat, mat_a, material[b])
                fn_el, kn, ks, kr, cn, cs, rbar = constants(law, coef, row, PAIR, ra, rb, m[a], m[b], ov)
                fn, fs, mr, fs_new, mr_new = compose(
                    fn_el, vn, vs, w[b] - w[a], ks, kr, cn, cs, coef[row, C_MU], coef[row, C_MU_R], rbar,
                    hist[k, 0], hist[k, 1], dt, dashpot_mode)
                hist[k, 0] = fs_new
                hist[k, 1] = mr_new
                out[k, 0] = fn * nx - fs * nz
                out[k, 1] = fn * nz + fs * nx
                # Torque of the shear force about each centre, plus the rolling moment.
                out[k, 2] = -da * fs - mr
                out[k, 3] = -db * fs + mr


@nb.njit(parallel=True, cache=True)
def _wall_forces(x, z, vx, vz, w, r, m, alive, motion, ws_p, ws_wall, ws_hist, ws_out,
                 wkind, wgeom, wvel, wmoving, wmu, wmur, status, flags, law, coef, n_mat, material, dt,
                 max_overlap_ratio):
    """Ball-wall contacts, one slot per candidate pair; ``ws_out[k]`` = (fx, fz, torque)
    on the particle, ``ws_hist[k]`` = (fs, mr). The contact takes the table row of the
    particle's material with itself; friction is each wall's (``wmu``, ``wmur``), NaN
    meaning that row's. A still body at a wall that does not move keeps its slot."""
    dashpot_mode = int(coef[0, C_DASHPOT])
    for k in nb.prange(ws_p.shape[0]):
        p = ws_p[k]
        iw = ws_wall[k]
        if motion[p] != AWAKE and alive[p] and not wmoving[iw]:
            continue
        cx, cz = closest_point(wkind[iw], wgeom[iw], x[p], z[p])
        dx = x[p] - cx
        dz = z[p] - cz
        d2 = dx * dx + dz * dz
        rp = r[p]
        if (not alive[p]) or d2 >= rp * rp or d2 == 0.0:
            ws_hist[k, 0] = 0.0
            ws_hist[k, 1] = 0.0
            ws_out[k, 0] = 0.0
            ws_out[k, 1] = 0.0
            ws_out[k, 2] = 0.0
            continue
        dist = math.sqrt(d2)
        nx = dx / dist
        nz = dz / dist
        ov = rp - dist
        if ov > max_overlap_ratio * rp:
            status[p] = BAD_OVERLAP
            flags[0] = 1
        dp = dist  # lever arm: the contact point lies on the wall surface
        dvx = vx[p] - wvel[iw, 0]
        dvz = vz[p] - wvel[iw, 1]
        vn = dvx * nx + dvz * nz
        vs = -dvx * nz + dvz * nx - dp * w[p]
        row = 0
        if n_mat > 1:
            row = pair_row(n_mat, material[p], material[p])
        fn_el, kn, ks, kr, cn, cs, rbar = constants(law, coef, row, WALL, rp, rp, m[p], m[p], ov)
        mu = wmu[iw]
        if mu != mu:  # NaN: the wall takes the particle's material friction
            mu = coef[row, C_MU]
        mu_r = wmur[iw]
        if mu_r != mu_r:
            mu_r = coef[row, C_MU_R]
        fn, fs, mr, fs_new, mr_new = compose(
            fn_el, vn, vs, w[p], ks, kr, cn, cs, mu, mu_r, rbar,
            ws_hist[k, 0], ws_hist[k, 1], dt, dashpot_mode)
        ws_hist[k, 0] = fs_new
        ws_hist[k, 1] = mr_new
        ws_out[k, 0] = fn * nx - fs * nz
        ws_out[k, 1] = fn * nz + fs * nx
        ws_out[k, 2] = -dp * fs + mr


@nb.njit(parallel=True, cache=True)
def _integrate(parts, x, z, vx, vz, w, r, m, inertia, alive, ext_fx, ext_fz, fx, fz, tq,
               xref, zref, removed_step, status, flags,
               nb_start, out, rv_start, rv_k, ws_start, ws_out,
               gx, gz, alpha, dt, half_skin2, pipe, domain, step,
               motion, hot, ext_seen):
    """Gather each body's forces and advance it; a fixed body's are gathered (its net
    force is read out) but it does not move.

    A still body with no awake neighbour this step (``hot``) and the external force it
    was last gathered with (``ext_seen``) has exactly the net force it had then: it is
    skipped without reading its contacts. ``parts``: as in ``_pair_forces``."""
    for c in nb.prange(parts.shape[0] - 1):
        for i in range(parts[c], parts[c + 1]):
            if not alive[i]:
                continue
            state = motion[i]
            if (state != AWAKE and hot[i] != step
                    and ext_fx[i] == ext_seen[i, 0] and ext_fz[i] == ext_seen[i, 1]):
                continue
            if state != AWAKE:  # only a still body reads it back
                ext_seen[i, 0] = ext_fx[i]
                ext_seen[i, 1] = ext_fz[i]
            sfx = 0.0
            sfz = 0.0
            stq = 0.0
            # As first body: the slot stores the force on the second body.
            for k in range(nb_start[i], nb_start[i + 1]):
                sfx -= out[k, 0]
                sfz -= out[k, 1]
                stq += out[k, 2]
            for q in range(rv_start[i], rv_start[i + 1]):
                k = rv_k[q]
                sfx += out[k, 0]
                sfz += out[k, 1]
                stq += out[k, 3]
            for k in range(ws_start[i], ws_start[i + 1]):
                sfx += ws_out[k, 0]
                sfz += ws_out[k, 1]
                stq += ws_out[k, 2]
            mi = m[i]
            sfx += mi * gx + ext_fx[i]
            sfz += mi * gz + ext_fz[i]
            fx[i] = sfx
            fz[i] = sfz
            tq[i] = stq
            if state != AWAKE:
                continue  # fixed
            if alpha > 0.0:
                # PFC local damping: -alpha |F| sign(v) on each degree of freedom.
                sfx -= alpha * abs(sfx) * np.sign(vx[i])
                sfz -= alpha * abs(sfz) * np.sign(vz[i])
                stq -= alpha * abs(stq) * np.sign(w[i])
            nvx = vx[i] + sfx / mi * dt
            nvz = vz[i] + sfz / mi * dt
            nw = w[i] + stq / inertia[i] * dt
            nx_ = x[i] + nvx * dt
            nz_ = z[i] + nvz * dt
            if not (math.isfinite(nx_) and math.isfinite(nz_) and math.isfinite(nw)):
                status[i] = BAD_NONFINITE
                flags[0] = 1
                continue
            vx[i] = nvx
            vz[i] = nvz
            w[i] = nw
            x[i] = nx_
            z[i] = nz_
            ddx = nx_ - xref[i]
            ddz = nz_ - zref[i]
            if ddx * ddx + ddz * ddz > half_skin2:
                flags[1] = 1  # benign race: every writer stores the same value
            if pipe[2] > 0.0:
                # A particle whose centre enters the pipe through its opening is removed.
                px = nx_ - pipe[0]
                pz = nz_ - pipe[1]
                if px * px + pz * pz < pipe[2] * pipe[2]:
                    alive[i] = False
                    removed_step[i] = step
                    flags[2] = 1  # benign race: tells the caller there is something to log
            if nx_ < domain[0] or nx_ > domain[1] or nz_ < domain[2] or nz_ > domain[3]:
                alive[i] = False
                removed_step[i] = -step - 1  # escaped the domain, not eroded
                flags[2] = 1


@nb.njit(parallel=True, cache=True)
def _mark_hot(parts, motion, nb_start, nb_j, nb_i, rv_start, rv_k, hot, step):
    """Stamp ``hot[i] = step`` on every awake body and on every neighbour-list partner of
    one. Awake bodies that died this chunk still stamp theirs, so a still partner sees the
    broken contact. Benign race: every writer stores the same value. ``parts``: as in
    ``_pair_forces``."""
    for c in nb.prange(parts.shape[0] - 1):
        for i in range(parts[c], parts[c + 1]):
            if motion[i] != AWAKE:
                continue
            hot[i] = step
            for k in range(nb_start[i], nb_start[i + 1]):
                hot[nb_j[k]] = step
            for q in range(rv_start[i], rv_start[i + 1]):
                hot[nb_i[rv_k[q]]] = step


# The parallel loops run over ``parts``: contiguous ranges of bodies, one per thread
# (unsigned, as a prange index is: a signed index costs a wraparound test per access).
# numba hands each thread one contiguous share of a prange and its chunk size does not
# rebalance that (measured), while an awake region is one part of the spatially sorted
# index range; so with still bodies each range holds an equal share of the awake bodies,
# counted once per ``advance`` call by two serial scans of ``motion``.
@nb.njit(cache=True)
def _even(n, parts):
    k = parts.shape[0] - 1
    for c in range(k + 1):
        parts[c] = (n * c) // k


@nb.njit(cache=True)
def _balance(motion, parts):
    """Cut [0, n) into contiguous ranges holding equal shares (within one) of the awake
    bodies: part c starts at awake body number ``total * c // k``. Returns ``total``."""
    n = motion.shape[0]
    k = parts.shape[0] - 1
    total = 0
    for i in range(n):
        total += motion[i] == AWAKE
    parts[0] = 0
    c = 1
    seen = 0
    for i in range(n):
        if c >= k:
            break
        if motion[i] == AWAKE:
            while c < k and seen == (total * c) // k:
                parts[c] = i
                c += 1
            seen += 1
    for q in range(c, k + 1):
        parts[q] = n
    return total


@nb.njit(parallel=True, cache=True)
def contact_force_sums(n, nb_start, out, rv_start, rv_k, ws_start, ws_out):
    """Sum of contact-force magnitudes on each particle (N), for the unbalanced ratio."""
    res = np.zeros(n)
    for i in nb.prange(n):
        s = 0.0
        for k in range(nb_start[i], nb_start[i + 1]):
            s += math.sqrt(out[k, 0] ** 2 + out[k, 1] ** 2)
        for q in range(rv_start[i], rv_start[i + 1]):
            k = rv_k[q]
            s += math.sqrt(out[k, 0] ** 2 + out[k, 1] ** 2)
        for k in range(ws_start[i], ws_start[i + 1]):
            s += math.sqrt(ws_out[k, 0] ** 2 + ws_out[k, 1] ** 2)
        res[i] = s
    return res


@nb.njit(cache=True)
def _update_walls(ws_wall, ws_out, wforce, wkind, wgeom, wvel, wdisp,
                  servo_target, servo_dir, servo_gain, servo_vmax, dt):
    nw = wforce.shape[0]
    for iw in range(nw):
        wforce[iw, 0] = 0.0
        wforce[iw, 1] = 0.0
    # Serial and in slot order: the wall totals are deterministic.
    for k in range(ws_wall.shape[0]):
        iw = ws_wall[k]
        wforce[iw, 0] -= ws_out[k, 0]
        wforce[iw, 1] -= ws_out[k, 1]
    for iw in range(nw):
        if servo_gain[iw] > 0.0:
            # PFC-style servo: wall speed along its direction proportional to the force
            # error; the wall advances while it pushes less than the target.
            f_along = -(wforce[iw, 0] * servo_dir[iw, 0] + wforce[iw, 1] * servo_dir[iw, 1])
            v = servo_gain[iw] * (servo_target[iw] - f_along)
            v = min(servo_vmax[iw], max(-servo_vmax[iw], v))
            # Only the component along the servo direction is controlled; a prescribed
            # motion across it (the shear box's top plate) is kept.
            dv = v - (wvel[iw, 0] * servo_dir[iw, 0] + wvel[iw, 1] * servo_dir[iw, 1])
            wvel[iw, 0] += dv * servo_dir[iw, 0]
            wvel[iw, 1] += dv * servo_dir[iw, 1]
        ux = wvel[iw, 0] * dt
        uz = wvel[iw, 1] * dt
        if ux != 0.0 or uz != 0.0:
            wgeom[iw, 0] += ux
            wgeom[iw, 1] += uz
            if wkind[iw] == 0:
                wgeom[iw, 2] += ux
                wgeom[iw, 3] += uz
            wdisp[iw] += math.sqrt(ux * ux + uz * uz)


@nb.njit(cache=True)
def advance(n_steps, step0, x, z, vx, vz, w, r, m, inertia, alive, ext_fx, ext_fz,
            fx, fz, tq, xref, zref, removed_step, status, flags,
            nb_start, nb_j, hist, out, rv_start, rv_k,
            ws_start, ws_p, ws_wall, ws_hist, ws_out,
            wkind, wgeom, wvel, wmu, wmur, wforce, wdisp,
            servo_target, servo_dir, servo_gain, servo_vmax, pipe, domain,
            law, coef, n_mat, material, dt, gx, gz, alpha, half_skin, max_overlap_ratio,
            motion, any_still, nb_i, hot, ext_seen, regather, n_parts):
    """Advance up to ``n_steps`` steps; return ``(steps_done, code)``.

    ``law`` and ``coef`` are the contact law's code and the coefficient table of the
    ``n_mat`` materials (``Materials.law_code``, ``Materials.table()``); ``material`` is
    each particle's material index.

    ``code`` is ``DONE``, ``NEEDS_REBUILD`` (after the step that moved something beyond
    half the skin) or ``UNSTABLE`` (the step that went bad is not counted, and the per
    particle ``status`` says which particle and why).

    ``any_still``: some body is fixed (else the still-body checks are skipped). ``nb_i`` is each pair slot's first body; ``hot`` and
    ``ext_seen`` are the still-body bookkeeping of ``_mark_hot`` and ``_integrate``; ``regather`` gathers every body's
    forces on the first step (after a rebuild, which reorders the slots, or a resume).
    ``n_parts``: the number of threads (``_balance``).
    """
    half_skin2 = half_skin * half_skin
    nw = wkind.shape[0]
    wmoving = np.empty(nw, np.bool_)
    parts = np.empty(n_parts + 1, np.uint64)
    if any_still and n_parts > 1:
        # The work of every loop follows the awake bodies (their rows, their partners'),
        # and they move little within one call.
        _balance(motion, parts)
    else:
        _even(x.shape[0], parts)
    for s in range(n_steps):
        step = step0 + s + 1
        for iw in range(nw):
            wmoving[iw] = wvel[iw, 0] != 0.0 or wvel[iw, 1] != 0.0 or servo_gain[iw] > 0.0
        if any_still:
            if regather and s == 0:
                hot[:] = step  # after a rebuild or a resume: gather every body once
            else:
                _mark_hot(parts, motion, nb_start, nb_j, nb_i, rv_start, rv_k, hot, step)
        _pair_forces(parts, x, z, vx, vz, w, r, m, alive, motion, any_still, hot, step,
                     nb_start, nb_j, hist, out, status, flags, law, coef, n_mat, material, dt,
                     max_overlap_ratio)
        _wall_forces(x, z, vx, vz, w, r, m, alive, motion, ws_p, ws_wall, ws_hist, ws_out,
                     wkind, wgeom, wvel, wmoving, wmu, wmur, status, flags, law, coef, n_mat,
                     material, dt, max_overlap_ratio)
        if flags[0] != 0:
            return s, UNSTABLE
        _integrate(parts, x, z, vx, vz, w, r, m, inertia, alive, ext_fx, ext_fz, fx, fz, tq,
                   xref, zref, removed_step, status, flags,
                   nb_start, out, rv_start, rv_k, ws_start, ws_out,
                   gx, gz, alpha, dt, half_skin2, pipe, domain, step,
                   motion, hot, ext_seen)
        if flags[0] != 0:
            return s, UNSTABLE
        _update_walls(ws_wall, ws_out, wforce, wkind, wgeom, wvel, wdisp,
                      servo_target, servo_dir, servo_gain, servo_vmax, dt)
        if flags[1] != 0:
            return s + 1, NEEDS_REBUILD
        for iw in range(wdisp.shape[0]):
            if wdisp[iw] > half_skin:
                return s + 1, NEEDS_REBUILD
    return n_steps, DONE
