"""The closed loop of `sim` for many lanes at once, as one formula: each
control step of each lane reads the encoders, updates the odometry, steers,
runs the velocity loops, logs and steps the plant, calling the same formulas
as the scalar loop (sim/simulate.py) in the same order. batch_sim.py compiles
it (sim/compiled.py) and calls it a block of steps at a time; plain Python
runs it too, slowly (the tests compare the two).

Lane k's numbers are row k of each per-lane array; shared settings are
scalars. STEER_* and LOOP_* name the steering law and the velocity loops.
"""
from hfuzzy_nav.core.baselines import kanayama_command, pi_wheel_voltages, pure_pursuit_command
from hfuzzy_nav.core.dead_reckoning import odometry_step
from hfuzzy_nav.core.formula import formula
from hfuzzy_nav.core.steering import fuzzy_steering_command
from hfuzzy_nav.core.velocity_control import fuzzy_wheel_voltages
from sim_plant.dynamics import plant_steps
from sim_plant.encoders import encoder_reading

STEER_FUZZY, STEER_KANAYAMA, STEER_PURE_PURSUIT = 0, 1, 2
LOOP_FUZZY, LOOP_PI = 0, 1

# Columns of the per-lane state arrays.
ODOM_COLUMNS = 8      # x, y, theta, v, w, has a last reading (1.0), last left, last right
LOG_COLUMNS = 5       # x, y, theta, v, w of the plant, before each control step's plant steps


@formula
def run_steps(k0, k1, lanes, ts, substeps, exact_arc,
              plant_c, plant_s, enc_tick, enc_std, normals, normal_at,
              odom_r, odom_b, odom,
              ref, ref_row, ref_rows, position,
              steer_kind, fs_rows, fs_columns, fs_centres, fs_product, fs_lookahead,
              fs_feedforward, fs_nominal,
              kanayama, pp, pp_x, pp_y, pp_s, pp_n, pp_last, pp_search,
              loop_kind, vl_rows, vl_columns, vl_centres, vl_product, vl_linear, vl_angular,
              vl_state, supply,
              pi, pi_integral, mu_r, mu_c, out, log, log_at, saturated, n_of_lane):
    """Control steps k0 .. k1 - 1 of every lane, in place on the state arrays.
    ref[ref_row[k] + step] is lane k's reference (x, y, theta, v, w) at a step
    (held after its ref_rows[k] steps); normals[k, normal_at + 2 j], [.. + 1] the
    left and right encoder noise of step k0 + j; log[c, k, step - log_at] the
    plant's x, y, theta, v, w; saturated[k] counts the steps (below n_of_lane[k])
    with a wheel at the supply."""
    for k in range(lanes):
        c = plant_c[k]
        # The lane's state in locals for the block (stored back at its end).
        st, sx, sy, sth, sv, sw, sil, sir, slw, srw = plant_s[k]
        ox, oy, oth, ov, ow, has_last, last_l, last_r = odom[k]
        tick, std = enc_tick[k], enc_std[k]
        # The lane's rows of the per-lane tables, taken once for the block.
        odom_rk, odom_bk, look, ff, nom_v, nom_w = odom_r[k], odom_b[k], fs_lookahead[k], \
            fs_feedforward[k], fs_nominal[k, 0], fs_nominal[k, 1]
        fr, fc, fcen = fs_rows[k], fs_columns[k], fs_centres[k]
        vr, vc, vcen, lin, ang, vst = vl_rows[k], vl_columns[k], vl_centres[k], vl_linear[k], \
            vl_angular[k], vl_state[k]
        sup, n_k, ref0, ref_n, pos = supply[k], n_of_lane[k], ref_row[k], ref_rows[k], position[k]
        for step in range(k0, k1):
            j = step - k0
            left = encoder_reading(slw, tick, std, normals[k, normal_at + 2 * j])
            right = encoder_reading(srw, tick, std, normals[k, normal_at + 2 * j + 1])
            if has_last != 0.0:
                ox, oy, oth, ov, ow, _, _ = odometry_step(left, right, last_l, last_r, ts,
                                                          odom_rk, odom_bk, exact_arc, ox, oy,
                                                          oth)
            has_last, last_l, last_r = 1.0, left, right
            row = ref0 + (step if step < ref_n else ref_n - 1)
            rx, ry, rth, rv, rw = ref[row, 0], ref[row, 1], ref[row, 2], ref[row, 3], ref[row, 4]
            v_d, w_d = rv, rw
            if pos:
                if steer_kind == STEER_FUZZY:
                    v_d, w_d = fuzzy_steering_command(
                        ox, oy, oth, rx, ry, rth, rv, rw, look, ff, nom_v, nom_w, fr, fc, fcen,
                        fs_product, mu_r, mu_c, out)
                elif steer_kind == STEER_KANAYAMA:
                    v_d, w_d = kanayama_command(ox, oy, oth, rx, ry, rth, rv, rw,
                                                kanayama[k, 0], kanayama[k, 1], kanayama[k, 2])
                else:
                    g = pp_n[k, 1]
                    v_d, w_d, pp_last[k] = pure_pursuit_command(
                        ox, oy, oth, rx, ry, rth, rv, pp[k, 0], pp[k, 1], pp[k, 2], pp[k, 3],
                        pp[k, 4], pp[k, 5], pp_x[g], pp_y[g], pp_s[g], pp_n[k, 0], pp_last[k],
                        pp_search)
            if loop_kind == LOOP_FUZZY:
                u_l, u_r, _, _ = fuzzy_wheel_voltages(
                    v_d, w_d, ov, ow, ts, ts, sup, vst, lin, ang, vr, vc, vcen, vl_product, mu_r,
                    mu_c, out)
            else:
                u_l, u_r, _, _ = pi_wheel_voltages(
                    v_d, w_d, ov, ow, ts, pi[k, 0], pi[k, 1], pi[k, 2], pi[k, 3], pi[k, 4],
                    sup, pi_integral[k])
            at = step - log_at
            log[0, k, at], log[1, k, at], log[2, k, at] = sx, sy, sth
            log[3, k, at], log[4, k, at] = sv, sw
            if step < n_k and (abs(u_l) >= sup or abs(u_r) >= sup):
                saturated[k] += 1
            st, sx, sy, sth, sv, sw, sil, sir, slw, srw = plant_steps(
                c, substeps, st, sx, sy, sth, sv, sw, sil, sir, slw, srw, u_l, u_r, u_l, u_r,
                False)
        plant_s[k, 0], plant_s[k, 1], plant_s[k, 2], plant_s[k, 3] = st, sx, sy, sth
        plant_s[k, 4], plant_s[k, 5], plant_s[k, 6], plant_s[k, 7] = sv, sw, sil, sir
        plant_s[k, 8], plant_s[k, 9] = slw, srw
        odom[k, 0], odom[k, 1], odom[k, 2], odom[k, 3] = ox, oy, oth, ov
        odom[k, 4], odom[k, 5], odom[k, 6], odom[k, 7] = ow, has_last, last_l, last_r
