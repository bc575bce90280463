"""Control surfaces of a preset's rule bases, as grids a domain expert can
look at before driving: the FS's v_d and w_d over (d_e, phi), and each
velocity loop's fuzzy correction over its physical (e, De)."""
import numpy as np


def steering_surface(preset, n=121):
    system = preset.steering_system
    d_e = np.linspace(0.0, min(system.columns.hi, 1.5), n)
    phi = np.linspace(system.rows.lo, system.rows.hi, n)
    dd, pp = np.meshgrid(d_e, phi)
    v_d, w_d = system.evaluate_many(pp, dd)
    return d_e, phi, v_d.reshape(dd.shape), w_d.reshape(dd.shape)


def loop_surface(preset, loop, n=121):
    """(e, De, drive correction C*f in volts) of the `linear` or `angular` loop."""
    kw = preset.loops[loop]
    e = np.linspace(-2.0, 2.0, n) * kw['error_scale']
    de = np.linspace(-2.0, 2.0, n) * kw['error_change_scale']
    ee, dd = np.meshgrid(e, de)
    en, dn = ee / kw['error_scale'], dd / kw['error_change_scale']
    f, = preset.loop_system.evaluate_many(np.arctan2(dn, en), np.hypot(en, dn))
    return e, de, kw['output_scale_V'] * f.reshape(ee.shape)


def write_grid_csv(path, xname, x, yname, y, columns):
    """Long-format CSV: one row per grid point, x varying fastest."""
    with open(path, 'w') as fh:
        fh.write(','.join([xname, yname] + list(columns)) + '\n')
        for i, yv in enumerate(y):
            for j, xv in enumerate(x):
                vals = [columns[c][i, j] for c in columns]
                fh.write(','.join(f'{v:.9g}' for v in [xv, yv] + vals) + '\n')
    return path


def write_surfaces(preset, out_dir):
    """CSV grids and heat-map PNGs of every surface; returns the paths written."""
    from pathlib import Path
    from hfuzzy_nav.reports.plots import heatmap
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    name = preset.name
    d_e, phi, v_d, w_d = steering_surface(preset)
    paths = [write_grid_csv(out / 'steering_surface.csv', 'd_e_m', d_e, 'phi_rad', phi,
                            {'v_d_mps': v_d, 'w_d_radps': w_d})]
    paths.append(heatmap(out / 'steering_v_d.png', d_e, phi, v_d, 'distance to reference d_e (m)',
                         'bearing of reference phi (rad)', 'v_d (m/s)',
                         f'fuzzy steering ({name}): desired linear velocity'))
    paths.append(heatmap(out / 'steering_w_d.png', d_e, phi, w_d, 'distance to reference d_e (m)',
                         'bearing of reference phi (rad)', 'w_d (rad/s)',
                         f'fuzzy steering ({name}): desired angular velocity'))
    units = {'linear': ('m/s', 'PFLC'), 'angular': ('rad/s', 'PFAC')}
    for loop, (unit, label) in units.items():
        e, de, u = loop_surface(preset, loop)
        tag = unit.replace('/', 'p')
        paths.append(write_grid_csv(out / f'{loop}_loop_surface.csv', f'e_{tag}', e,
                                    f'de_{tag}_per_sample', de, {'correction_V': u}))
        paths.append(heatmap(out / f'{loop}_loop.png', e, de, u, f'velocity error e ({unit})',
                             f'change of error per sample De ({unit})', 'C f(r, theta) (V)',
                             f'{label} ({name}): fuzzy correction over the feed-forward'))
    return paths


def surface_command(controller, out_dir):
    """`hfuzzy-nav surface`: write every surface of a preset, print the paths."""
    from hfuzzy_nav.core.presets import load_preset
    for path in write_surfaces(load_preset(controller), out_dir):
        print(path)
